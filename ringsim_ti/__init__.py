"""ringsim-ti: piston-ring-pack simulator (blow-by, friction, oil consumption).

| module    | responsible for                                                   |
|-----------|-------------------------------------------------------------------|
| case      | case files: typed, layered, validated case objects from TOML      |
| traces    | cylinder-pressure trace files                                     |
| batch     | cases -> structure-of-arrays kernel inputs (leading axis = case)  |
| solver    | cycle driver: lock-step cycles until each case is periodic        |
| results   | store variables of a run                                          |
| summary_table | the printed run summary (120 columns)                         |
| field_physics | which fields each physics reads; unused settings are errors   |
| store     | HDF5 result stores (netCDF-style, atomic writes)                  |
| plots     | PNG plots of a store                                              |
| cli       | the ``ringsim`` command                                           |
| runtime   | the one ``ti.init``                                               |
| api       | the Python API: load_cases, run, study, open_store (xarray)       |
| schema    | the one store schema: version, flags, provenance                  |
| kernels   | Taichi kernels, one physics mechanism per module                  |
"""
import os as _os

# before anything imports taichi: no banner, no network version check
_os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
_os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")

__version__ = "0.1.0"

__all__ = ["load_cases", "run", "study", "open_store", "InputError", "__version__"]


def __getattr__(name):
    """The API on first use, so ``import ringsim_ti`` stays cheap (no Taichi, no xarray)."""
    if name in ("load_cases", "run", "study", "open_store"):
        from . import api

        return getattr(api, name)
    if name == "InputError":
        from .errors import InputError

        return InputError
    raise AttributeError(f"module 'ringsim_ti' has no attribute {name!r}")
