"""Case files: typed, validated case objects built from TOML.

A case file describes one engine with its piston, ring pack, liner and oil,
and lists one or more operating points; each operating point becomes one case
of the batch. Settings are layered:

1. package defaults (the dataclass defaults below: the one place they live),
2. the case file,
3. the operating point's own overrides (any section table inside an
   ``[[operating_point]]``, e.g. ``[operating_point.piston]``),
4. ``--set PATH=VALUE`` from the command line (``rings.CR.end_gap=0.3e-3``,
   ``oil=0W20``, ``operating.speed=3000``).

Everything is validated before any kernel runs: missing or unknown fields,
wrong types, NaN, values out of their physical range, and cross-field rules
(land diameter below the bore, list lengths matching the ring count...). Each
error is an :class:`~ringsim_ti.errors.InputError` naming file, field, value
and what is allowed. SI units throughout; crank angles in degrees.
"""
from __future__ import annotations

import copy
import functools
import dataclasses
import math
import os
import stat
import sys
import typing
from dataclasses import dataclass, field
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from . import thermal_geometry
from .errors import InputError

REQUIRED = dataclasses.MISSING
LIBRARY_PATH = Path(__file__).with_name("data") / "library.toml"

# ---------------------------------------------------------------- input limits
# Why each bound (an input past one is refused with one line, before anything runs):
# the EA111 map of 24 points is 10 kB; 4 MiB holds thousands of operating points, and
# anything larger is not a hand-written case or study file (e.g. /dev/zero, a data dump)
CASE_FILE_MAX_BYTES = 4 * 2 ** 20
# a case file nests 6 levels (operating_point array > point > rings > CR > surface >
# value); 16 leaves room for meta tables and stops pathological nesting long before
# Python's recursion limit (deep TOML arrays overflow the parser's stack)
NESTING_MAX = 16
# names become labels in stores (dimension values, variable names such as fmep_<ring>)
# and in the summary table: a label, not a text; HDF5 reads "/" as a group separator
NAME_MAX_CHARS = 64
# a file path: the Linux PATH_MAX
PATH_MAX_CHARS = 4096


def q(unit: str, doc: str, default=REQUIRED, lo=None, hi=None, lo_open=False, hi_open=False,
      choices=None, library=None, text=None):
    """A case-file field: unit, description, default and allowed range.

    ``lo``/``hi`` bound the value (or every element of a list); ``*_open``
    makes the bound exclusive. ``choices`` lists legal strings. ``library``
    names a table of ``library.toml`` from which a string value is looked up.
    ``text`` checks a free string: ``"name"`` (a label, see :func:`check_name`)
    or ``"path"`` (a file path).
    """
    meta = dict(unit=unit, doc=doc, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                choices=choices, library=library, text=text)
    if default is REQUIRED:
        return field(metadata=meta)
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda d=default: copy.deepcopy(d), metadata=meta)
    return field(default=default, metadata=meta)


def sub(cls, doc: str, library=None, default=REQUIRED):
    """A nested section (optionally selectable by name from ``library.toml``)."""
    meta = dict(unit="", doc=doc, library=library, lo=None, hi=None, lo_open=False,
                hi_open=False, choices=None)
    if default is REQUIRED:
        return field(metadata=meta)
    return field(default_factory=default, metadata=meta)


# ---------------------------------------------------------------- sections
@dataclass(frozen=True, kw_only=True)
class Engine:
    bore: float = q("m", "cylinder bore", lo=0.02, hi=1.0)
    stroke: float = q("m", "piston stroke", lo=0.02, hi=2.0)
    conrod_length: float = q("m", "con-rod length, big-end to small-end centre", lo=0.02, hi=5.0)
    compression_ratio: float = q("1", "geometric compression ratio", lo=4.0, hi=30.0)
    pin_offset: float = q("m", "piston-pin offset towards the thrust side", 0.0, lo=-0.05, hi=0.05)
    cylinders: int = q("1", "number of cylinders (blow-by and oil consumption are engine totals)",
                       1, lo=1, hi=24)


@dataclass(frozen=True, kw_only=True)
class Piston:
    land_diameter: list[float] = q(
        "m", "hot land diameters from the top: top land, second land, ... (one per ring); "
        "required unless cold_land_diameter is given, from which they are derived",
        [], lo=0.0, lo_open=True)
    land_volume: list[float] = q(
        "m^3", "gas volume of each land (top-land crevice, interring lands), same order",
        lo=0.0, lo_open=True)
    land_temperature: list[float] = q("K", "land surface temperature, same order (the leaking "
                                      "gas takes the piston temperature)", lo=250.0, hi=900.0)
    groove_temperature: list[float] = q("K", "ring-groove temperature, one per ring from the top",
                                        lo=250.0, hi=900.0)
    land_height: list[float] = q("m", "axial height of each land, same order (top land above "
                                 "the top ring, then the land above each further ring)",
                                 lo=0.0, hi=0.05, lo_open=True)
    flank_seal_gap: float = q("m", "flanks' finish: the smallest gap the gas finds between "
                              "ring side and groove flank (flatness and roughness of both "
                              "faces), added to the gap the ring's position leaves", 1.0e-6,
                              lo=0.0, hi=1e-4)
    # --- flank contact of the rings' axial motion (kernels/ring_axial.py) ---
    # ring side faces are lapped or ground (Rq ~0.2 um), groove flanks fine-turned
    # (Rq ~0.3-0.4 um): composite sqrt(0.2^2 + 0.35^2) ~ 0.4 um
    flank_roughness: float = q("m", "composite rms summit roughness of ring side face and "
                               "groove flank (Greenwood-Tripp flank contact)", 0.4e-6,
                               lo=1e-9, hi=1e-5)
    # ~1e10 m^-2 as for the running faces; with the radius below eta beta sigma = 0.04,
    # inside Greenwood & Tripp's 0.03-0.05 of engineering surfaces
    flank_summit_density: float = q("1/m^2", "asperity summit density of the flank pair",
                                    1.0e10, lo=1e8, hi=1e13)
    flank_summit_radius: float = q("m", "asperity summit radius of the flank pair", 1.0e-5,
                                   lo=1e-8, hi=1e-3)
    youngs_modulus: float = q("Pa", "Young's modulus of the piston alloy at the grooves "
                              "(eutectic Al-Si, ~75 GPa at 200-250 C)", 7.5e10, lo=1e9, hi=1e12)
    poisson_ratio: float = q("1", "Poisson's ratio of the piston alloy", 0.33, lo=0.0, hi=0.5,
                             hi_open=True)
    # the flank is taken dry (the land and groove oil are not modelled): an oil-wetted
    # flank absorbs a landing ring's impact; 1 = critically damped, no rebound (stated)
    flank_damping_ratio: float = q("1", "damping ratio of the flank contact", 1.0, lo=0.0,
                                   hi=10.0)
    # -- thermal part-load geometry (ringsim_ti/thermal_geometry.py): cold lands and the
    # piston alloy's expansion; Al-Si eutectic piston alloy (AlSi12CuMgNi, MAHLE M124
    # class): mean coefficient 20.5-21.5e-6 1/K from 20 to 200 degC, 21.5-22.5e-6 to
    # 300 degC (piston makers' alloy sheets); 21.0e-6 for lands at 150-250 degC
    cold_land_diameter: list[float] = q(
        "m", "cold land diameters at reference_temperature, same order as land_diameter; "
        "when given, the hot ones are derived: d_cold (1 + thermal_expansion (T_land - "
        "T_ref)) with T_land = land_temperature (give either this or land_diameter)",
        [], lo=0.0, lo_open=True)
    thermal_expansion: float = q("1/K", "mean linear thermal expansion coefficient of the "
                                 "piston alloy from reference_temperature to the land "
                                 "temperatures", 21.0e-6, lo=0.0, hi=1e-4)
    reference_temperature: float = q("K", "temperature of the cold measurements "
                                     "(cold_land_diameter, rings.<name>.cold_end_gap)",
                                     293.15, lo=200.0, hi=400.0)


