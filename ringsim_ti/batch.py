"""Cases -> structure-of-arrays inputs of the kernels (leading axis = case).

Derived geometry, and why:

- ring-gap orifice area = end gap x (bore - d_land)/2 with d_land the hot
  land *above* the ring, the narrow annulus the leaking gas must pass to
  reach the gap [thesis eq. 11, Fig. 7];
- groove-flank path length = radial ring width, circumference = pi (bore -
  width) (the ring's mean diameter), axial face area = pi (bore - width) width;
- ring mass = material density x face area x height (a rectangular section;
  real sections with chamfers are a few per cent lighter);
- the lowest ring (the oil control ring) does not seal gas [thesis ch. 4.4];
  the land above it is at crankcase pressure.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from .case import Case
from .constants import R_UNIVERSAL
from .errors import InputError
from .kernels import gas_layout as gf    # Taichi-free: `check` imports no kernels
from .kernels.contact_constants import composite_modulus, contact_force_scale  # Taichi-free
from .traces import TABLE_POINTS, read_trace, resample_periodic


def case_column(cases: list[Case], getter) -> np.ndarray:
    """One float64 value per case, getter(case): the single pass over the case
    objects that input assembly needs (everything after it is array work)."""
    return np.array([getter(c) for c in cases], dtype=np.float64)


def shared_value(cases: list[Case], getter, name: str, why: str = ""):
    """The one value getter(case) that every case of the batch must share (a setting the
    kernels compile in or the batch shares), else the InputError naming ``name``."""
    values = {getter(c) for c in cases}
    if len(values) != 1:
        raise InputError(cases[0].source, name, sorted(values),
                         "must be equal for all cases of one batch" + (f" ({why})" if why else ""))
    return values.pop()


@dataclass
class GasBatch:
    """Kernel inputs of the labyrinth model for B cases."""

    ring_gas: np.ndarray        # (B, n_gas, N_RING_COLUMNS)
    volumes: np.ndarray         # (B, n_vol, N_VOLUME_COLUMNS)
    scalars: np.ndarray         # (B, N_SCALAR_COLUMNS)
    p_cyl_table: np.ndarray     # (B, TABLE_POINTS) [Pa] on 0, 0.5, ... 719.5 deg
    t_gas_table: np.ndarray     # (B, TABLE_POINTS) [K]; NaN where the trace has none
    volume_names: list[str]
    gas_ring_names: list[str]

    @property
    def n_cases(self) -> int:
        return self.scalars.shape[0]


def volume_names(ring_names: list[str]) -> list[str]:
    """Names of the labyrinth volumes, top to bottom (see kernels.gasflow)."""
    gas_rings = ring_names[:-1]
    names = []
    land_names = ["top_land", "second_land", "third_land", "fourth_land", "fifth_land"]
    for k, r in enumerate(gas_rings):
        names.append(f"behind_{r}")
        if k < len(gas_rings) - 1:
            names.append(land_names[k + 1] if k + 1 < len(land_names) else f"land_{k + 2}")
    return names


def load_traces(cases: list[Case]) -> tuple[np.ndarray, np.ndarray]:
    """Read every case's trace file once (files shared by cases are read once); only
    regular files are read (ringsim_ti.traces)."""
    cache: dict = {}
    p_tab = np.empty((len(cases), TABLE_POINTS))
    t_tab = np.full((len(cases), TABLE_POINTS), np.nan)
    for i, case in enumerate(cases):
        path = case.trace_path()
        if path not in cache:
            if not os.path.lexists(path):
                raise InputError(case.source, "operating.p_cyl", case.operating.p_cyl,
                                 f"trace file not found ({path})")
            tr = read_trace(path)
            p = resample_periodic(tr["crank_angle_deg"], tr["p_cyl_Pa"])
            t = resample_periodic(tr["crank_angle_deg"], tr["T_gas_K"]) if "T_gas_K" in tr else None
            cache[path] = (p, t)
        p, t = cache[path]
        p_tab[i] = p
        if t is not None:
            t_tab[i] = t
    return p_tab, t_tab


def _flank_columns(ring: np.ndarray, cases: list[Case], rname: str, bore, height, col) -> None:
    """Ring rname's axial-motion columns (kernels/ring_axial.py) of ring_gas[:, k, :]:
    Greenwood-Tripp flank contact over the side face (E' of ring material and piston
    alloy, eq. 47), damping, the stated liner friction of the gas flow alone and the
    radial loads it scales (pretension 2 pi F_t, eq. 24; face area pi bore height)."""
    sigma = col(lambda c: c.piston.flank_roughness)
    e_prime = composite_modulus(col(lambda c: c.rings[rname].material.youngs_modulus),
                                col(lambda c: c.rings[rname].material.poisson_ratio),
                                col(lambda c: c.piston.youngs_modulus),
                                col(lambda c: c.piston.poisson_ratio))
    ring[:, gf.RG_FLANK_SIGMA] = sigma
    ring[:, gf.RG_FLANK_CONTACT] = contact_force_scale(
        ring[:, gf.RG_SIDE_AREA], sigma, col(lambda c: c.piston.flank_summit_density),
        col(lambda c: c.piston.flank_summit_radius), e_prime)
    ring[:, gf.RG_FLANK_DAMPING] = col(lambda c: c.piston.flank_damping_ratio)
    ring[:, gf.RG_FRICTION_COEFF] = col(lambda c: c.rings[rname].gas_model_friction)
    ring[:, gf.RG_TENSION_LOAD] = 2 * math.pi * col(lambda c: c.rings[rname].tangential_force)
    ring[:, gf.RG_FACE_AREA] = math.pi * bore * height


def build_gas_batch(cases: list[Case]) -> GasBatch:
    """Assemble the labyrinth inputs of all cases (one list pass, then arrays)."""
    names = cases[0].ring_names
    n_rings = len(names)
    n_gas = n_rings - 1
    n_vol = 2 * n_gas - 1
    B = len(cases)

    def col(f):
        return case_column(cases, f)

    bore = col(lambda c: c.engine.bore)
    ring_gas = np.zeros((B, n_gas, gf.N_RING_COLUMNS))
    volumes = np.zeros((B, n_vol, gf.N_VOLUME_COLUMNS))
    for k, rname in enumerate(names[:-1]):
        width = col(lambda c: c.rings[rname].width)
        height = col(lambda c: c.rings[rname].height)
        land = col(lambda c: c.piston.land_diameter[k])
        mean_circ = math.pi * (bore - width)
        ring_gas[:, k, gf.RG_GAP_AREA] = col(lambda c: c.rings[rname].end_gap) * (bore - land) / 2
        ring_gas[:, k, gf.RG_FLANK_LENGTH] = width
        ring_gas[:, k, gf.RG_SIDE_CLEARANCE] = col(lambda c: c.rings[rname].side_clearance)
        ring_gas[:, k, gf.RG_RESIDUAL] = col(lambda c: c.piston.flank_seal_gap)
        ring_gas[:, k, gf.RG_CIRCUMFERENCE] = mean_circ
        ring_gas[:, k, gf.RG_SIDE_AREA] = mean_circ * width
        ring_gas[:, k, gf.RG_MASS] = col(lambda c: c.rings[rname].material.density) * \
            mean_circ * width * height
        ring_gas[:, k, gf.RG_GROOVE_T] = col(lambda c: c.piston.groove_temperature[k])
        _flank_columns(ring_gas[:, k], cases, rname, bore, height, col)
        volumes[:, 2 * k, gf.VOL_VOLUME] = col(lambda c: c.rings[rname].back_volume)
        volumes[:, 2 * k, gf.VOL_TEMPERATURE] = ring_gas[:, k, gf.RG_GROOVE_T]
        if k < n_gas - 1:
            volumes[:, 2 * k + 1, gf.VOL_VOLUME] = col(lambda c: c.piston.land_volume[k + 1])
            volumes[:, 2 * k + 1, gf.VOL_TEMPERATURE] = col(
                lambda c: c.piston.land_temperature[k + 1])
    scalars = np.zeros((B, gf.N_SCALAR_COLUMNS))
    scalars[:, gf.CS_OMEGA] = col(lambda c: c.operating.speed) * 2 * math.pi / 60
    scalars[:, gf.CS_CRANK_RADIUS] = col(lambda c: c.engine.stroke) / 2
    scalars[:, gf.CS_CONROD] = col(lambda c: c.engine.conrod_length)
    scalars[:, gf.CS_PIN_OFFSET] = col(lambda c: c.engine.pin_offset)
    scalars[:, gf.CS_P_CRANKCASE] = col(lambda c: c.operating.crankcase_pressure)
    scalars[:, gf.CS_T_TOP_LAND] = col(lambda c: c.piston.land_temperature[0])
    scalars[:, gf.CS_T_BOTTOM_LAND] = col(lambda c: c.piston.land_temperature[n_gas])
    scalars[:, gf.CS_R_GAS] = R_UNIVERSAL / col(lambda c: c.gas.molar_mass)
    scalars[:, gf.CS_KAPPA] = col(lambda c: c.gas.kappa)
    p_tab, t_tab = load_traces(cases)
    return GasBatch(ring_gas, volumes, scalars, p_tab, t_tab, volume_names(names), names[:-1])


# ---------------------------------------------------------------- checks before a run
# Settings every case of one batch must share, as the cycle driver and the kernels
# take them (ringsim_ti.solver, ringsim_ti.model): (field, getter, why). The coupled
# ring pack adds the rail layout of each ring and the evaporation switches.
GRID_SETTINGS = (
    ("numerics.crank_step", lambda c: c.numerics.crank_step, "they share the crank-angle grid"),
    ("numerics.max_substeps", lambda c: c.numerics.max_substeps,
     "they share the crank-angle grid"),
    ("numerics.stability_factor", lambda c: c.numerics.stability_factor,
     "they share the crank-angle grid"),
)
COUPLED_SETTINGS = (
    ("consumption.vapour_interface", lambda c: c.consumption.vapour_interface, "compiled in"),
    ("consumption.diffusion", lambda c: c.consumption.diffusion, "compiled in"),
)
# the last part of every numeric field path that the batch must share (a study that
# varies one of them runs chunks the cycle driver refuses)
SHARED_NUMERIC_FIELDS = ("crank_step", "max_substeps", "stability_factor", "blade_height")

# A run holds every case's crank-resolved arrays at once. At most this fraction of the
# physical memory goes to one batch: the rest is the operating system's, Taichi's
# runtime's and the store writer's.
BATCH_MEMORY_FRACTION = 0.5
# the estimate counts the arrays the cycle driver allocates; temporaries of the period
# averaging and the copies the store writer makes about double them
MEMORY_SAFETY = 2.0


def check_shared_settings(cases: list[Case]) -> None:
    """The settings every case of one batch must share (InputError as the run gives)."""
    physics = shared_value(cases, lambda c: c.numerics.physics, "numerics.physics")
    for name, getter, why in GRID_SETTINGS:
        shared_value(cases, getter, name, why)
    if physics == "ring_pack":
        from .lubrication import _faces   # the coupled pack's own rail-layout check

        _faces(cases)
        for name, getter, why in COUPLED_SETTINGS:
            shared_value(cases, getter, name, why)


def physical_memory_bytes() -> int:
    """Physical memory of this machine [bytes] (8 GB where the system does not say)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        return 8 * 10 ** 9


