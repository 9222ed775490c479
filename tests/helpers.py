"""Shared helpers of the Python-layer tests: small case files built from the EA111 map."""
from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

from ringsim_ti.case import to_toml

ROOT = Path(__file__).resolve().parents[1]
EA111 = ROOT / "cases" / "ea111" / "engine_map.toml"
# The map runs the coupled ring pack; the tests of the gas flow ask for it explicitly,
# with the settings the blow-by validation uses (scripts/validate_blowby.py)
GAS_FLOW = {"physics": "gas_flow", "cycle_tolerance": 1e-4, "max_cycles": 30}
GAS_FLOW_SETS = [f"numerics.{k}={v!r}" for k, v in GAS_FLOW.items()]


def ea111_sections(gas_flow: bool = True) -> tuple[dict, list[dict]]:
    """(sections, operating points) of the EA111 case file as plain data; gas_flow:
    its numerics switched to the labyrinth gas flow alone (GAS_FLOW)."""
    with open(EA111, "rb") as fh:
        data = tomllib.load(fh)
    ops = data.pop("operating_point")
    if gas_flow:
        data["numerics"].update(GAS_FLOW)
    return data, ops


def op_text(op: dict) -> str:
    simple = {k: v for k, v in op.items() if not isinstance(v, dict)}
    text = "[[operating_point]]\n" + to_toml(simple)
    for k, v in op.items():
        if isinstance(v, dict):
            text += to_toml(v, f"operating_point.{k}")
    return text


def write_case(tmp: Path, sections: dict | None = None, ops: list[dict] | None = None,
               name: str = "case.toml", copy_traces: bool = True) -> Path:
    """Write a case file into tmp (with the traces it names copied beside it)."""
    base, all_ops = ea111_sections()
    sections = base if sections is None else sections
    ops = all_ops[-1:] if ops is None else ops
    top = {k: v for k, v in sections.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in sections.items() if isinstance(v, dict)}
    text = to_toml(top) + "\n" + to_toml(tables) + "\n" + "\n".join(op_text(o) for o in ops)
    path = tmp / name
    path.write_text(text)
    if copy_traces:
        for o in ops:
            src = EA111.parent / o["p_cyl"]
            dst = tmp / o["p_cyl"]
            if src.exists() and not dst.exists():
                dst.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy(src, dst)
    return path
