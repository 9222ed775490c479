"""Which case fields each physics reads, and the rule that an unused setting is an error.

``numerics.physics`` selects the labyrinth gas flow alone (``gas_flow``) or the coupled
ring pack (``ring_pack``). A ``--set``, a Python override or a study parameter of a field
the selected physics never reads would change nothing, silently: it is an
:class:`~ringsim_ti.errors.InputError` naming the physics that would read it
(``allow_unused``: a warning instead). :data:`FIELD_PHYSICS` is the one declaration, by
case-file path prefix; tests/test_field_physics.py holds it to the code by running both
physics (a field declared unused leaves a result bit-identical, a read one changes it).
"""
from __future__ import annotations

import functools

from .case import Numerics, field_reference, parse_set
from .errors import InputError

PHYSICS = ("gas_flow", "ring_pack")         # the choices of numerics.physics
_PACK = frozenset({"ring_pack"})
_NOTHING = frozenset()
# The case fields that not every physics reads, by field path or section prefix (ring
# names written <name>); every other field is read by both. Read off the code: the gas
# flow alone reads batch.build_gas_batch's inputs (engine, piston lands, grooves and
# flanks, the rings' gap, clearance, width, height, back volume, pretension, stated
# friction and material (mass, flank contact modulus), gas,
# operating speed / trace / crankcase pressure) and solver.run_cycles' cycle settings;
# the coupled pack adds lubrication.py, friction.py, consumption.py. operating.load and
# name label the case (its name, the store). tests/test_field_physics.py runs both
# physics to hold this table to the code.
FIELD_PHYSICS = {
    "engine.compression_ratio": _NOTHING,       # engine data; no model uses it
    # piston.land_height places the rings on the liner: read by both where end gaps are
    # derived from cold ones (the liner temperature at each ring's TDC position)
    "rings.<name>.kind": _PACK,
    "rings.<name>.crown_height": _PACK,
    "rings.<name>.offset": _PACK,
    "rings.<name>.blade_height": _PACK,
    "rings.<name>.contact_friction": _PACK,
    "rings.<name>.gas_model_friction": frozenset({"gas_flow"}),   # the pack has its films
    "rings.<name>.surface": _PACK,
    "liner": _PACK,
    # derived hot end gaps take the liner's expansion at each ring (thermal_geometry)
    "liner.temperature": frozenset(PHYSICS),
    "liner.temperature_position": frozenset(PHYSICS),
    "liner.material.thermal_expansion": frozenset(PHYSICS),
    "liner.material.density": _NOTHING,         # the liner does not move
    "oil": _PACK,
    "operating.fuel_flow": _PACK,               # oil consumption per fuel
    "numerics.profile_nodes": _PACK,
    "numerics.oil_tolerance": _PACK,
    "numerics.oil_acceleration": _PACK,
    "numerics.newton_tolerance": _PACK,
    "numerics.newton_max_iterations": _PACK,
    "numerics.newton_damping": _PACK,
    "numerics.liner_node_spacing": _PACK,
    "numerics.film_min": _PACK,
    "numerics.film_max": _PACK,
    "consumption": _PACK,
}


def _generic_path(path: str) -> str:
    """``rings.CR.end_gap[0]`` -> ``rings.<name>.end_gap``: the key of FIELD_PHYSICS."""
    parts = path.split("[")[0].split(".")
    if parts[0] == "rings" and len(parts) > 1:
        parts[1] = "<name>"
    return ".".join(parts)


def _leaf_physics(leaf: str) -> frozenset:
    keys = [k for k in FIELD_PHYSICS if leaf == k or leaf.startswith(k + ".")]
    return FIELD_PHYSICS[max(keys, key=len)] if keys else frozenset(PHYSICS)


@functools.lru_cache(maxsize=None)
def field_physics(path: str) -> frozenset:
    """The physics (numerics.physics values) that read a case field, or any field under
    a table path (``oil``, ``rings.CR.material``); an unknown path: all of them (the
    case validation reports it)."""
    key = _generic_path(path)
    leaves = [row[0] for row in field_reference()
              if row[0] == key or row[0].startswith(key + ".")]
    if not leaves:
        return frozenset(PHYSICS)
    return frozenset().union(*(_leaf_physics(leaf) for leaf in leaves))


def selected_physics(cases_or_data, overrides=()) -> set[str]:
    """numerics.physics of resolved cases, or of case-file data (a dict: its
    ``numerics.physics`` or the default, and any operating point's own), with a
    ``numerics.physics`` among the (path, value) ``overrides`` applied last."""
    over = [v for p, v in overrides if p == "numerics.physics" and isinstance(v, str)]
    if over:
        return {over[-1]}
    if not isinstance(cases_or_data, dict):
        return {c.numerics.physics for c in cases_or_data}
    tables = [cases_or_data] + [op for op in cases_or_data.get("operating_point", [])
                                if isinstance(op, dict)]
    found = {t["numerics"].get("physics") for t in tables
             if isinstance(t.get("numerics"), dict)} - {None}
    base = cases_or_data.get("numerics")
    if not isinstance(base, dict) or "physics" not in base:
        found.add(Numerics.physics)       # a point without its own takes the default
    return {v for v in found if isinstance(v, str)}


def unused_message(path: str, physics: set[str]) -> str | None:
    """Why a setting of ``path`` does nothing under ``physics``, or None if it is read."""
    readers = field_physics(path)
    if readers & physics:
        return None
    used = ("used by " + ", ".join(f'"{p}"' for p in sorted(readers)) if readers
            else "read by no physics: descriptive data")
    selected = " or ".join(f'"{p}"' for p in sorted(physics))
    return f"not read by numerics.physics = {selected} ({used})"


def unused_error(file: str, field: str, value, reason: str, allow_unused: bool) -> str:
    """Raise the InputError of an unused setting, or return its warning (allow_unused)."""
    if not allow_unused:
        raise InputError(file, field, value, reason + "; --allow-unused accepts it")
    return InputError(file, field, value, reason + "; accepted (--allow-unused)").message()


def check_unused(cases_or_data, overrides, source: str = "--set",
                 allow_unused: bool = False) -> list[str]:
    """InputError for the first override that the selected physics does not read.

    cases_or_data: resolved cases or case-file data (see :func:`selected_physics`);
    overrides: ``PATH=VALUE`` strings, a {path: value} dict, or (path, value) pairs;
    source: what the message names (``--set``, a study file). allow_unused: return the
    messages (warnings) instead of raising."""
    if isinstance(overrides, dict):
        pairs = list(overrides.items())
    else:
        pairs = [parse_set(o) if isinstance(o, str) else tuple(o) for o in overrides]
    physics = selected_physics(cases_or_data, pairs)
    warnings = []
    for path, value in pairs:
        reason = unused_message(path, physics)
        if reason is None:
            continue
        warnings.append(unused_error(source, path, value, reason, allow_unused))
    return warnings


