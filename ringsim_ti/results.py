"""Run results -> store variables (units on every number); the summary table is
ringsim_ti.summary_table."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .case import Case, case_to_dict, to_toml
from .store import Variable

if TYPE_CHECKING:   # annotations only: `check` prints resolved_toml without the solver
    from .solver import GasResult


CASE_COORDS = "case_name engine_speed load"       # the CF ``coordinates`` of per-case data
OUTPUT = {"scalar_output": 1}                      # marks a scalar result (studies, plots)


def case_coordinates(names, speeds, loads) -> dict:
    """The per-case coordinate variables: operating-point name, engine speed, load."""
    return {
        "case_name": Variable(("case",), np.array(names, dtype=object), "",
                              "operating-point name"),
        "engine_speed": Variable(("case",), np.asarray(speeds, np.float64), "rpm",
                                 "engine speed"),
        "load": Variable(("case",), np.asarray(loads, np.float64), "1",
                         "load as a fraction of full-load power"),
    }


def outcome_variables(converged, cycles, period, reasons) -> dict:
    """converged / status flags (CF flag_values, flag_meanings) with the status text."""
    from .schema import CONVERGED_FLAGS, STATUS_FLAGS, status_codes

    return {
        "cycles": Variable(("case",), np.asarray(cycles).astype(np.int32), "1",
                           "cycles computed until periodic"),
        "converged": Variable(("case",), np.asarray(converged).astype(np.int8), "1",
                              "1 if the cycle converged, else 0", dict(CONVERGED_FLAGS)),
        "period": Variable(("case",), np.asarray(period).astype(np.int32), "1",
                           "cycles the converged limit cycle spans (0: not periodic); its "
                           "crank-angle traces, totals and cycle means are the mean over them"),
        "status": Variable(("case",), status_codes(reasons), "1", "outcome of the case "
                           "(reason in status_reason)", dict(STATUS_FLAGS)),
        "status_reason": Variable(("case",), np.array(reasons, dtype=object), "",
                                  "'ok' or the failure reason"),
    }


def _per_ring(gas: GasResult, n_rings: int, cases: list[Case]) -> dict:
    """The gas flow's per-ring arrays and ring-motion events widened to every ring (NaN:
    the oil ring, which the gas flow does not model)."""
    from . import ring_motion as rm

    events = {
        "lift_off_angle": rm.lift_off_angles(gas.ring_lift, gas.side_clearance,
                                             gas.crank_angle),
        "groove_crossings": rm.crossings_per_stroke(gas.ring_lift, gas.side_clearance,
                                                    gas.crank_angle).astype(float),
        "collapse_angle": rm.collapse_angles(gas, cases),
    }
    out = {}
    for name in ("ring_lift", "flank_gap_upper", "flank_gap_lower", "leak_end_gap",
                 "leak_flank", "side_clearance") + tuple(events):
        a = events[name] if name in events else getattr(gas, name)
        wide = np.full((a.shape[0], n_rings) + a.shape[2:], np.nan)
        wide[:, : a.shape[1]] = a
        out[name] = wide
    out["ring_flank"] = 1.0 - 2.0 * rm.groove_position(out["ring_lift"], out["side_clearance"])
    out["ring_flank"][np.isnan(out["ring_lift"])] = np.nan
    return out


def ring_motion_variables(r: dict) -> dict:
    """Store variables of the rings' axial motion in their grooves and leak paths."""
    ring_t = ("case", "ring", "crank_angle")
    return {
        "ring_lift": Variable(ring_t, r["ring_lift"], "m", "ring position in its groove: "
                              "lift of its lower side face above the lower flank (mean "
                              "planes; side clearance = fully up); NaN not modelled (oil ring)"),
        "ring_flank": Variable(ring_t, r["ring_flank"], "1", "ring position relative to its "
                               "flanks, 1 - 2 lift / side clearance: +1 on the lower flank, "
                               "-1 on the upper, between: in flight (beyond +-1: asperities "
                               "compressed); NaN not modelled (oil ring)"),
        "flank_gap_upper": Variable(ring_t, r["flank_gap_upper"], "m", "gap of the upper "
                                    "flank as its gas flow sees it (the gap the ring leaves "
                                    "plus piston.flank_seal_gap)"),
        "flank_gap_lower": Variable(ring_t, r["flank_gap_lower"], "m", "gap of the lower "
                                    "flank as its gas flow sees it"),
        "leak_end_gap": Variable(("case", "ring"), r["leak_end_gap"], "kg", "gas mass "
                                 "through the ring's end gap per cycle and cylinder (+ down)",
                                 dict(OUTPUT)),
        "leak_flank": Variable(("case", "ring"), r["leak_flank"], "kg", "gas mass past the "
                               "ring's lower flank (behind the ring) per cycle and cylinder "
                               "(+ down)", dict(OUTPUT)),
        "lift_off_angle": Variable(("case", "ring", "event"), r["lift_off_angle"], "deg",
                                   "crank angles where the ring crosses the middle of its "
                                   "groove upwards, lifting off its lower flank (first "
                                   "events, NaN: none)"),
        "groove_crossings": Variable(("case", "ring", "stroke"), r["groove_crossings"], "1",
                                     "crossings of the groove's middle per stroke; 3 or more: "
                                     "the ring flutters"),
        "collapse_angle": Variable(("case", "ring", "event"), r["collapse_angle"], "deg",
                                   "crank angles where a radial collapse begins: gas load on "
                                   "the running face above pretension plus back pressure "
                                   "(ringsim_ti.ring_motion; first events, NaN: none)"),
    }