@dataclass(frozen=True, kw_only=True)
class Material:
    youngs_modulus: float = q("Pa", "Young's modulus", lo=1e9, hi=1e12)
    poisson_ratio: float = q("1", "Poisson's ratio", lo=0.0, hi=0.5, hi_open=True)
    density: float = q("kg/m^3", "density", lo=500.0, hi=25000.0)
    thermal_expansion: float = q("1/K", "mean linear thermal expansion coefficient from "
                                 "piston.reference_temperature to the running temperature "
                                 "(derived end gaps)", lo=0.0, hi=1e-4)


@dataclass(frozen=True, kw_only=True)
class Surface:
    sigma: float = q("m", "RMS roughness Sq", lo=1e-9, hi=1e-5)
    summit_density: float = q("1/m^2", "asperity summit density (Sds)", lo=1e8, hi=1e13)
    summit_radius: float = q("m", "asperity summit radius (1/Ssc)", lo=1e-8, hi=1e-3)
    peklenik: float = q("1", "Peklenik number gamma (orientation; >1 longitudinal)",
                        lo=1.0 / 9.0, hi=9.0)
    # Greenwood-Tripp needs the rms of the summit heights, which is below the rms of the
    # surface heights (about 0.6-0.9 of it for ground and honed surfaces); the thesis
    # uses the rms roughness, the default here. A user with a summit analysis sets it.
    summit_sigma: float = q("m", "rms summit height for the asperity contact (0: the rms "
                            "roughness sigma, as the thesis)", 0.0, lo=0.0, hi=1e-5)


@dataclass(frozen=True, kw_only=True)
class Ring:
    kind: str = q("", "ring type", choices=("compression", "scraper", "oil_control"))
    height: float = q("m", "axial ring height", lo=1e-4, hi=1e-2)
    width: float = q("m", "radial ring width", lo=1e-4, hi=2e-2)
    end_gap: float = q("m", "hot end gap in the bore; required unless cold_end_gap is given "
                       "(0: not given)", 0.0, lo=0.0, hi=5e-3, lo_open=True)
    cold_end_gap: float = q("m", "end gap of the ring closed in a bore at "
                            "piston.reference_temperature; when given, the hot end gap is "
                            "derived from the ring (at its groove temperature) and liner "
                            "(at the ring's TDC position) expansion (give either this or "
                            "end_gap; 0: not given)", 0.0, lo=0.0, hi=5e-3, lo_open=True)
    side_clearance: float = q("m", "total axial clearance ring-groove", lo=1e-6, hi=5e-4)
    back_volume: float = q("m^3", "gas volume behind the ring in its groove", lo=0.0, lo_open=True)
    tangential_force: float = q("N", "tangential (pretension) force", lo=0.0, hi=500.0, lo_open=True)
    crown_height: float = q("m", "crown height of the offset-parabola face (eq. 23)",
                            lo=0.0, hi=1e-4, lo_open=True)
    offset: float = q("m", "offset of the parabola vertex from the ring centre (eq. 23), "
                      "positive towards the combustion chamber (thesis sign: the scraper's "
                      "-0.5 mm puts its vertex near the lower edge)", 0.0, lo=-5e-3, hi=5e-3)
    blade_height: float = q("m", "rail height of a three-piece oil ring (0: single face)", 0.0,
                            lo=0.0, hi=5e-3)
    contact_friction: float = q("1", "boundary friction coefficient c_f (eq. 49)", 0.2,
                                lo=0.0, hi=1.0)
    # the gas flow alone has no films: its rings' axial balance takes liner friction as
    # this coefficient times the radial load. 0.05 is the cycle mean of friction over
    # radial load of the coupled model's top ring at 2500 rpm WOT (order of magnitude of
    # mixed lubrication); the coupled ring pack uses its films' friction instead
    gas_model_friction: float = q("1", "liner friction coefficient of the gas-flow-only "
                                  "physics (axial force on the ring)", 0.05, lo=0.0, hi=1.0)
    material: Material = sub(Material, "ring material", library="materials")
    surface: Surface = sub(Surface, "ring running-face surface", library="surfaces")


