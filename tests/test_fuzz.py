"""Fuzzing the input layer as a hostile-but-realistic user would.

Realistic inputs are mutated: the EA111 case file (cases/ea111/engine_map.toml,
two of its operating points so a run takes ~0.1 s), its pressure traces, the
tolerance study (cases/ea111/tolerance_study.toml, a few samples) and
``--set`` overrides. Every input goes through ``ringsim check`` and then
``ringsim run`` (``ringsim study`` for a study file), called in-process
through :func:`ringsim_ti.cli.main`, and each call ends in one class:

- ``valid``: exit 0, or 1 (a case failed in the simulation, not an input error);
- ``error``: exit 2 with one line ``ringsim: error: ...`` on stderr;
- ``traceback``: an exception left ``main`` (or exit 2 with more than one line);
- ``hang``: still running after HANG_S seconds (a SIGALRM timer).

Asserted for every input: no traceback, no hang, no file at ``-o`` (nor a
temporary one) after an exit 2, and never "check says valid but run rejects".
The coupled ring pack is never simulated (tens of seconds per case): when an input
selects it, the run stops at the first call of the coupled cycle kernel, after
every check a run makes. Bounded for CI: a fixed number of examples per family,
derandomized (the same inputs on every run). The counts are printed at the end.
"""
from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import os
import signal
import tempfile
import tomllib
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

# hypothesis keeps its caches under the working directory; the checkout stays clean
os.environ.setdefault("HYPOTHESIS_STORAGE_DIRECTORY",
                      tempfile.mkdtemp(prefix="ringsim_hypothesis_"))

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from ringsim_ti.field_physics import field_physics
from ringsim_ti.cli import main

from helpers import EA111, ea111_sections

STUDY = EA111.parent / "tolerance_study.toml"
TRACE = EA111.parent / "traces" / "p_cyl_5000_100.csv"
HANG_S = 20                       # far above any run here (~0.1-1 s): a hang, not a slow run
EXAMPLES = {"case": 110, "trace": 90, "set": 100, "study": 40}
FUZZ = settings(derandomize=True, deadline=None, database=None,
                suppress_health_check=list(HealthCheck), print_blob=False)
TALLY: dict[str, Counter] = {name: Counter() for name in EXAMPLES}


class _Hang(BaseException):
    """Raised by the alarm: the call did not return within HANG_S."""


class _CoupledReached(BaseException):
    """The run passed every check and reached the coupled kernel (not simulated here)."""


# ------------------------------------------------------------------ running one input
def _call(argv: list[str]) -> tuple[str, int | None, str]:
    """(class, exit code, stderr) of one in-process ``ringsim`` call."""
    def alarm(signum, frame):
        raise _Hang()

    out, err = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, HANG_S)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
    except _Hang:
        return "hang", None, err.getvalue()
    except _CoupledReached:
        return "valid", 0, err.getvalue()
    except SystemExit as exc:          # argparse: a usage error, its own two lines
        return ("usage", exc.code, err.getvalue()) if exc.code == 2 else \
            ("traceback", exc.code, err.getvalue())
    except Exception as exc:           # noqa: BLE001 - a traceback is what is counted
        return "traceback", None, f"{type(exc).__name__}: {exc}"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    text = err.getvalue()
    if code in (0, 1):
        return "valid", code, text
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if code == 2 and len(lines) == 1 and lines[0].startswith("ringsim: error: "):
        return "error", code, text
    return "traceback", code, text


def _leftovers(out: Path) -> list[str]:
    return [p.name for p in out.parent.iterdir()
            if p.name == out.name or p.name.startswith(f".{out.name}.")]


def _check_then_run(family: str, target: Path, command: str, extra: list[str] = ()):
    """check, then run (or study), of one input; asserts the properties above."""
    out = target.parent / "fuzz_out.h5"
    c_class, _, c_err = _call(["check", str(target), *extra])
    r_class, _, r_err = _call([command, str(target), *extra, "-o", str(out), "-q"])
    tally = TALLY[family]
    tally["inputs"] += 1
    tally[f"check {c_class}"] += 1
    tally[f"{command} {r_class}"] += 1
    if c_class == "valid" and r_class in ("error", "usage"):
        tally["check valid, run rejects"] += 1
    if c_class in ("error", "usage") and r_class == "valid":
        tally["check rejects, run valid"] += 1
    assert c_class not in ("traceback", "hang"), c_err
    assert r_class not in ("traceback", "hang"), r_err
    assert not (c_class == "valid" and r_class in ("error", "usage")), r_err
    if r_class in ("error", "usage"):
        assert not _leftovers(out), r_err


