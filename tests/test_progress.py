"""Progress on stderr: a bar on a terminal, plain lines elsewhere, nothing with -q.

The plain lines are throttled (ringsim_ti.progress.PLAIN_INTERVAL_S) and printed once at
the end; ``ringsim run`` and ``ringsim study`` with stderr a pipe show them."""
from __future__ import annotations

import io
import os
import re
import subprocess
import sys

from ringsim_ti.progress import PLAIN_INTERVAL_S, Progress

from helpers import ROOT, ea111_sections, write_case
from study_helpers import study_file

COMPILING = "ringsim: compiling kernels"      # the cold-cache notice (also with -q)
RUN_LINE = re.compile(r"ringsim run: 1/1 cases done, cycle \d+/3, converged [01], failed [01], "
                      r"\d+ s elapsed$")


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_plain_lines_at_most_every_interval_and_at_the_end():
    stream, clock = io.StringIO(), FakeClock()     # StringIO: not a terminal
    shown = Progress(50, "ringsim run", stream=stream, clock=clock)
    assert shown.bar is None
    for second in range(1, 26):                    # one update a second for 25 s
        clock.t += 1.0
        shown.update(second, f"cycle {second}/30, converged {second}, failed 0")
    shown.close()
    lines = stream.getvalue().splitlines()
    assert PLAIN_INTERVAL_S == 10.0
    assert lines == ["ringsim run: 10/50 cases done, cycle 10/30, converged 10, failed 0, "
                     "10 s elapsed",
                     "ringsim run: 20/50 cases done, cycle 20/30, converged 20, failed 0, "
                     "20 s elapsed",
                     "ringsim run: 25/50 cases done, cycle 25/30, converged 25, failed 0, "
                     "25 s elapsed"]


def test_quiet_prints_nothing():
    stream = io.StringIO()
    shown = Progress(5, "ringsim run", quiet=True, stream=stream, interval=0.0)
    shown.update(3, "cycle 1/2")
    shown.close()
    assert stream.getvalue() == ""


def _cli(*args: str, cwd):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT),
                                                      os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "ringsim_ti.cli", *args], cwd=cwd, env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=600)


def _progress_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if not ln.startswith(COMPILING)]


def test_run_with_a_piped_stderr_prints_plain_progress(tmp_path):
    sections, ops = ea111_sections()
    sections["numerics"].update(max_cycles=3, min_cycles=2)
    case = write_case(tmp_path, sections, ops[-1:])
    res = _cli("run", str(case), "-o", str(tmp_path / "a.h5"), cwd=tmp_path)
    assert res.returncode in (0, 1), res.stderr          # 1: not periodic in 3 cycles
    lines = _progress_lines(res.stderr)
    assert lines and RUN_LINE.match(lines[-1]), res.stderr
    assert "\r" not in res.stderr                        # no bar redrawn into the log
    quiet = _cli("run", str(case), "-o", str(tmp_path / "b.h5"), "-q", "--force",
                 cwd=tmp_path)
    assert quiet.returncode == res.returncode and _progress_lines(quiet.stderr) == []


def test_study_with_a_piped_stderr_prints_plain_progress(tmp_path):
    path = study_file(tmp_path, n_samples=4)
    res = _cli("study", str(path), "-o", str(tmp_path / "s.h5"), cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    lines = _progress_lines(res.stderr)
    done = [ln for ln in lines if ln.startswith("ringsim study: 4/4 cases done, converged ")]
    assert done and done[-1].endswith(" s elapsed") and "failed 0" in done[-1], res.stderr
    quiet = _cli("study", str(path), "-o", str(tmp_path / "q.h5"), "-q", cwd=tmp_path)
    assert quiet.returncode == 0 and _progress_lines(quiet.stderr) == []