@dataclass(frozen=True, kw_only=True)
class Liner:
    temperature_position: list[float] = q(
        "m", "positions along the liner from the top ring's TDC position, increasing", lo=0.0)
    temperature: list[float] = q("K", "liner surface temperature at those positions",
                                 lo=250.0, hi=700.0)
    oil_supply: float = q("m", "oil film below the oil control ring, restored at every TDC "
                          "(the splash supply of thesis ch. 6.5); also the film a three-piece "
                          "ring's rail meets at its edge facing the oil-filled space between "
                          "the rails", 10.0e-6, lo=0.0, hi=1e-3)
    material: Material = sub(Material, "liner material", library="materials")
    surface: Surface = sub(Surface, "liner surface", library="surfaces")


@dataclass(frozen=True, kw_only=True)
class Volatility:
    molar_mass: float = q("kg/mol", "mean molar mass of the base stock", lo=0.05, hi=2.0)
    antoine_a: float = q("1", "Antoine A, log10(p/bar) = A - B/(T/K + C)", lo=-20.0, hi=30.0)
    antoine_b: float = q("K", "Antoine B", lo=0.0, hi=1e5)
    antoine_c: float = q("K", "Antoine C", lo=-300.0, hi=300.0)
    effective_density: float = q("kg/m^3", "effective molecular density (eq. 123)",
                                 lo=100.0, hi=2000.0)


@dataclass(frozen=True, kw_only=True)
class Oil:
    vogel_a: float = q("Pa s", "Vogel a in eta = a exp(b/(T - c)), T in degC (eq. 133)",
                       lo=1e-7, hi=1.0, lo_open=True)
    vogel_b: float = q("degC", "Vogel b", lo=1.0, hi=1e5)
    vogel_c: float = q("degC", "Vogel c (must stay below every temperature used)",
                       lo=-273.15, hi=0.0, lo_open=True)
    density: float = q("kg/m^3", "oil density", lo=500.0, hi=1200.0)
    volatility: Volatility = sub(Volatility, "oil volatility data for evaporation")
    name: str = q("", "oil name (set when taken from the built-in table)", "", text="name")


@dataclass(frozen=True, kw_only=True)
class Gas:
    molar_mass: float = q("kg/mol", "molar mass of the blow-by gas (eq. 119: stoichiometric "
                          "octane products)", 0.028607, lo=0.002, hi=0.2)
    kappa: float = q("1", "isentropic exponent of the blow-by gas", 1.4, lo=1.0, hi=1.7,
                     lo_open=True)


@dataclass(frozen=True, kw_only=True)
class Operating:
    speed: float = q("rpm", "engine speed", lo=100.0, hi=20000.0)
    load: float = q("1", "load as a fraction of full-load power", lo=0.0, hi=1.5, lo_open=True)
    p_cyl: str = q("", "CSV file of the cylinder pressure trace (crank_angle_deg, p_cyl_Pa "
                   "[, T_gas_K]), relative to the case file; 0..720 deg, firing TDC at 360 deg",
                   text="path")
    crankcase_pressure: float = q("Pa", "crankcase pressure", 101325.0, lo=1e4, hi=1e6)
    fuel_flow: float = q("kg/s", "measured fuel flow of the engine (all cylinders), for the "
                         "oil consumption to fuel ratio (0: not known)", 0.0, lo=0.0, hi=10.0)
    name: str = q("", "label of the operating point (default: <speed>rpm_<load %>)", "",
                  text="name")


@dataclass(frozen=True, kw_only=True)
class Numerics:
    crank_step: float = q("deg", "crank-angle step of the cycle (720 must be a multiple)", 1.0,
                          lo=0.01, hi=10.0)
    profile_nodes: int = q("1", "nodes over a ring face for the Reynolds equation", 201,
                           lo=11, hi=5001)
    cycle_tolerance: float = q("1", "cycle convergence: max change of the interring pressures "
                               "between cycles relative to their peak, and of every ring's "
                               "minimum film at the cycle end (eq. 106)", 1e-3, lo=1e-12,
                               hi=0.1)
    min_cycles: int = q("1", "cycles always run before convergence is checked", 2, lo=2, hi=100)
    max_cycles: int = q("1", "cycle limit; a case not periodic by then is marked failed", 30,
                        lo=2, hi=1000)
    max_period: int = q("1", "coupled ring pack: longest limit cycle accepted as periodic: a "
                        "case whose last k cycles each repeat the cycle k before (k <= "
                        "max_period) is converged, its outputs the mean over the k cycles (the "
                        "gas flow alone is checked over one cycle)", 6, lo=1, hi=20)
    max_substeps: int = q("1", "limit of RK4 sub-steps per crank step (stiff groove flows)",
                          20000, lo=1, hi=10**7)
    stability_factor: float = q("1", "RK4 sub-step size as a fraction of the stability limit "
                                "estimate (eigenvalue x step <= 2.785)", 0.5, lo=0.01, hi=1.0)
    oil_tolerance: float = q("1", "coupled ring pack: cycle convergence of the oil balance: "
                             "the oil held on the liner, in the pools and films may change "
                             "over the (limit) cycle by at most this fraction of the oil "
                             "consumed in it (what is still accumulating ends as oil "
                             "consumption: the relative LOC error left)", 0.02, lo=1e-9,
                             hi=10.0)
    oil_acceleration: str = q("", "coupled ring pack: extrapolate the slow build-up of the "
                              "oil between the rings towards its periodic state (Aitken, "
                              "ringsim_ti/acceleration.py) or run plain cycles", "aitken",
                              choices=("aitken", "off"))
    physics: str = q("", "models run: the coupled ring pack, or the labyrinth gas flow alone "
                     "(fast blow-by studies)", "ring_pack", choices=("ring_pack", "gas_flow"))
    newton_tolerance: float = q("1", "radial equilibrium: relative force residual", 1e-5,
                                lo=1e-12, hi=1e-2)
    newton_max_iterations: int = q("1", "radial equilibrium: Newton iteration limit", 100,
                                   lo=2, hi=1000)
    newton_damping: float = q("1", "initial (largest) Newton damping factor", 1.0, lo=0.05,
                              hi=1.0)
    # 25 um: a tenth of the thinnest face (the 0.25 mm oil-ring rail). The oil a
    # face meets in a crank step is counted in whole nodes, so on a coarse grid
    # it jumps from step to step; at 0.5 mm that alone made the starved faces
    # flicker and most coupled EA111 points settle on spurious 2-5 cycle limit
    # cycles (grid study in cases/ea111/README.md).
    liner_node_spacing: float = q("m", "spacing of the liner oil-film nodes", 25e-6,
                                  lo=1e-6, hi=5e-3)
    film_min: float = q("m", "smallest minimum film the Newton search may reach", 1e-9,
                        lo=1e-12, hi=1e-6, lo_open=True)
    film_max: float = q("m", "largest minimum film the Newton search may reach", 1e-3,
                        lo=1e-6, hi=1e-2)