LINER_ARRAYS = 5   # liner film, viscosity, temperature, start film, returned film


def case_sizes(case: Case) -> tuple[int, int, int]:
    """Floats one case holds, by the field that sizes them: (crank-resolved floats
    (``numerics.crank_step``: pressures, flows, the rings' lift and the store's flank
    gaps and positions, the trace tables, the limit-cycle window of max_period + 1
    cycles of pressures and flows; for the coupled pack also the face and oil traces and
    their window and the per-ring results; with them each face's parameter row and
    flow-factor table, a fixed size), liner nodes (``numerics.liner_node_spacing`` over
    the ring travel, each holding LINER_ARRAYS floats), face rows per film node
    (``numerics.profile_nodes``: each face's film state and work rows))."""
    n_rings = len(case.rings)
    n_vol = 2 * (n_rings - 1) - 1
    k = case.numerics.max_period
    rows = n_vol + 4 * n_rings + 4 + (k + 1) * n_vol + 2 * k
    liner_nodes = face_rows = 0
    if case.numerics.physics == "ring_pack":
        # imported only here: the coupled kernels cost ~0.3 s of a gas-flow `check`
        from .kernels.reynolds import N_FILM, N_PAR_TABLE, N_WK
        from .kernels.ring_pack import N_OIL_TRACE, N_TRACE

        n_faces = sum(2 if r.blade_height > 0 else 1 for r in case.rings.values())
        rows += (1 + k) * (n_faces * N_TRACE + N_OIL_TRACE) + 10 * n_rings
        span = (case.engine.stroke * 1.002 + sum(case.piston.land_height)
                + 2 * sum(r.height for r in case.rings.values()))
        liner_nodes = int(span / case.numerics.liner_node_spacing) + 6
        face_rows = n_faces * (N_FILM + N_WK)
    crank = rows * int(round(720.0 / case.numerics.crank_step)) + 2 * TABLE_POINTS
    if case.numerics.physics == "ring_pack":
        crank += n_faces * N_PAR_TABLE   # each face's parameters and flow-factor table
    return crank, liner_nodes, face_rows


