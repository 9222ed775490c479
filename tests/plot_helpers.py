"""Synthetic stores in store schema 3 (/work/prompts/schema.md), written with h5py, for the
plot tests: physically plausible shapes and magnitudes, not model results.

``write_run_store``: 4 operating points (2500/3500/5000 rpm at full load, 3500 rpm at
half load), 3 rings, 720 crank angles; ``ring_pack=False`` gives a gas-flow-only store.
``write_study_store``: 2 operating points, 3 parameters, 16 samples; design
"saltelli", "latin_hypercube" or "grid" (full factorial 4 x 2 x 2).
"""
from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STR = h5py.string_dtype("utf-8")
RINGS = ["CR", "SR", "OCR"]
VOLUMES = ["behind_CR", "second_land", "behind_SR"]
OPS = [("2500rpm_100%", 2500.0, 1.0), ("3500rpm_100%", 3500.0, 1.0),
       ("5000rpm_100%", 5000.0, 1.0), ("3500rpm_50%", 3500.0, 0.5)]
STUDY_POINTS = [("2500rpm_100%", 2500.0, 1.0), ("5000rpm_100%", 5000.0, 1.0)]
PARAMS = [  # name, units, nominal, lower, upper
    ("rings.CR.end_gap", "m", 0.30e-3, 0.20e-3, 0.40e-3),
    ("rings.CR.tangential_force", "N", 11.0, 9.0, 13.0),
    ("liner.surface.sigma", "m", 0.5e-6, 0.2e-6, 0.8e-6),
]


class _Writer:
    """Root-level netCDF-style datasets with dimension scales, units, long_name."""

    def __init__(self, f: h5py.File):
        self.f = f

    def dim(self, name, data, unit="1"):
        data = np.asarray(data)
        text = data.dtype.kind in "UO"
        ds = self.f.create_dataset(name, data=data.astype(object) if text else data,
                                   dtype=STR if text else None)
        ds.make_scale(name)
        ds.attrs.update(units=unit, long_name=name.replace("_", " "))

    def var(self, name, dims, data, unit, coords=True, **attrs):
        data = np.asarray(data)
        text = data.dtype.kind in "UO"
        ds = self.f.create_dataset(name, data=data.astype(object) if text else data,
                                   dtype=STR if text else None)
        for i, d in enumerate(dims):
            ds.dims[i].attach_scale(self.f[d])
        ds.attrs.update(units=unit, long_name=name.replace("_", " "), **attrs)
        if coords and "case" in dims and name not in self.case_coords:
            ds.attrs["coordinates"] = " ".join(self.case_coords)

    case_coords = ("case_name", "engine_speed", "load")


def _root_attrs(f, kind: str, **extra) -> None:
    f.attrs.update(Conventions="CF-1.8", store_version=3, store_kind=kind,
                   title=f"ringsim-ti {kind} results (synthetic test store)",
                   history="plot_helpers.py", command_line="plot_helpers.py",
                   ringsim_ti_version="0.1.0", taichi_version="1.7.4", arch="cpu",
                   created="2026-12-15T00:00:00+00:00",
                   case_file=str(ROOT / "cases" / "ea111" / "engine_map.toml"),
                   case_file_toml="[engine]\n", **extra)
    f.create_group("bookkeeping")


def _cylinder(phi, speed, load):
    """Cylinder pressure [Pa]: polytropic compression of a 10.3:1 engine plus a
    combustion bump after firing TDC (360 deg), larger at full load."""
    theta = np.radians(phi)
    lam, eps = 0.315, 10.3
    s = 1 - np.cos(theta) + (1 - np.sqrt(1 - (lam * np.sin(theta)) ** 2)) / lam
    v = 1 + (eps - 1) * s / 2
    p_in = 0.5e5 + 0.5e5 * load
    p = p_in * (eps / v) ** 1.32
    burn = 25e5 * load * (1.2 - speed / 12500) * np.exp(-((phi - 372) / 18) ** 2)
    return np.maximum(p, 1.0e5) + burn


def _flags(w, n, **kw):
    w.var("converged", ("case",), np.ones(n, np.int8), "1", flag_values=np.array([0, 1], np.int8),
          flag_meanings="not_converged converged")
    w.var("status", ("case",), np.zeros(n, np.int8), "1",
          flag_values=np.arange(5, dtype=np.int8),
          flag_meanings="ok not_periodic failed rejected not_run")
    w.var("status_reason", ("case",), np.array([""] * n, dtype=object), "1")
    w.var("cycles", ("case",), np.full(n, 5, np.int32), "1")
    w.var("period", ("case",), np.ones(n, np.int32), "1")