@dataclass(frozen=True, kw_only=True)
class Consumption:
    diffusion: str = q("", "diffusion coefficient of oil vapour in the charge: kinetic gas "
                       "theory (Fuller-Schettler-Giddings, D ~ T^1.75/p) or the thesis' "
                       "Stokes-Einstein relation (eq. 123, a liquid-phase law, ~300x lower)",
                       "kinetic", choices=("kinetic", "stokes_einstein"))
    vapour_interface: str = q("", "temperature of the vapour pressure at the film: the oil "
                              "surface (phase equilibrium) or, as eq. 99 prints, the mean of "
                              "oil surface and charge", "oil_surface",
                              choices=("oil_surface", "thesis_mean"))
    swirl_ratio: float = q("1", "charge swirl ratio over the free liner (eq. 129-130)", 2.0,
                           lo=0.0, hi=10.0)
    throw_off_layers: int = q("1", "layers of the accumulated oil in the throw-off balance "
                              "(eq. 100-102)", 20, lo=1, hi=10000)


@dataclass(frozen=True, kw_only=True)
class Case:
    engine: Engine = sub(Engine, "engine geometry")
    piston: Piston = sub(Piston, "piston lands and temperatures")
    rings: dict[str, Ring] = sub(Ring, "ring pack, top to bottom, keyed by ring name")
    liner: Liner = sub(Liner, "cylinder liner")
    oil: Oil = sub(Oil, "lubricating oil (a built-in name or a table)", library="oils")
    operating: Operating = sub(Operating, "operating point")
    gas: Gas = sub(Gas, "blow-by gas properties", default=Gas)
    numerics: Numerics = sub(Numerics, "numerical settings", default=Numerics)
    consumption: Consumption = sub(Consumption, "oil consumption model settings",
                                   default=Consumption)

    # not case-file fields: where the case came from
    source: str = field(default="", metadata=dict(internal=True))

    @property
    def ring_names(self) -> list[str]:
        return list(self.rings)

    @property
    def name(self) -> str:
        return self.operating.name

    def trace_path(self) -> Path:
        """The pressure trace file, relative to the case file (links resolved)."""
        path = Path(self.source).parent / self.operating.p_cyl
        try:
            return path.resolve()
        except (OSError, RuntimeError):     # a link loop: reading it names the error
            return Path(os.path.abspath(path))


SECTIONS = ("engine", "piston", "rings", "liner", "oil", "gas", "numerics", "consumption")
_library_cache: dict = {}


def library() -> dict:
    """Built-in named oils, materials and surfaces (ringsim_ti/data/library.toml)."""
    if not _library_cache:
        with open(LIBRARY_PATH, "rb") as fh:
            _library_cache.update(tomllib.load(fh))
    return _library_cache


# ---------------------------------------------------------------- validation
def _describe_range(meta) -> str:
    lo, hi = meta.get("lo"), meta.get("hi")
    unit = meta.get("unit") or ""
    unit = f" {unit}" if unit and unit != "1" else ""
    if lo is not None and hi is not None:
        left = "(" if meta["lo_open"] else "["
        right = ")" if meta["hi_open"] else "]"
        return f"{left}{lo:g}, {hi:g}{right}{unit}"
    if lo is not None:
        return f"{'>' if meta['lo_open'] else '>='} {lo:g}{unit}"
    if hi is not None:
        return f"{'<' if meta['hi_open'] else '<='} {hi:g}{unit}"
    return ""


@functools.lru_cache(maxsize=None)
def _hints(cls) -> dict:
    """typing.get_type_hints is slow; the dataclasses never change."""
    return typing.get_type_hints(cls)


def check_name(path: str, name, what: str, file: str, ring: bool = False) -> None:
    """A ring or operating-point name: a short printable label (InputError otherwise).

    No "/" (HDF5 reads it as a group path), no control characters (NUL, newline: they
    break stores, tables and the one-line messages), no surrounding blanks, at most
    NAME_MAX_CHARS; a ring name also has no "." (``--set rings.<name>.<field>`` and
    study parameter paths are dotted)."""
    allowed = (f"1-{NAME_MAX_CHARS} printable characters without '/'"
               + (" or '.'" if ring else "") + " and without leading or trailing blanks")
    reason = None
    if not isinstance(name, str) or not name:
        reason = f"empty {what}"
    elif len(name) > NAME_MAX_CHARS:
        reason = f"{what} too long ({len(name)} characters)"
    elif not name.isprintable():
        reason = f"{what} contains a control character"
    elif "/" in name:
        reason = f"{what} contains '/'"
    elif ring and "." in name:
        reason = f"{what} contains '.'"
    elif name != name.strip():
        reason = f"{what} has leading or trailing blanks"
    if reason:
        raise InputError(file, path, name, reason, allowed)


def check_file_name(path: str, value: str, file: str) -> None:
    """A file path given in a case file: printable, at most PATH_MAX_CHARS."""
    if not value:
        raise InputError(file, path, value, "empty file name", "a file path")
    if len(value) > PATH_MAX_CHARS or not value.isprintable():
        raise InputError(file, path, value, "not a usable file path (control characters or "
                         f"over {PATH_MAX_CHARS} characters)", "a printable file path")