@pytest.fixture(scope="module", autouse=True)
def _report(request):
    """Print what the fuzzing tried and how each input ended (also on success)."""
    yield
    lines = ["", "fuzz: inputs tried and how they ended (check / run or study)"]
    for family, tally in TALLY.items():
        lines.append(f"  {family:6s} " + ", ".join(f"{k}: {v}" for k, v in sorted(tally.items())))
    total = sum((t for t in TALLY.values()), Counter())
    lines.append("  total  " + ", ".join(f"{k}: {v}" for k, v in sorted(total.items())))
    bad = {k: sum(v for c, v in total.items() if c.endswith(k)) for k in ("traceback", "hang")}
    lines.append(f"  tracebacks: {bad['traceback']}, hangs: {bad['hang']}, check valid but run "
                 f"rejects: {total['check valid, run rejects']}")
    capture = request.config.pluginmanager.getplugin("capturemanager")
    with capture.global_and_fixture_disabled() if capture else contextlib.nullcontext():
        for line in lines:
            print(line, flush=True)


@pytest.fixture(autouse=True)
def _no_coupled_simulation(monkeypatch):
    from ringsim_ti.kernels import ring_pack

    def reached(*args, **kwargs):
        raise _CoupledReached()

    monkeypatch.setattr(ring_pack, "run_ring_pack_cycle", reached)