def _gas_traces(w, phi, speed, load):
    pc = np.stack([_cylinder(phi, s, ld) for s, ld in zip(speed, load)])
    lag = np.stack([np.roll(p, 3) for p in pc])
    pir = np.stack([0.97 * lag + 2e4, 0.25 * np.roll(pc, 25, axis=1) + 1e5,
                    0.12 * np.roll(pc, 40, axis=1) + 1e5], axis=1)
    w.var("p_cyl", ("case", "crank_angle"), pc, "Pa")
    w.var("p_interring", ("case", "volume", "crank_angle"), pir, "Pa")
    bump = np.exp(-((phi - 380) / 40) ** 2)
    w.var("mdot_blowby", ("case", "crank_angle"), 2.0e-4 * load[:, None] * bump, "kg/s")
    w.var("mdot_blowback", ("case", "crank_angle"),
          2.0e-5 * np.exp(-((phi - 500) / 30) ** 2) * np.ones((len(speed), 1)), "kg/s")
    flank = np.tanh(5 * np.sin(np.radians(phi)))[None, None, :] * np.ones((len(speed), 3, 1))
    flank[:, -1] = np.nan                                   # the oil ring: not modelled
    w.var("ring_flank", ("case", "ring", "crank_angle"), flank, "1",
          valid_min=-1.0, valid_max=1.0)
    w.var("piston_position", ("case", "crank_angle"),
          0.04345 * (1 - np.cos(np.radians(phi))) * np.ones((len(speed), 1)), "m")
    w.var("piston_velocity", ("case", "crank_angle"),
          0.04345 * np.radians(6 * speed[:, None]) * np.sin(np.radians(phi)), "m/s")
    return pir


def _ring_pack(w, phi, speed, load):
    n = len(speed)
    u = np.abs(np.sin(np.radians(phi)))[None, None, :]
    ring_h = np.array([0.6e-6, 1.0e-6, 0.55e-6])[None, :, None]
    moft = ring_h * (0.3 + 2.0 * u) * (speed[:, None, None] / 2500) ** 0.5
    sign = np.sign(np.sin(np.radians(phi)))[None, None, :]
    hd = sign * np.array([6.0, 5.0, 7.0])[None, :, None] * u * np.ones((n, 1, 1))
    ct = sign * np.array([8.0, 6.0, 7.5])[None, :, None] * (1 - u) ** 4 * np.ones((n, 1, 1))
    rc = ("case", "ring", "crank_angle")
    for name, data, unit in (("moft", moft, "m"), ("f_friction_hd", hd, "N"),
                             ("f_friction_ct", ct, "N"), ("f_hd", 40 * u + 0 * moft, "N"),
                             ("f_ct", 30 * (1 - u) + 0 * moft, "N"), ("f_gas", 20 + 0 * moft, "N"),
                             ("x_inlet", -0.4e-3 + 0 * moft, "m"), ("x_outlet", 0.3e-3 + 0 * moft, "m"),
                             ("oil_film_left", 0.5 * moft, "m")):
        w.var(name, rc, data, unit)
    fhd = np.array([10.0e3, 8.7e3, 11.3e3])[None, :] * (speed[:, None] / 2500) ** 0.5
    fct = np.array([11.4e3, 9.9e3, 11.3e3])[None, :] * (2500 / speed[:, None]) ** 0.3
    w.var("fmep_hd", ("case", "ring"), fhd, "Pa")
    w.var("fmep_ct", ("case", "ring"), fct, "Pa")
    w.var("fmep", ("case", "ring"), fhd + fct, "Pa")
    for name, data in (("fmep_pack_hd", fhd.sum(1)), ("fmep_pack_ct", fct.sum(1)),
                       ("fmep_pack", (fhd + fct).sum(1))):
        w.var(name, ("case",), data, "Pa")
    w.var("moft_min", ("case", "ring"), moft.min(axis=2), "m")
    src = {"evaporation": 0.8, "blowback": 0.5, "throwoff": 1.1, "top_land": 0.3}
    total = 0
    for k, v in src.items():
        loc = v * load * (speed / 2500)
        total = total + loc
        w.var(f"loc_{k}", ("case",), loc, "g/h")
    w.var("loc_total", ("case",), total, "g/h")
    for k in ("evaporation", "blowback_oil", "throwoff", "top_land"):
        w.var(f"mdot_{k}", ("case", "crank_angle"),
              1e-7 * np.exp(-((phi - 360) / 60) ** 2) * load[:, None], "kg/s")


def write_run_store(path: Path, ring_pack: bool = True, scale: float = 1.0,
                    ops=OPS) -> Path:
    """A run store of ``ops`` (name, speed [rpm], load [1]); ``scale`` multiplies the
    blow-by and fmep (a variant for --compare)."""
    phi = np.arange(720.0)
    names = np.array([o[0] for o in ops], dtype=object)
    speed = np.array([o[1] for o in ops])
    load = np.array([o[2] for o in ops])
    n = len(ops)
    with h5py.File(path, "w") as f:
        _root_attrs(f, "run")
        w = _Writer(f)
        w.dim("case", np.arange(n))
        w.dim("crank_angle", phi, "deg")
        w.dim("volume", np.array(VOLUMES, dtype=object))
        w.dim("ring", np.array(RINGS, dtype=object))
        w.var("case_name", ("case",), names, "1")
        w.var("engine_speed", ("case",), speed, "rpm")
        w.var("load", ("case",), load, "1")
        pir = _gas_traces(w, phi, speed, load)
        w.var("blowby", ("case",), scale * (14.0 - speed / 500) * load, "l/min")
        w.var("p_interring_max", ("case", "volume"), pir.max(axis=2), "Pa")
        _flags(w, n)
        if ring_pack:
            _ring_pack(w, phi, speed, load)
            for name in ("fmep", "fmep_hd", "fmep_ct", "fmep_pack", "fmep_pack_hd",
                         "fmep_pack_ct"):
                f[name][...] = f[name][()] * scale
    return path