class _Builder:
    """Builds dataclasses from plain dicts, recording which file each path came from.

    partial: check only the fields present and return plain dicts (a base section
    that the operating points complete)."""

    def __init__(self, file: str, provenance: dict[str, str] | None = None,
                 partial: bool = False):
        self.file = file
        self.provenance = provenance or {}
        self.partial = partial

    def source(self, path: str) -> str:
        """The file a path's value came from (a --set that wrote it or a table above
        or below it, else the case file)."""
        src = self.file
        for p, s in self.provenance.items():
            if path == p or path.startswith(p + ".") or p.startswith(path + "."):
                src = s
        return src

    def fail(self, path, value, reason, allowed=None):
        raise InputError(self.source(path), path, value, reason, allowed)

    def number(self, path, value, meta, kind):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(path, value, f"expected a number ({kind.__name__})", _describe_range(meta))
        if kind is int:
            if isinstance(value, float):
                if not value.is_integer():
                    self.fail(path, value, "expected an integer", _describe_range(meta))
                value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                self.fail(path, value, "not a finite number", _describe_range(meta))
        lo, hi = meta.get("lo"), meta.get("hi")
        bad = (lo is not None and (value < lo or (meta["lo_open"] and value == lo))) or \
              (hi is not None and (value > hi or (meta["hi_open"] and value == hi)))
        if bad:
            self.fail(path, value, "out of range", _describe_range(meta))
        return value

    def value(self, path, tp, raw, meta):
        origin = typing.get_origin(tp)
        if dataclasses.is_dataclass(tp):
            lib = meta.get("library")
            if isinstance(raw, str) and lib:
                table = library().get(lib, {})
                if raw not in table:
                    self.fail(path, raw, f"unknown {lib[:-1]} name",
                              "one of " + ", ".join(table) + " or a table")
                data = copy.deepcopy(table[raw])
                if "name" in {f.name for f in dataclasses.fields(tp)}:
                    data.setdefault("name", raw)
                return self.build(tp, data, path)
            if not isinstance(raw, dict):
                allowed = "a table" + (f" or a name from the built-in {lib}" if lib else "")
                self.fail(path, raw, "expected a table", allowed)
            return self.build(tp, raw, path)
        if origin is dict:
            _, item_tp = typing.get_args(tp)
            if not isinstance(raw, dict) or not raw:
                self.fail(path, raw, "expected a non-empty table of named entries")
            for k in raw:
                check_name(path, k, "ring name", self.source(f"{path}.{k}"), ring=True)
            return {k: self.value(f"{path}.{k}", item_tp, v, meta) for k, v in raw.items()}
        if origin is list:
            (item_tp,) = typing.get_args(tp)
            if not isinstance(raw, list) or not raw:
                self.fail(path, raw, "expected a non-empty list of numbers",
                          _describe_range(meta))
            return [self.number(f"{path}[{i}]", v, meta, item_tp) for i, v in enumerate(raw)]
        if tp is str:
            if not isinstance(raw, str):
                self.fail(path, raw, "expected a string",
                          ", ".join(meta["choices"]) if meta.get("choices") else None)
            if meta.get("choices") and raw not in meta["choices"]:
                self.fail(path, raw, "unknown value", "one of " + ", ".join(meta["choices"]))
            if meta.get("text") == "name" and raw:      # "": the default name
                check_name(path, raw, "name", self.source(path))
            if meta.get("text") == "path":
                check_file_name(path, raw, self.source(path))
            return raw
        if tp in (int, float):
            return self.number(path, raw, meta, tp)
        raise TypeError(f"unsupported field type {tp!r} at {path}")  # programming error

    def build(self, cls, data: dict, prefix: str = ""):
        hints = _hints(cls)
        known = {f.name: f for f in dataclasses.fields(cls) if not f.metadata.get("internal")}
        for key in data:
            if key not in known:
                path = f"{prefix}.{key}" if prefix else key
                self.fail(path, data[key], "unknown field",
                          "fields: " + ", ".join(known))
        kwargs = {}
        for name, f in known.items():
            path = f"{prefix}.{name}" if prefix else name
            if name in data:
                kwargs[name] = self.value(path, hints[name], data[name], f.metadata)
            elif f.default is REQUIRED and f.default_factory is REQUIRED and not self.partial:
                unit = f.metadata.get("unit")
                self.fail(path, "<missing>", "required field is missing",
                          f"{f.metadata.get('doc', '')}"
                          + (f" [{unit}]" if unit and unit != "1" else ""))
        return kwargs if self.partial else cls(**kwargs)


def _check_case(case: Case, b: _Builder) -> None:
    """Cross-field rules that single fields cannot express."""
    eng, pis = case.engine, case.piston
    n = len(case.rings)
    if eng.conrod_length <= eng.stroke / 2 + abs(eng.pin_offset):
        b.fail("engine.conrod_length", eng.conrod_length,
               "con-rod must be longer than the crank radius plus pin offset",
               f"> {eng.stroke / 2 + abs(eng.pin_offset):g} m")
    if n < 2:
        b.fail("rings", list(case.rings), "the ring pack needs at least two rings "
               "(the lowest is taken as the non-sealing oil ring)", ">= 2 rings")
    _check_hot_or_cold(case, b)
    for name in ("land_diameter", "cold_land_diameter", "land_volume", "land_temperature",
                 "groove_temperature", "land_height"):
        values = getattr(pis, name)
        if values and len(values) != n:     # [] : a land list not given (hot or cold)
            b.fail(f"piston.{name}", values, f"needs one value per ring ({n} rings: "
                   f"{', '.join(case.rings)})", f"a list of {n} numbers")
    for name in ("land_diameter", "cold_land_diameter"):
        for i, d in enumerate(getattr(pis, name)):
            if d >= eng.bore:
                b.fail(f"piston.{name}[{i}]", d, "land diameter must be below the bore",
                       f"< {eng.bore:g} m")
            if d < 0.8 * eng.bore:
                b.fail(f"piston.{name}[{i}]", d, "land diameter implausibly small",
                       f">= {0.8 * eng.bore:g} m (80 % of the bore)")
    for rname, ring in case.rings.items():
        p = f"rings.{rname}"
        if 2 * ring.width >= eng.bore:
            b.fail(f"{p}.width", ring.width, "radial width must be below half the bore",
                   f"< {eng.bore / 2:g} m")
        if abs(ring.offset) >= ring.height:
            b.fail(f"{p}.offset", ring.offset, "parabola offset must lie within the ring height",
                   f"|offset| < {ring.height:g} m")
        if ring.blade_height and 2 * ring.blade_height > ring.height:
            b.fail(f"{p}.blade_height", ring.blade_height, "two rails must fit in the ring height",
                   f"<= {ring.height / 2:g} m")
        for name in ("end_gap", "cold_end_gap"):
            if getattr(ring, name) >= math.pi * eng.bore / 10:
                b.fail(f"{p}.{name}", getattr(ring, name), "end gap implausibly large",
                       f"< {math.pi * eng.bore / 10:g} m")
    lin = case.liner
    if len(lin.temperature_position) != len(lin.temperature):
        b.fail("liner.temperature", lin.temperature, "needs one value per temperature_position",
               f"a list of {len(lin.temperature_position)} numbers")
    if any(x1 <= x0 for x0, x1 in zip(lin.temperature_position, lin.temperature_position[1:])):
        b.fail("liner.temperature_position", lin.temperature_position, "must be increasing")
    oil = case.oil
    t_min = min(lin.temperature) - 273.15
    if oil.vogel_c >= t_min:
        b.fail("oil.vogel_c", oil.vogel_c, "Vogel c must stay below the lowest liner temperature",
               f"< {t_min:g} degC")
    _check_antoine(case, b)
    steps = 720.0 / case.numerics.crank_step
    if abs(steps - round(steps)) > 1e-9 * steps:
        b.fail("numerics.crank_step", case.numerics.crank_step, "720 deg must be a whole number "
               "of crank steps", "e.g. 0.25, 0.5, 1, 2")
    if case.numerics.min_cycles > case.numerics.max_cycles:
        b.fail("numerics.min_cycles", case.numerics.min_cycles, "more than max_cycles",
               f"<= {case.numerics.max_cycles}")