def memory_terms(cases: list[Case]) -> dict[str, np.ndarray]:
    """Estimated memory [bytes] of each case in one batch, by the field that sizes it
    (:func:`case_sizes`); the liner and face arrays are padded to the batch's largest
    grid."""
    sizes = np.array([case_sizes(c) for c in cases], dtype=float).reshape(-1, 3)
    nz_max = sizes[:, 1].max(initial=0.0)
    nodes_max = max((c.numerics.profile_nodes for c in cases
                     if c.numerics.physics == "ring_pack"), default=0)
    scale = 8 * MEMORY_SAFETY
    return {"numerics.crank_step": scale * sizes[:, 0],
            "numerics.liner_node_spacing": scale * nz_max * LINER_ARRAYS * (sizes[:, 1] > 0),
            "numerics.profile_nodes": scale * nodes_max * sizes[:, 2]}


def _gb(n: float) -> str:
    return f"{n / 1e9:.3g} GB"


def check_memory(cases: list[Case], limit: float | None = None) -> None:
    """InputError when the batch's estimated memory exceeds ``limit`` [bytes] (default
    BATCH_MEMORY_FRACTION of the physical memory), naming the field that sizes most."""
    physical = physical_memory_bytes()
    limit = BATCH_MEMORY_FRACTION * physical if limit is None else limit
    terms = memory_terms(cases)
    need = float(sum(t.sum() for t in terms.values()))
    if need <= limit:
        return
    field = max(terms, key=lambda k: terms[k].sum())
    i = int(np.argmax(terms[field]))
    value = getattr(cases[i].numerics, field.split(".")[1])
    raise InputError(cases[i].source, field, value, f"the batch of {len(cases)} case(s) "
                     f"needs about {_gb(need)} of memory (mostly for {field}), more than the "
                     f"limit of {_gb(limit)} ({BATCH_MEMORY_FRACTION:.0%} of this machine's "
                     f"{_gb(physical)})", "a coarser numerics.crank_step or "
                     "liner_node_spacing, fewer profile_nodes, or fewer operating points "
                     "per run")


