"""The study histograms of ringsim plot for one store (ringsim_ti.plots_scripts; ringsim plot
STORE writes these and every other plot).

    python scripts/study_histograms.py study.h5 -o plots/ [--output blowby ...]
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from ringsim_ti.plots_scripts import run_script  # noqa: E402

if __name__ == "__main__":
    raise SystemExit(run_script("study_histograms", "histograms"))