def _check_hot_or_cold(case: Case, b: _Builder) -> None:
    """Every land list and end gap is given hot or cold (ringsim_ti.thermal_geometry)."""
    if not case.piston.land_diameter and not case.piston.cold_land_diameter:
        b.fail("piston.land_diameter", "<missing>", "required field is missing",
               "hot land diameters [m], or piston.cold_land_diameter to derive them")
    for rname, ring in case.rings.items():
        if not ring.end_gap and not ring.cold_end_gap:
            b.fail(f"rings.{rname}.end_gap", "<missing>", "required field is missing",
                   f"the hot end gap [m], or rings.{rname}.cold_end_gap to derive it")


def _check_hot_given(case: Case, b: _Builder) -> None:
    """A case built in Python carries its hot geometry (resolve_cases derives it from the
    cold values; thermal_geometry.derive_hot_geometry does so for a list of cases)."""
    if not case.piston.land_diameter:
        b.fail("piston.land_diameter", "<missing>", "a case built in Python needs its hot "
               "land diameters", "derive them: ringsim_ti.thermal_geometry."
               "derive_hot_geometry(cases)")
    for rname, ring in case.rings.items():
        if not ring.end_gap:
            b.fail(f"rings.{rname}.end_gap", "<missing>", "a case built in Python needs its "
                   "hot end gap", "derive it: ringsim_ti.thermal_geometry."
                   "derive_hot_geometry(cases)")


# Oil vapour pressure ceiling [Pa]: 20 bar, about the critical pressure of n-dodecane
# (18.2 bar), lighter than any lubricant base stock (C20-C40, critical pressures
# 6-12 bar). Antoine constants giving more at the hottest liner temperature describe
# a fluid that is supercritical there (no liquid film to evaporate from); the
# thesis' n-pentacosane gives 2 bar even at 700 K, the hottest liner allowed.
VAPOUR_PRESSURE_MAX = 20.0e5


def antoine_pressure(t_kelvin: float, a: float, b: float, c: float) -> float:
    """Vapour pressure [Pa] of log10(p/bar) = A - B/(T/K + C) (the kernels' formula)."""
    return 1.0e5 * 10.0 ** (a - b / (t_kelvin + c))


def _check_antoine(case: Case, b: _Builder) -> None:
    """The Antoine constants must give a physical vapour pressure at the liner."""
    vol = case.oil.volatility
    t_cold, t_hot = min(case.liner.temperature), max(case.liner.temperature)
    if t_cold + vol.antoine_c <= 0.0:
        b.fail("oil.volatility.antoine_c", vol.antoine_c, "T + C must stay positive at every "
               f"liner temperature (the Antoine equation has its pole at T = -C; the coldest "
               f"liner point is {t_cold:g} K)", f"> {-t_cold:g} K")
    p_hot = antoine_pressure(t_hot, vol.antoine_a, vol.antoine_b, vol.antoine_c)
    if p_hot > VAPOUR_PRESSURE_MAX:
        a_max = math.log10(VAPOUR_PRESSURE_MAX / 1e5) + vol.antoine_b / (t_hot + vol.antoine_c)
        b.fail("oil.volatility.antoine_a", vol.antoine_a, f"with antoine_b = "
               f"{vol.antoine_b:g} K and antoine_c = {vol.antoine_c:g} K the oil's vapour "
               f"pressure at the hottest liner temperature ({t_hot:g} K) is {p_hot:.3g} Pa, "
               "above the critical pressure of any lubricant hydrocarbon",
               f"<= {VAPOUR_PRESSURE_MAX:g} Pa there, i.e. antoine_a <= {a_max:.4g}")


# ---------------------------------------------------------------- layering
def parse_set(item: str) -> tuple[str, object]:
    """``PATH=VALUE`` from the command line; VALUE is read as a TOML value, or
    as a bare string if it is not one (``oil=0W20``)."""
    if not item.isprintable():
        raise InputError("--set", item, item, "contains a control character (newline, NUL...)",
                         "one PATH=VALUE per --set")
    if "=" not in item:
        raise InputError("--set", item, item, "expected PATH=VALUE", "e.g. rings.CR.end_gap=0.3e-3")
    path, text = item.split("=", 1)
    path = path.strip()
    if not path or any(not part for part in path.split(".")):
        raise InputError("--set", path, text, "empty path segment")
    head = path.split(".")[0]
    if head not in SECTIONS and head != "operating":
        hint = (" (operating_point is the case file's list; set a field of every point "
                "with operating.<field>)" if head == "operating_point" else "")
        raise InputError("--set", path, text, "unknown section" + hint, "sections: "
                         + ", ".join(SECTIONS) + ", operating (every operating point)")
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()
    except (RecursionError, ValueError) as exc:   # pathological nesting, a huge integer
        raise InputError("--set", path, text, f"not a usable value ({_decode_failure(exc)})",
                         "a TOML value") from None
    check_nesting("--set", value, path, depth=path.count(".") + 1)
    return path, value