def check_batch(cases: list[Case]) -> GasBatch:
    """Everything ``ringsim run`` checks before it simulates: the settings the batch
    shares, its memory and every trace file; returns the gas batch (traces read)."""
    check_shared_settings(cases)
    check_memory(cases)
    return build_gas_batch(cases)


def check_study(study) -> None:
    """What ``ringsim study`` needs before it simulates, beyond its own file: the study's
    points pass :func:`check_batch` (traces, shared settings, memory of one sample), and
    no parameter takes two values, each accepted by the base case, of a setting the
    cases of one chunk batch must share."""
    from .case import resolve_cases

    points = set(study.operating_points)
    check_batch(resolve_cases(study.base, only=points))
    for j, prm in enumerate(study.parameters):
        if prm.path.split(".")[-1] not in SHARED_NUMERIC_FIELDS:
            continue
        reference = None
        for v in np.unique(study.values[:, j]):
            text = prm.set_text(v)
            try:
                cases = resolve_cases(study.base, [text], only=points)
            except InputError:
                continue            # an invalid sample: the study marks it and goes on
            if reference is None:
                reference = cases
                continue
            try:
                check_shared_settings(reference + cases)
            except InputError as exc:
                raise InputError(str(study.file), f'parameters."{prm.path}"', float(v),
                                 f"varies a setting all cases of one batch must share "
                                 f"({exc.field}: {exc.reason}); a study runs many samples "
                                 "as one batch", "a fixed value, set in the base case "
                                 "file") from None
