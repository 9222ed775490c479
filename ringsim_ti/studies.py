"""Studies: tolerance (Monte-Carlo) studies and parameter scans of one base case file.

A study file (TOML) names its base case file, the operating point(s) it runs,
a design and the varied parameters::

    base = "engine_map.toml"              # relative to the study file
    operating_points = ["2500rpm_100%"]   # names of the base file's points (default: all)

    [design]
    kind = "latin_hypercube"   # monte_carlo | latin_hypercube | sobol | saltelli | grid
    samples = 256              # N (saltelli: base samples, N (D + 2) rows are run)
    seed = 1

    [parameters."rings.CR.end_gap"]       # any numeric case field, as --set takes it
    distribution = "tolerance"            # nominal +/- tolerance, sigma = tolerance x fraction,
    nominal = 0.30e-3                     # truncated at +/- tolerance
    tolerance = 0.05e-3
    sigma_fraction = 0.3333

Distributions (SI values, the field's unit): ``normal`` (mean, sigma, optional
lower/upper truncation), ``uniform`` (lower, upper), ``lognormal`` (median or
mean, and sigma of ln x), ``tolerance`` (nominal, tolerance, sigma_fraction).
A ``grid`` design takes per parameter either ``values = [...]`` or
``distribution = "uniform"`` with ``lower``/``upper`` and ``levels`` (per
parameter or ``[design] levels``); it is the full factorial, first parameter
slowest.

This module is the entry point (``python -m ringsim_ti.studies``, same as
``ringsim study``) and re-exports the study API from the modules that do the work:

| module          | responsible for                                                  |
|-----------------|------------------------------------------------------------------|
| sampling        | distributions and designs (unit samples, sample tables)          |
| study_file      | reading and validating a study file into a Study                 |
| study_memory    | memory budget: chunk size, largest design that fits              |
| study_runner    | the chunked runner and --resume                                  |
| study_store     | the crash-safe HDF5 study store (aligned chunks, checksums)      |
| study_identity  | the inputs a store was started from, checked on --resume         |
| study_lock      | one writer per store (lock file)                                 |
| study_summary   | sensitivity indices and the text summary                         |
| study_cli       | the ``ringsim study`` command line                               |
"""
from __future__ import annotations

from .sampling import (DESIGNS, DISTRIBUTIONS, Distribution, design_rows, parse_distribution,
                       sample_table, unit_samples)
from .study_cli import add_study_parser, main, run_study_cli
from .study_file import Parameter, Study, load_study
from .study_memory import (case_bytes, check_design_fits, chunk_samples_for, default_max_memory,
                           parse_bytes, study_bytes)
from .study_runner import StudyOutcome, run_study
from .study_summary import (sensitivity, sensitivity_tables, sobol_indices,
                            spearman, summary)

__all__ = ["DESIGNS", "DISTRIBUTIONS", "Distribution", "Parameter", "Study", "StudyOutcome",
           "add_study_parser", "case_bytes", "check_design_fits", "chunk_samples_for",
           "default_max_memory", "design_rows", "load_study", "main",
           "parse_bytes", "parse_distribution", "run_study", "run_study_cli", "sample_table",
           "sensitivity", "sensitivity_tables", "sobol_indices", "spearman", "study_bytes",
           "summary", "unit_samples"]

if __name__ == "__main__":
    raise SystemExit(main())