def set_path(data: dict, path: str, value) -> None:
    """Set a dotted path in nested dicts; intermediate tables are created."""
    parts = path.split(".")
    node = data
    for i, part in enumerate(parts[:-1]):
        nxt = node.get(part)
        if isinstance(nxt, str):
            # a library name being refined field by field: expand it first
            # (e.g. oil = "0W20" then --set oil.vogel_a=...)
            lib = _library_for(parts[: i + 1])
            if lib and nxt in library().get(lib, {}):
                nxt = copy.deepcopy(library()[lib][nxt])
                node[part] = nxt
        if not isinstance(nxt, dict):
            if nxt is not None:
                raise InputError("--set", ".".join(parts[: i + 1]), nxt, "is not a table")
            nxt = {}
            node[part] = nxt
        node = nxt
    node[parts[-1]] = value


def _library_for(parts: list[str]) -> str | None:
    if parts == ["oil"]:
        return "oils"
    if parts[-1] in ("material",):
        return "materials"
    if parts[-1] in ("surface",):
        return "surfaces"
    return None


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def read_input_bytes(path, field: str, what: str, max_bytes: int,
                     file: str | None = None) -> bytes:
    """The bytes of an input file that must be a regular file of at most max_bytes.

    Opened non-blocking and checked with fstat before reading, so a FIFO, /dev/stdin
    or a device (/dev/zero) is refused instead of blocking or filling the memory; a
    symbolic link to a regular file is read. Every failure is an InputError naming
    ``file`` (default: the path) and ``field``."""
    text = str(path)
    src = text if file is None else file
    if "\x00" in text or not text:
        raise InputError(src, field, text, "not a usable file path", "a file path")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(text, flags)
    except FileNotFoundError:
        raise InputError(src, field, text, f"{what} not found") from None
    except PermissionError:
        raise InputError(src, field, text, f"{what} not readable (permission denied)") from None
    except OSError as exc:
        raise InputError(src, field, text, f"{what} cannot be opened ({exc.strerror})") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise InputError(src, field, text, f"is a directory, not a {what}", "a file")
        if not stat.S_ISREG(st.st_mode):
            raise InputError(src, field, text, f"{what} is not a regular file (a device, FIFO "
                             "or socket)", "a regular file")
        too_big = InputError(src, field, text, f"{what} too large", f"at most {max_bytes} bytes")
        if st.st_size > max_bytes:
            raise too_big
        with os.fdopen(fd, "rb") as fh:
            fd = None                                   # the file object closes it
            data = fh.read(max_bytes + 1)               # a file growing while read
        if len(data) > max_bytes:
            raise too_big
        return data
    except OSError as exc:
        raise InputError(src, field, text, f"{what} unreadable ({exc.strerror})") from None
    finally:
        if fd is not None:
            os.close(fd)