def store_contents(cases: list[Case], gas: GasResult, lube=None, oil=None) -> tuple[dict, dict]:
    """(coords, variables) of the result store for one batch (lube: a LubeResult, oil: a
    ConsumptionResult, each or None)."""
    from . import ring_motion as rm
    from .friction import piston_motion
    ring_names = cases[0].ring_names
    n_rings = len(ring_names)
    per_ring = _per_ring(gas, n_rings, cases)
    motion = piston_motion(cases, gas.crank_angle)
    coords = {
        "case": Variable(("case",), np.arange(len(cases)), "1", "case index"),
        "crank_angle": Variable(("crank_angle",), gas.crank_angle, "deg",
                                "crank angle, 0 = gas-exchange TDC, firing TDC at 360 deg"),
        "volume": Variable(("volume",), np.array(gas.volume_names, dtype=object), "",
                           "labyrinth volume, top to bottom"),
        "ring": Variable(("ring",), np.array(ring_names, dtype=object), "",
                         "ring, top to bottom"),
        "event": Variable(("event",), np.arange(rm.N_EVENTS), "1",
                          "index of a ring-motion event within the cycle"),
        "stroke": Variable(("stroke",), np.array(rm.STROKES, dtype=object), "",
                           "stroke of the four-stroke cycle, 180 deg each from 0 deg"),
    }
    variables = {
        **case_coordinates([c.name for c in cases], [c.operating.speed for c in cases],
                           [c.operating.load for c in cases]),
        "piston_position": Variable(("case", "crank_angle"), motion[:, :, 0], "m",
                                    "piston displacement from TDC (+ towards the crank)"),
        "piston_velocity": Variable(("case", "crank_angle"), motion[:, :, 1], "m/s",
                                    "piston velocity (+ towards the crank)"),
        "p_cyl": Variable(("case", "crank_angle"), gas.p_cyl, "Pa", "cylinder pressure"),
        "p_interring": Variable(("case", "volume", "crank_angle"), gas.p_interring, "Pa",
                                "pressure of the labyrinth volumes"),
        "p_interring_max": Variable(("case", "volume"), gas.p_interring.max(axis=2), "Pa",
                                    "peak pressure of the labyrinth volumes", dict(OUTPUT)),
        "mdot_blowby": Variable(("case", "crank_angle"), gas.mdot_blowby, "kg/s",
                                "gas mass flow into the crankcase, one cylinder (+ to crankcase)"),
        "mdot_blowback": Variable(("case", "crank_angle"), gas.mdot_blowback, "kg/s",
                                  "gas mass flow from the ring pack into the chamber, one "
                                  "cylinder (+ into the chamber)"),
        **ring_motion_variables(per_ring),
        "blowby": Variable(("case",), gas.blowby, "l/min",
                           "engine blow-by at meter conditions (101325 Pa, 293.73 K, "
                           "M = 28.607 g/mol), all cylinders", dict(OUTPUT)),
        **outcome_variables(gas.converged, gas.cycles, _period(gas), gas.status),
    }
    if lube is not None:
        variables.update(lube_variables(lube))
    if oil is not None:
        variables.update(consumption_variables(oil))
    return coords, _with_coordinates(variables)