def _design(kind: str, n: int, rng) -> np.ndarray:
    """(n, 3) unit-cube samples; "grid": the full factorial 4 x 2 x 2 (n ignored)."""
    if kind == "grid":
        axes = np.meshgrid(np.linspace(0, 1, 4), [0.0, 1.0], [0.0, 1.0], indexing="ij")
        return np.column_stack([a.ravel() for a in axes])
    return rng.random((n, 3))


def _study_outputs(x: np.ndarray, speed: np.ndarray, load: np.ndarray) -> dict:
    gap, force, sigma = x.T
    bb = (14.0 - speed / 500) * load * (gap / 0.3e-3) ** 1.5
    fmep = np.stack([force / 11.0 * 20e3 * (sigma / 0.5e-6) ** 0.3,
                     0 * gap + 18.6e3, 0 * gap + 22.6e3], axis=1)
    return {"blowby": bb, "fmep": fmep, "fmep_pack": fmep.sum(1),
            "moft_min": np.stack([0.4e-6 * (0.5e-6 / sigma) ** 0.5, 0 * gap + 0.9e-6,
                                  0 * gap + 0.54e-6], axis=1),
            "loc_total": 2.0 * (gap / 0.3e-3) * speed / 2500,
            "p_interring_max": np.stack([30e5 + 0 * gap, 8e5 * gap / 0.3e-3, 3e5 + 0 * gap], 1)}


OUT_LABELS = ["blowby", "fmep_pack", "fmep[CR]", "fmep[SR]", "fmep[OCR]", "moft_min[CR]",
              "loc_total", "p_interring_max[second_land]"]


def write_study_store(path: Path, design: str = "saltelli", samples: int = 16,
                      seed: int = 3) -> Path:
    """A study store of 2 points x ``samples`` samples of the 3 PARAMS."""
    rng = np.random.default_rng(seed)
    unit = _design(design, samples, rng)
    lo = np.array([p[3] for p in PARAMS])
    hi = np.array([p[4] for p in PARAMS])
    x = lo + (hi - lo) * unit
    P, N = len(STUDY_POINTS), len(unit)
    xs = np.repeat(x, P, axis=0)
    speed = np.tile([p[1] for p in STUDY_POINTS], N)
    load = np.tile([p[2] for p in STUDY_POINTS], N)
    names = np.array([p[0] for p in STUDY_POINTS] * N, dtype=object)
    outs = _study_outputs(xs, speed, load)
    with h5py.File(path, "w") as f:
        _root_attrs(f, "study", design=design, samples=N, seed=seed,
                    nominal_case="engine_map")
        w = _Writer(f)
        w.case_coords = ("case_name", "engine_speed", "load", "sample", "operating_point")
        w.dim("case", np.arange(N * P))
        w.dim("volume", np.array(VOLUMES, dtype=object))
        w.dim("ring", np.array(RINGS, dtype=object))
        w.dim("parameter", np.array([p[0] for p in PARAMS], dtype=object))
        w.dim("point", names[:P])
        w.dim("output", np.array(OUT_LABELS, dtype=object))
        w.var("case_name", ("case",), names, "1")
        w.var("operating_point", ("case",), names, "1")
        w.var("sample", ("case",), np.repeat(np.arange(N), P), "1")
        w.var("engine_speed", ("case",), speed, "rpm")
        w.var("load", ("case",), load, "1")
        for j, (name, u, nom, a, b) in enumerate(PARAMS):
            w.var(name, ("case",), xs[:, j], u, study_parameter=1, nominal=nom, lower=a,
                  upper=b, distribution=f"tolerance {nom} +/- {(b - a) / 2:g}, sigma 1/3")
        for name, data in outs.items():
            dims = ("case",) if data.ndim == 1 else \
                ("case", "ring" if name in ("fmep", "moft_min") else "volume")
            w.var(name, dims, data, {"blowby": "l/min", "loc_total": "g/h",
                                     "moft_min": "m"}.get(name, "Pa"))
        _flags(w, N * P)
        w.var("warm_started", ("case",), np.zeros(N * P, np.int8), "1")
        shape = (P, len(OUT_LABELS), len(PARAMS))
        w.var("spearman", ("point", "output", "parameter"), rng.uniform(-1, 1, shape), "1")
        if design == "saltelli":
            s1 = rng.uniform(0, 0.6, shape)
            w.var("sobol_first", ("point", "output", "parameter"), s1, "1")
            w.var("sobol_total", ("point", "output", "parameter"), s1 + 0.1, "1")
            w.var("sobol_first_conf", ("point", "output", "parameter"), 0.2 + 0 * s1, "1")
            w.var("sobol_total_conf", ("point", "output", "parameter"), 0.15 + 0 * s1, "1")
    return path