def decode_text(data: bytes, path, field: str, what: str, file: str | None = None) -> str:
    """UTF-8 text of an input file; a byte-order mark (spreadsheet exports) is dropped."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(str(path) if file is None else file, field, str(path),
                         f"{what} is not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def _decode_failure(exc: Exception) -> str:
    if isinstance(exc, RecursionError):
        return "nested too deeply"
    return str(exc).split(";")[0].split("\n")[0]


def check_nesting(file: str, data, where: str = "", depth: int = 0,
                  limit: int = NESTING_MAX) -> None:
    """InputError if tables and arrays nest deeper than ``limit`` (iterative: a
    pathological value cannot overflow the stack here or in the code after it)."""
    stack = [(data, depth, where)]
    while stack:
        node, level, at = stack.pop()
        if isinstance(node, dict):
            items = [(f"{at}.{k}" if at else str(k), v) for k, v in node.items()]
        elif isinstance(node, list):
            items = [(f"{at}[{i}]", v) for i, v in enumerate(node)]
        else:
            continue
        if level + 1 > limit:
            raise InputError(file, at, "<nested value>", f"tables and arrays nested more than "
                             f"{limit} levels deep", f"at most {limit} levels")
        stack.extend((v, level + 1, p) for p, v in items if isinstance(v, (dict, list)))


def read_text(path: Path) -> str:
    """The text of a case or study file (a regular UTF-8 file of at most
    CASE_FILE_MAX_BYTES); every failure is an InputError naming the file."""
    return decode_text(read_input_bytes(path, "", "file", CASE_FILE_MAX_BYTES), path, "", "file")


def read_toml(path: Path) -> dict:
    """Read a TOML file; every failure is an InputError naming the file."""
    path = Path(path)
    text = read_text(path)
    try:
        out = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(str(path), "", str(path), f"TOML syntax error: {exc}") from None
    except (RecursionError, ValueError) as exc:
        raise InputError(str(path), "", str(path), f"TOML not readable "
                         f"({_decode_failure(exc)})") from None
    check_nesting(str(path), out)
    return out


def resolve_cases(path, sets: list[str] | tuple = (), only=None) -> list[Case]:
    """Load a case file into one validated :class:`Case` per operating point.

    only: names of the operating points to build (default: all); the file is
    still checked as a whole for its structure.
    """
    path = Path(path)
    data = _read_toml_cached(path)
    src = str(path)
    allowed_top = set(SECTIONS) | {"operating_point", "meta"}
    for key in data:
        if key not in allowed_top:
            raise InputError(src, key, data[key], "unknown section",
                             "sections: " + ", ".join(sorted(allowed_top)))
    ops = data.get("operating_point")
    if ops is None:
        raise InputError(src, "operating_point", "<missing>", "the case file lists no operating "
                         "point", "one or more [[operating_point]] tables")
    if not isinstance(ops, list) or not ops or not all(isinstance(o, dict) for o in ops):
        raise InputError(src, "operating_point", ops, "expected an array of tables",
                         "[[operating_point]] tables")
    base = {k: v for k, v in data.items() if k in SECTIONS}
    # the base sections' own values are checked even where every point overrides them
    _Builder(src, partial=True).build(Case, base)
    parsed_sets = [parse_set(s) for s in sets]
    set_layer = thermal_geometry.set_layer(parsed_sets)
    thermal_geometry.check_pairs(src, base)
    thermal_geometry.check_pairs("--set", set_layer)
    cases = []
    for i, op in enumerate(ops):
        if only is not None and _op_name(op) not in only:
            continue
        op_fields = {k: v for k, v in op.items() if k not in SECTIONS}
        op_sections = {k: v for k, v in op.items() if k in SECTIONS}
        thermal_geometry.check_pairs(src, op_sections, f"operating_point[{i}].")
        merged = _merge(base, op_sections)                    # (a copy of base)
        thermal_geometry.drop_shadowed(merged, op_sections)  # a higher layer's hot value
        thermal_geometry.drop_shadowed(merged, set_layer)    # replaces a cold one
        merged["operating"] = op_fields
        provenance = {}
        for p, v in parsed_sets:
            set_path(merged, p, v)
            provenance[p] = "--set"
        b = _Builder(src, provenance)
        try:
            case = b.build(Case, merged)
        except InputError as exc:
            # an operating-point field: name the point's table of the case file
            if exc.file == src and (exc.field == "operating" or
                                    exc.field.startswith("operating.")):
                exc.field = f"operating_point[{i}]" + exc.field[len("operating"):]
                exc.args = (exc.message(),)
            raise
        if not case.operating.name:
            op = dataclasses.replace(case.operating, name=default_op_name(case.operating))
            case = dataclasses.replace(case, operating=op)
        case = dataclasses.replace(case, source=str(path.resolve()))
        _check_case(case, b)
        cases.append(case)
    names = [c.name for c in cases]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise InputError(src, "operating_point.name", sorted(dup)[0], "duplicate operating-point "
                         "name", "unique names")
    rings0 = cases[0].ring_names
    for c in cases[1:]:
        if c.ring_names != rings0:
            raise InputError(src, "rings", c.ring_names, "all operating points of one batch must "
                             "share the ring pack layout", f"rings {rings0}")
    return thermal_geometry.derive_hot_geometry(cases, [p for p, _ in parsed_sets])


def _read_toml_cached(path: Path) -> dict:
    """read_toml, memoised on (path, modification time, size): studies resolve the
    same base file once per sample. Returns a deep copy (callers mutate it)."""
    try:
        st = path.stat()
        key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    except OSError:
        return read_toml(path)      # reports the missing/unreadable file
    if key not in _toml_cache:
        _toml_cache.clear()
        _toml_cache[key] = read_toml(path)
    return copy.deepcopy(_toml_cache[key])


_toml_cache: dict = {}


def _op_name(op: dict) -> str:
    """Name an operating-point table will get (its own, or the default)."""
    if isinstance(op.get("name"), str) and op["name"]:
        return op["name"]
    try:
        return f"{float(op['speed']):g}rpm_{100 * float(op['load']):g}%"
    except (KeyError, TypeError, ValueError):
        return ""


def default_op_name(op: Operating) -> str:
    return f"{op.speed:g}rpm_{100 * op.load:g}%"


# ---------------------------------------------------------------- output
def case_to_dict(case: Case) -> dict:
    """The resolved case as plain data (what ``ringsim check`` prints and the store keeps)."""
    out = {}
    for f in dataclasses.fields(case):
        if f.metadata.get("internal"):
            continue
        out[f.name] = _plain(getattr(case, f.name))
    thermal_geometry.drop_unset(out)
    return out


def _plain(obj):
    if dataclasses.is_dataclass(obj):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_plain(v) for v in obj]
    return obj


def to_toml(data: dict, prefix: str = "") -> str:
    """Serialise plain nested data (dict/list/float/int/str) as TOML."""
    lines, tables = [], []
    for k, v in data.items():
        key = _toml_key(k)
        if isinstance(v, dict):
            tables.append((key, v))
        else:
            lines.append(f"{key} = {_toml_value(v)}")
    out = ""
    if prefix and lines:
        out += f"[{prefix}]\n"
    out += "".join(line + "\n" for line in lines)
    for key, v in tables:
        sub_prefix = f"{prefix}.{key}" if prefix else key
        out += ("\n" if out else "") + to_toml(v, sub_prefix)
    return out


def _toml_key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else f'"{k}"'


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def field_reference() -> list[tuple[str, str, str, str, str]]:
    """(path, unit, default, allowed, description) for every case-file field (docs/case-files.md)."""
    rows = []

    def walk(cls, prefix):
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if f.metadata.get("internal"):
                continue
            tp = hints[f.name]
            path = f"{prefix}{f.name}"
            if typing.get_origin(tp) is dict:
                walk(typing.get_args(tp)[1], f"{path}.<name>.")
                continue
            if dataclasses.is_dataclass(tp):
                walk(tp, f"{path}.")
                continue
            m = f.metadata
            if f.default is not REQUIRED:
                default = repr(f.default)
            elif f.default_factory is not REQUIRED:
                default = repr(f.default_factory())
            else:
                default = "required"
            allowed = _describe_range(m) or (", ".join(m["choices"]) if m.get("choices") else "")
            rows.append((path, m.get("unit", ""), default, allowed, m.get("doc", "")))

    walk(Case, "")
    return rows



def validate_case(case: Case) -> Case:
    """A case made in Python (``dataclasses.replace`` of a loaded one) checked exactly as a
    case file's: its plain data is built again field by field, with the cross-field rules."""
    b = _Builder(case.source or "<case built in Python>")
    rebuilt = dataclasses.replace(b.build(Case, case_to_dict(case)), source=case.source)
    _check_case(rebuilt, b)
    _check_hot_given(rebuilt, b)
    return case