def _with_coordinates(variables: dict) -> dict:
    """Every per-case data variable names the per-case coordinates (CF ``coordinates``)."""
    for name, var in variables.items():
        if var.dims[0] == "case" and name not in CASE_COORDS.split():
            var.attrs.setdefault("coordinates", CASE_COORDS)
    return variables


def consumption_variables(oil) -> dict:
    """Store variables of the oil consumption results and the oil balance."""
    from .consumption import BALANCE_TERMS

    cc = ("case", "crank_angle")
    out = {
        "mdot_evaporation": Variable(cc, oil.mdot_evaporation, "kg/s", "oil evaporating from "
                                     "the free liner surface above the top ring, one cylinder "
                                     "(NaN: the trace has no T_gas_K column)"),
        "mdot_blowback_oil": Variable(cc, oil.mdot_blowback_oil, "kg/s", "oil entrained into "
                                      "the chamber by the blow-back gas, one cylinder"),
        "mdot_throwoff": Variable(cc, oil.mdot_throwoff, "kg/s", "oil thrown off the top "
                                  "ring's leading edge into the chamber, one cylinder"),
        "mdot_top_land": Variable(cc, oil.mdot_top_land, "kg/s", "oil the top ring leaves on "
                                  "the liner above its TDC position when its up-stroke ends "
                                  "(its leading-edge pool), consumed in the chamber, one "
                                  "cylinder"),
        "loc_evaporation": Variable(("case",), oil.loc_evaporation, "g/h",
                                    "oil consumption by evaporation, engine (all cylinders)",
                                    dict(OUTPUT)),
        "loc_blowback": Variable(("case",), oil.loc_blowback, "g/h",
                                 "oil consumption by blow-back entrainment, engine", dict(OUTPUT)),
        "loc_throwoff": Variable(("case",), oil.loc_throwoff, "g/h",
                                 "oil consumption by throw-off, engine", dict(OUTPUT)),
        "loc_top_land": Variable(("case",), oil.loc_top_land, "g/h", "oil consumption from "
                                 "the liner above the top ring's TDC position, engine (all the "
                                 "oil the top ring leaves there: an upper bound of this "
                                 "source)", dict(OUTPUT)),
        "loc_total": Variable(("case",), oil.loc_total, "g/h", "total oil consumption, engine "
                              "(evaporation + blow-back + throw-off + top land)", dict(OUTPUT)),
        "loc_fuel_ratio": Variable(("case",), oil.loc_fuel_ratio, "1", "oil consumption over "
                                   "the measured fuel flow (NaN: fuel flow not given)",
                                   dict(OUTPUT)),
        "land_oil_film": Variable(("case",), oil.land_oil_film, "m", "cycle-mean oil film on "
                                  "the liner between the first two rings (the second land's "
                                  "film of the blow-back entrainment)"),
    }
    for name, (_, long_name) in BALANCE_TERMS.items():
        out[f"oil_balance_{name}"] = Variable(("case",), oil.oil_balance[name], "g/h",
                                              long_name + ", engine, per cycle as a mass rate")
    out["oil_balance_residual_relative"] = Variable(
        ("case",), oil.oil_balance["residual_relative"], "1",
        "|oil_balance_residual| / oil_balance_through", dict(OUTPUT))
    return out