# ------------------------------------------------------------------ writing inputs
def _toml_value(v) -> str:
    """TOML of a value (strings JSON-escaped, which TOML basic strings read)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _key(k: str) -> str:
    return json.dumps(k, ensure_ascii=False)


def _dump(data: dict) -> str:
    """TOML text of nested data: tables as [a.b], lists of tables as [[...]]."""
    lines = []

    def table(node: dict, prefix: list[str], header: str | None):
        plain = {k: v for k, v in node.items() if not _is_table(v) and not _is_table_list(v)}
        if header is not None:
            lines.append(header)
        lines.extend(f"{_key(k)} = {_toml_value(v)}" for k, v in plain.items())
        for k, v in node.items():
            path = prefix + [_key(k)]
            if _is_table(v):
                table(v, path, "[" + ".".join(path) + "]")
            elif _is_table_list(v):
                for item in v:
                    table(item, path, "[[" + ".".join(path) + "]]")

    table(data, [], None)
    return "\n".join(lines) + "\n"


def _is_table(v) -> bool:
    return isinstance(v, dict) and bool(v)


def _is_table_list(v) -> bool:
    return isinstance(v, list) and bool(v) and all(_is_table(x) for x in v)


def _case_data() -> dict:
    sections, ops = ea111_sections()
    data = copy.deepcopy(sections)
    data["operating_point"] = copy.deepcopy(ops[-2:])     # 5000 rpm, 75 and 100 % load
    return data


def _workdir(stack: contextlib.ExitStack) -> Path:
    d = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="ringsim_fuzz_")))
    (d / "traces").symlink_to(EA111.parent / "traces")    # read only, never written
    return d


# ------------------------------------------------------------------ hostile values
DEEP = [[[[[[[[[[[[[[[[[[[[1.0]]]]]]]]]]]]]]]]]]]]
NAMES = ["C/R", "C.R", "a\x00b", "x" * 100, " CR", "", "é", "tab\there", "ok_name", "CR"]
FILES = ["/dev/zero", "/dev/stdin", "/dev/null", "fifo.csv", "adir", "missing.csv", "",
         "a\x00b.csv", "big.csv", "mut.csv", "bom.csv", "traces", "../" * 40 + "etc/passwd",
         "loop.csv", "traces/p_cyl_5000_25.csv", "x" * 5000]
# the fields that set a run's cost take hostile and cheap values only (the fuzz loop
# must stay fast: a valid 0.01 deg run with 1000 cycles is slow, not broken)
COSTLY = {"crank_step": [0.5, 2.0, 5.0, 7.0, 0.0, -1.0, 11.0, float("nan"), "fine"],
          "max_cycles": [2, 0, 1, 1001, 3.5, 60], "max_substeps": [1, 10, 0, 10 ** 8, 2.5],
          "min_cycles": [2, 1, 31, 101]}


@st.composite
def hostile_value(draw, current):
    if isinstance(current, bool):
        return draw(st.sampled_from([not current, 1, "yes"]))
    if isinstance(current, (int, float)):
        factor = draw(st.sampled_from([0.0, -1.0, 1e-3, 0.5, 0.9, 0.99, 1.01, 1.1, 2.0, 1e3,
                                       1e300]))
        special = [float("nan"), float("inf"), -float("inf"), 10 ** 30, True, "abc", "",
                   [current], DEEP, {}, {"x": 1}]
        v = draw(st.sampled_from(special + [current * factor] * 16))
        return int(v) if isinstance(current, int) and isinstance(v, float) and \
            math.isfinite(v) and abs(v) < 1e18 and v.is_integer() else v
    if isinstance(current, str):
        return draw(st.sampled_from(NAMES + ["ring_pack", "gas_flow", "stokes_einstein",
                                             "thesis_mean", "5W40", "0W20", "10W60", 3.0, []]))
    if isinstance(current, list) and current:
        i = draw(st.integers(0, len(current) - 1))
        kind = draw(st.sampled_from(["element", "shorter", "longer", "empty", "strings"]))
        out = list(current)
        if kind == "element":
            out[i] = draw(hostile_value(current[i]))
        elif kind == "shorter":
            out = out[:-1]
        elif kind == "longer":
            out = out + [out[-1]]
        elif kind == "empty":
            out = []
        else:
            out = [str(x) for x in out]
        return out
    return draw(st.sampled_from([1.0, "x", DEEP, {"y": DEEP}]))


def _leaves(node, prefix=()):
    """(path tuple, value) of every leaf of nested dicts and lists of tables."""
    if isinstance(node, dict):
        for k, v in node.items():
            if isinstance(v, dict) or _is_table_list(v):
                yield from _leaves(v, prefix + (k,))
            else:
                yield prefix + (k,), v
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, prefix + (i,))


def _set_at(data, path, value):
    node = data
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


def _delete_at(data, path):
    node = data
    for p in path[:-1]:
        node = node[p]
    del node[path[-1]]


SHARED_OVERRIDES = [("numerics", "crank_step", 2.0), ("numerics", "max_substeps", 5000),
                    ("numerics", "stability_factor", 0.3), ("numerics", "physics", "ring_pack"),
                    ("consumption", "diffusion", "stokes_einstein"),
                    ("consumption", "vapour_interface", "thesis_mean")]


@st.composite
def case_mutation(draw):
    """(description, function(data, workdir)) of one mutation of the case data."""
    kind = draw(st.sampled_from(["leaf", "leaf", "leaf", "delete", "unknown", "shared",
                                 "ring_name", "op_name", "p_cyl", "deep_meta", "coupled"]))
    if kind == "leaf":
        data = _case_data()
        leaves = list(_leaves(data))
        path, current = draw(st.sampled_from(leaves))
        if path[-1] in COSTLY:
            value = draw(st.sampled_from(COSTLY[path[-1]]))
        else:
            value = draw(hostile_value(current))
        return f"set {path} = {value!r:.60}", lambda d, w: _set_at(d, path, value)
    if kind == "delete":
        path, _ = draw(st.sampled_from(list(_leaves(_case_data()))))
        return f"delete {path}", lambda d, w: _delete_at(d, path)
    if kind == "unknown":
        where = draw(st.sampled_from([(), ("engine",), ("rings", "CR"), ("operating_point", 0),
                                      ("numerics",), ("operating_point", 1, "piston")]))
        def add(d, w):
            node = d
            for p in where:
                node = node.setdefault(p, {}) if isinstance(p, str) else node[p]
            node["colour"] = 1
        return f"unknown field in {where}", add
    if kind == "shared":
        section, name, value = draw(st.sampled_from(SHARED_OVERRIDES))
        i = draw(st.integers(0, 1))
        return f"point {i} {section}.{name} = {value!r}", \
            lambda d, w: d["operating_point"][i].setdefault(section, {}).__setitem__(name, value)
    if kind == "coupled":
        # the coupled pack everywhere, and maybe one point with another rail layout or
        # evaporation switch: settings only the coupled model checks
        what = draw(st.sampled_from(["none", "rail", "diffusion", "interface"]))

        def couple(d, w):
            d["numerics"]["physics"] = "ring_pack"
            op = d["operating_point"][1]
            if what == "rail":
                op.setdefault("rings", {})["OCR"] = {"blade_height": 0.0}
            elif what == "diffusion":
                op.setdefault("consumption", {})["diffusion"] = "stokes_einstein"
            elif what == "interface":
                op.setdefault("consumption", {})["vapour_interface"] = "thesis_mean"
        return f"coupled, {what}", couple
    if kind == "ring_name":
        name = draw(st.sampled_from(NAMES))

        def rename(d, w):
            d["rings"] = {(name if k == "SR" else k): v for k, v in d["rings"].items()}
        return f"ring SR renamed {name!r}", rename
    if kind == "op_name":
        name = draw(st.sampled_from(NAMES))
        return f"point named {name!r}", lambda d, w: d["operating_point"][0].__setitem__("name", name)
    if kind == "p_cyl":
        name = draw(st.sampled_from(FILES))
        return f"p_cyl = {name!r:.40}", lambda d, w: _hostile_file(d, w, name)
    depth = draw(st.sampled_from([10, 17, 40, 400]))

    def deep(d, w):
        node = d.setdefault("meta", {})
        for _ in range(depth):
            node = node.setdefault("x", {})
        node["v"] = 1
    return f"meta nested {depth} deep", deep


def _hostile_file(data, work: Path, name: str) -> None:
    """Point the first operating point at a hostile trace path (created where needed)."""
    if name == "fifo.csv":
        os.mkfifo(work / name)
    elif name == "adir":
        (work / name).mkdir()
    elif name == "big.csv":
        with open(work / name, "wb") as fh:      # sparse: 17 MiB without writing them
            fh.truncate(17 * 2 ** 20)
    elif name == "mut.csv":
        (work / name).write_text(TRACE.read_text().replace("0.5,", "0.5,x", 1))
    elif name == "bom.csv":
        (work / name).write_text(TRACE.read_text(), encoding="utf-8-sig")
    elif name == "loop.csv":
        (work / name).symlink_to(work / name)
    data["operating_point"][0]["p_cyl"] = name


@st.composite
def raw_corruption(draw):
    """A text-level corruption of the written case file."""
    kind = draw(st.sampled_from(["truncate", "bytes", "bom", "latin1"] + ["none"] * 8))
    pos = draw(st.floats(0.0, 1.0))
    junk = draw(st.sampled_from([b"\x00", b"\xff\xfe", b"[[", b"]", b"=", b"\n[engine]\n",
                                 b'"', b"\r", b"\x1b[31m"]))
    return kind, pos, junk


def _corrupt(text: str, corruption) -> bytes:
    kind, pos, junk = corruption
    raw = text.encode("utf-8")
    at = int(pos * len(raw))
    if kind == "truncate":
        return raw[:at]
    if kind == "bytes":
        return raw[:at] + junk + raw[at:]
    if kind == "bom":
        return b"\xef\xbb\xbf" + raw
    if kind == "latin1":
        return ("# Temp\u00e9rature\n" + text).encode("latin-1", "replace")
    return raw


@settings(FUZZ, max_examples=EXAMPLES["case"])
@given(st.lists(case_mutation(), min_size=1, max_size=2), raw_corruption())
def test_fuzz_case_files(mutations, corruption):
    with contextlib.ExitStack() as stack:
        work = _workdir(stack)
        data = _case_data()
        for _, apply in mutations:
            try:
                apply(data, work)
            except (KeyError, IndexError, TypeError, AttributeError, FileExistsError):
                pass                   # an earlier mutation removed (or made) what this one edits
        case = work / "case.toml"
        case.write_bytes(_corrupt(_dump(data), corruption))
        _check_then_run("case", case, "run")


# ------------------------------------------------------------------ traces
def _trace_rows() -> tuple[str, np.ndarray]:
    lines = TRACE.read_text().splitlines()
    return lines[1], np.loadtxt(lines[2:], delimiter=",")


HEADER, ROWS = _trace_rows()


@st.composite
def trace_text(draw) -> bytes:
    """A mutated EA111 trace (rows of 0.5 deg, columns angle, pressure, temperature)."""
    rows = ROWS.copy()
    header = HEADER
    kinds = draw(st.lists(st.sampled_from(
        ["drop", "thin", "scale_p", "value", "t_gas", "swap", "duplicate", "shift", "header",
         "none", "none", "none"]), min_size=1, max_size=2))
    for kind in kinds:
        n = len(rows)
        if n == 0:
            break
        if kind == "drop":
            a = draw(st.integers(0, n - 1))
            rows = np.delete(rows, slice(a, a + draw(st.sampled_from([1, 19, 21, 60, 600]))),
                             axis=0)
        elif kind == "thin":
            rows = rows[::draw(st.sampled_from([2, 10, 20, 21, 40, 180]))]
        elif kind == "scale_p":
            rows[:, 1] *= draw(st.sampled_from([1e-5, 1e-3, 0.1, 2.0, 1e3, -1.0]))
        elif kind == "value":
            i, j = draw(st.integers(0, n - 1)), draw(st.integers(0, 2))
            rows[i, j] = draw(st.sampled_from([np.nan, np.inf, 1e300, -5.0, 0.0, 1e-300]))
        elif kind == "t_gas":
            rows[:, 2] = draw(st.sampled_from([150.0, 199.0, 4001.0, 5000.0, 1e300]))
        elif kind == "swap" and n > 2:
            i = draw(st.integers(0, n - 2))
            rows[[i, i + 1]] = rows[[i + 1, i]]
        elif kind == "duplicate":
            i = draw(st.integers(0, n - 1))
            rows = np.insert(rows, i, rows[i], axis=0)
        elif kind == "shift":
            rows[:, 0] += draw(st.sampled_from([0.25, -1.0, 360.0, 1.0]))
        elif kind == "header":
            header = draw(st.sampled_from([
                "crank_angle_deg,p_cyl_Pa", "crank_angle_deg,p_cyl_bar,T_gas_K",
                "p_cyl_Pa,crank_angle_deg,T_gas_K", "crank_angle_deg,p_cyl_Pa,p_cyl_Pa",
                " crank_angle_deg , p_cyl_Pa , T_gas_K ", "crank_angle_deg;p_cyl_Pa;T_gas_K",
                ""]))
    body = [",".join(repr(float(x)) for x in r) for r in rows]
    ncol = len([c for c in header.split(",") if c.strip()])
    if ncol == 2:
        body = [",".join(line.split(",")[:2]) for line in body]
    text = "# a comment\n" + header + "\n" + "\n".join(body) + "\n"
    layout = draw(st.sampled_from(["plain"] * 6 + ["bom", "crlf", "blank_lines", "junk_row",
                                   "latin1", "empty", "only_header", "trailing_comma"]))
    if layout == "bom":
        return b"\xef\xbb\xbf" + text.encode()
    if layout == "crlf":
        return text.replace("\n", "\r\n").encode()
    if layout == "blank_lines":
        return text.replace("\n", "\n\n   \n").encode()
    if layout == "junk_row":
        return (text + "12,abc,3\n").encode()
    if layout == "latin1":
        return ("# température\n" + text).encode("latin-1")
    if layout == "empty":
        return b""
    if layout == "only_header":
        return (header + "\n").encode()
    if layout == "trailing_comma":
        return text.replace("\n", ",\n").encode()
    return text.encode()


@settings(FUZZ, max_examples=EXAMPLES["trace"])
@given(trace_text(), st.integers(0, 1))
def test_fuzz_traces(text, point):
    with contextlib.ExitStack() as stack:
        work = _workdir(stack)
        data = _case_data()
        (work / "mut.csv").write_bytes(text)
        data["operating_point"][point]["p_cyl"] = "mut.csv"
        case = work / "case.toml"
        case.write_text(_dump(data), encoding="utf-8")
        _check_then_run("trace", case, "run")


# ------------------------------------------------------------------ --set
# paths with values a user could mean (valid or near it), then hostile paths and values
SET_PLAUSIBLE = {
    "engine.bore": ["0.08", "0.0766", "0.5", "0.01"], "engine.cylinders": ["4", "2.5", "25"],
    "piston.land_diameter": ["[0.0764, 0.0759, 0.0759]", "[0.0764, 0.0759]", "[1, 2, 3]"],
    "rings.CR.end_gap": ["0.3e-3", "0.35e-3", "0", "1e-2"],
    "rings.SR.offset": ["-0.4e-3", "2e-3"], "rings.OCR.blade_height": ["0.2e-3", "0", "2e-3"],
    "rings.CR.material": ["grey_cast_iron", '"chromium_steel"', "unobtainium"],
    "rings.CR.surface.sigma": ["0.3e-6", "1e-3"], "oil": ["0W20", "0W30", "10W60"],
    "liner.temperature": ["[430, 420, 410, 400, 395, 390]", "[430, 420]", "[250, 800]"],
    "oil.vogel_c": ["-100", "200"], "oil.volatility.antoine_a": ["6.6", "12", "30", "13"],
    "oil.volatility.antoine_c": ["-14", "-300", "-400", "300"],
    "operating.speed": ["3000", "0", "1e5"], "operating.name": ['"p1"', '"C/R"', '"x.y"'],
    "operating.p_cyl": ['"traces/p_cyl_5000_25.csv"', '"/dev/zero"', '"/dev/stdin"',
                        '"missing.csv"', '"traces"'],
    "numerics.physics": ["gas_flow", "ring_pack", "both"],
    "numerics.crank_step": ["0.5", "2", "7", "0.001"],
    "numerics.profile_nodes": ["51", "5001", "5002"], "numerics.max_period": ["2", "0"],
    "consumption.diffusion": ["stokes_einstein", "kinetic", "magic"], "gas.kappa": ["1.3", "1"],
}
SET_PATHS = list(SET_PLAUSIBLE) + [
    "operating_point.x", "operating_point", "meta.x", "rings.C/R.end_gap", "rings.CR",
    "rings.NEW.kind", "engine.bore.x", "numerics", "a" * 300, "rings..x", ".", "engine."]
SET_VALUES = ["nan", "inf", "1e999", "1e300", "-1", "[]", "{a = 1}", "{}", "true", '""',
              "bare word", "=", "1_000", "0x10", '"a\\u0000b"', "[" * 40 + "]" * 40,
              "[" * 2000 + "]" * 2000, "1" * 5000]


@st.composite
def set_item(draw) -> str:
    path = draw(st.sampled_from(SET_PATHS))
    plausible = SET_PLAUSIBLE.get(path, [])
    value = draw(st.sampled_from(plausible * 3 + SET_VALUES))
    return f"{path}={value}"


@settings(FUZZ, max_examples=EXAMPLES["set"])
@given(st.lists(set_item(), min_size=1, max_size=2), st.sampled_from([""] * 7 + [" ", "=", "\n"]))
def test_fuzz_set_overrides(items, joiner):
    with contextlib.ExitStack() as stack:
        work = _workdir(stack)
        case = work / "case.toml"
        case.write_text(_dump(_case_data()), encoding="utf-8")
        if joiner == "=":
            items = [items[0].replace("=", "", 1)] + items[1:]
        elif joiner == "\n":
            items = items[:-1] + [items[-1] + "\nengine.bore = 5"]
        elif joiner == " ":
            items = [" " + items[0]] + items[1:]
        sets = [a for item in items for a in ("--set", item)]
        _check_then_run("set", case, "run", sets)


# ------------------------------------------------------------------ study files
def _study_data() -> dict:
    with open(STUDY, "rb") as fh:
        data = tomllib.load(fh)
    data["base"] = "base.toml"
    data["design"]["samples"] = 3
    # the base is the gas flow (fast): keep the parameters it reads (the others are
    # refused as unused, tests/test_field_physics.py)
    data["parameters"] = {p: t for p, t in data["parameters"].items()
                          if "gas_flow" in field_physics(p)}
    return data


def _study_base() -> dict:
    sections, ops = ea111_sections()
    data = copy.deepcopy(sections)
    data["operating_point"] = [copy.deepcopy(o) for o in ops
                               if o["name"] in ("2500rpm_100%", "5000rpm_100%")]
    return data


@st.composite
def study_mutation(draw):
    kind = draw(st.sampled_from(["design", "param", "param", "new_param", "points", "base",
                                 "unknown", "base_case"]))
    if kind == "design":
        key = draw(st.sampled_from(["kind", "samples", "seed", "levels"]))
        value = draw(st.sampled_from(
            {"kind": ["monte_carlo", "sobol", "saltelli", "grid", "latin_hypercube", "lhs", 1],
             "samples": [1, 2, 4, 0, -3, 2.5, "many", 10 ** 12, True],
             "seed": [0, -1, 2 ** 70, "x", 1.5], "levels": [2, 3, 1, 0, "x"]}[key]))
        return f"design.{key} = {value!r}", \
            lambda s, b, w: s["design"].__setitem__(key, value)
    if kind == "param":
        p = draw(st.sampled_from(list(_study_data()["parameters"])))
        field = draw(st.sampled_from(["distribution", "nominal", "tolerance",
                                      "sigma_fraction", "lower", "upper", "mean", "sigma"]))
        value = draw(st.sampled_from(["normal", "uniform", "lognormal", "tolerance", "cauchy",
                                      0.0, -1.0, 1e-3, 1e300, float("nan"), "x", [1.0], 3.0e-4,
                                      1.0]))
        return f"{p}.{field} = {value!r}", \
            lambda s, b, w: s["parameters"][p].__setitem__(field, value)
    if kind == "new_param":
        path, table = draw(st.sampled_from([
            ("numerics.crank_step", {"values": [0.5, 1.0]}),
            ("numerics.crank_step", {"distribution": "uniform", "lower": 0.5, "upper": 2.0}),
            ("numerics.max_substeps", {"values": [1000, 20000]}),
            ("rings.OCR.blade_height", {"values": [0.0, 0.25e-3]}),
            ("rings.OCR.blade_height", {"distribution": "uniform", "lower": 0.2e-3,
                                        "upper": 0.3e-3}),
            ("oil.volatility.antoine_a", {"distribution": "uniform", "lower": 6.0,
                                          "upper": 30.0}),
            ("rings.C/R.end_gap", {"distribution": "uniform", "lower": 1e-4, "upper": 2e-4}),
            ("numerics.profile_nodes", {"values": [11, 5001]}),
            ("operating.name", {"values": [1.0]}),
            ("engine.bore", {"distribution": "uniform", "lower": 0.07, "upper": 0.08})]))
        return f"parameter {path}", lambda s, b, w: s["parameters"].__setitem__(path, table)
    if kind == "points":
        value = draw(st.sampled_from([["5000rpm_100%"], ["2500rpm_100%", "5000rpm_100%"],
                                      [], "2500rpm_100%", ["nope"], ["2500rpm_100%"] * 2,
                                      [1], "C/R"]))
        return f"operating_points = {value!r}", \
            lambda s, b, w: s.__setitem__("operating_points", value)
    if kind == "base":
        value = draw(st.sampled_from(["/dev/zero", "/dev/stdin", "missing.toml", "study.toml",
                                      "traces", 5, "fifo.toml"]))

        def set_base(s, b, w):
            if value == "fifo.toml":
                os.mkfifo(w / value)
            s["base"] = value
        return f"base = {value!r}", set_base
    if kind == "unknown":
        return "unknown key", lambda s, b, w: s.__setitem__("colour", 1)
    mutation = draw(case_mutation())
    return f"base case: {mutation[0]}", lambda s, b, w: mutation[1](b, w)


@settings(FUZZ, max_examples=EXAMPLES["study"])
@given(st.lists(study_mutation(), min_size=1, max_size=2))
def test_fuzz_study_files(mutations):
    with contextlib.ExitStack() as stack:
        work = _workdir(stack)
        study, base = _study_data(), _study_base()
        for _, apply in mutations:
            try:
                apply(study, base, work)
            except (KeyError, IndexError, TypeError, AttributeError, FileExistsError):
                pass
        (work / "base.toml").write_text(_dump(base), encoding="utf-8")
        target = work / "study.toml"
        target.write_text(_dump(study), encoding="utf-8")
        _check_then_run("study", target, "study")


def test_fuzz_found_every_class_it_must_see():
    """The fuzzing is not vacuous: it ran valid inputs and refused bad ones (runs after
    the fuzz tests of this module: pytest keeps the file's order)."""
    total = sum(TALLY.values(), Counter())
    assert total["inputs"] == sum(EXAMPLES.values())
    assert total["run valid"] >= 20 and total["run error"] >= 100
    assert total["study valid"] >= 3 and total["study error"] >= 5
    assert total["check valid, run rejects"] == 0
