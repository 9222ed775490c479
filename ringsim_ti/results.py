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


def store_contents(cases: list[Case], gas: GasResult, lube=None, oil=None) -> tuple[dict, dict]:
    """(coords, variables) of the result store for one batch (lube: a LubeResult, oil: a
    ConsumptionResult, each or None)."""
    from .friction import piston_motion
    ring_names = cases[0].ring_names
    n_rings = len(ring_names)
    # float: the seating is blended over a force band near the switch (an int8 store read
    # every blended value as 0); NaN for the rings the gas flow does not seat (oil ring)
    seat = np.full((len(cases), n_rings, gas.crank_angle.size), np.nan)
    seat[:, : gas.ring_seat.shape[1]] = gas.ring_seat
    motion = piston_motion(cases, gas.crank_angle)
    coords = {
        "case": Variable(("case",), np.arange(len(cases)), "1", "case index"),
        "crank_angle": Variable(("crank_angle",), gas.crank_angle, "deg",
                                "crank angle, 0 = gas-exchange TDC, firing TDC at 360 deg"),
        "volume": Variable(("volume",), np.array(gas.volume_names, dtype=object), "",
                           "labyrinth volume, top to bottom"),
        "ring": Variable(("ring",), np.array(ring_names, dtype=object), "",
                         "ring, top to bottom"),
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
        "ring_flank": Variable(("case", "ring", "crank_angle"), seat, "1",
                               "groove flank the ring is seated on: +1 lower, -1 upper, "
                               "between: blended near the switch of the net axial force "
                               "(tanh over a force band); NaN not modelled (oil ring)",
                               {"valid_min": -1.0, "valid_max": 1.0}),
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