def lube_variables(lube) -> dict:
    """Store variables of the lubrication and friction results."""
    rc = ("case", "ring", "crank_angle")
    return {
        "moft": Variable(rc, lube.moft, "m", "minimum oil film thickness"),
        "moft_min": Variable(("case", "ring"), lube.moft_min, "m", "smallest minimum oil film "
                             "of the cycle (of any cycle of a limit cycle, whose moft trace is "
                             "the period mean)", dict(OUTPUT)),
        "f_friction_hd": Variable(rc, lube.f_friction_hd, "N", "viscous friction force on "
                                  "the ring along the piston axis (+ towards the crank)"),
        "f_friction_ct": Variable(rc, lube.f_friction_ct, "N", "asperity friction force on "
                                  "the ring along the piston axis (+ towards the crank)"),
        "f_hd": Variable(rc, lube.f_hd, "N", "radial hydrodynamic force (film pressure above "
                         "the local gas pressure)"),
        "f_ct": Variable(rc, lube.f_ct, "N", "radial asperity contact force"),
        "f_gas": Variable(rc, lube.f_gas, "N", "net radial gas force towards the liner "
                          "(behind the ring minus on the face)"),
        "x_inlet": Variable(rc, lube.x_inlet, "m", "start of the full film from the face "
                            "centre (+ towards the crank)"),
        "x_outlet": Variable(rc, lube.x_outlet, "m", "end of the full film from the face "
                             "centre (+ towards the crank)"),
        "oil_film_left": Variable(rc, lube.oil_film_left, "m", "oil film the ring leaves on "
                                  "the liner"),
        "fmep_hd": Variable(("case", "ring"), lube.fmep_hd, "Pa", "hydrodynamic friction mep",
                            dict(OUTPUT)),
        "fmep_ct": Variable(("case", "ring"), lube.fmep_ct, "Pa", "asperity friction mep",
                            dict(OUTPUT)),
        "fmep": Variable(("case", "ring"), lube.fmep, "Pa", "friction mean effective pressure",
                         dict(OUTPUT)),
        "fmep_pack": Variable(("case",), lube.fmep.sum(axis=1), "Pa", "ring pack friction mep "
                              "(sum over the rings)", dict(OUTPUT)),
        "fmep_pack_hd": Variable(("case",), lube.fmep_hd.sum(axis=1), "Pa", "ring pack "
                                 "hydrodynamic friction mep", dict(OUTPUT)),
        "fmep_pack_ct": Variable(("case",), lube.fmep_ct.sum(axis=1), "Pa", "ring pack "
                                 "asperity friction mep", dict(OUTPUT)),
        "newton_iterations_mean": Variable(("case",), lube.newton_iterations_mean, "1",
                                           "Newton iterations per ring face and crank step"),
        "newton_iterations_max": Variable(("case",), lube.newton_iterations_max, "1",
                                          "largest Newton iteration count"),
        "film_passes_mean": Variable(("case",), lube.film_passes_mean, "1",
                                     "active-set passes of the film solves per ring face and "
                                     "crank step"),
        "film_passes_max": Variable(("case",), lube.film_passes_max, "1",
                                    "largest pass count of a ring face and crank step"),
        "force_unbalanced_fraction": Variable(
            ("case",), lube.unbalanced_fraction, "1",
            "share of face-steps with a radial force residual above 1 % (a starved face "
            "floating at the height of the oil film it meets, where the film load jumps)"),
    }


def _period(gas: GasResult) -> np.ndarray:
    if gas.period is None:
        return gas.converged.astype(np.int32)
    return gas.period.astype(np.int32)


def resolved_toml(cases: list[Case]) -> str:
    """All resolved cases as one TOML document: a table ``[case."<name>"]`` per case."""
    return to_toml({"case": {c.name: case_to_dict(c) for c in cases}})
