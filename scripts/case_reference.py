"""Write the case-file field reference into docs/case-files.md.

The table (Markdown, one row per field: path, SI unit, default, allowed values,
meaning) is generated from ``ringsim_ti.case.field_reference()``, where the
fields and their defaults live, and replaces what stands between the marker
lines ``<!-- fields:begin -->`` and ``<!-- fields:end -->`` of the page.

    python scripts/case_reference.py            # refresh docs/case-files.md
    python scripts/case_reference.py --check    # exit 1 if the page is out of date
    python scripts/case_reference.py --print    # print the table only

A page without both markers (in that order) is one error line, exit code 2.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ringsim_ti.case import field_reference  # noqa: E402

PAGE = ROOT / "docs" / "case-files.md"
BEGIN = "<!-- fields:begin -->"
END = "<!-- fields:end -->"


def table() -> str:
    """The field reference as Markdown table lines (ending in a newline)."""
    rows = ["| field | unit | default | allowed | meaning |", "|---|---|---|---|---|"]
    rows += [f"| `{path}` | {unit or '-'} | {default} | {allowed or '-'} | {doc} |"
             for path, unit, default, allowed, doc in field_reference()]
    return "\n".join(rows) + "\n"


def _parts(text: str, page: Path) -> tuple[str, str, str]:
    """(text up to and with the begin marker line, the table between, the end marker on)."""
    head, sep, rest = text.partition(BEGIN + "\n")
    old, sep2, tail = rest.partition(END)
    if not sep or not sep2:
        raise ValueError(f"{page}: markers {BEGIN} / {END} not found (each on its own "
                         "line, begin first)")
    return head + sep, old, sep2 + tail


def splice(text: str, new_table: str, page: Path = PAGE) -> str:
    """``text`` with the lines between the markers replaced by ``new_table``."""
    head, _, tail = _parts(text, page)
    return head + new_table + tail


def generated_block(text: str, page: Path = PAGE) -> str:
    """What stands between the markers of ``text`` now."""
    return _parts(text, page)[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true",
                      help="exit 1 if the page's table differs from the generated one")
    mode.add_argument("--print", dest="print_only", action="store_true",
                      help="print the table, change nothing")
    args = ap.parse_args(argv)
    new = table()
    if args.print_only:
        print(new, end="")
        return 0
    text = PAGE.read_text(encoding="utf-8")
    try:
        updated = splice(text, new)
    except ValueError as exc:
        print(f"case_reference.py: error: {exc}", file=sys.stderr)
        return 2
    if args.check:
        if updated != text:
            print(f"{PAGE.relative_to(ROOT)}: field table out of date; run "
                  "python scripts/case_reference.py", file=sys.stderr)
            return 1
        print(f"{PAGE.relative_to(ROOT)}: field table up to date ({len(field_reference())} "
              "fields)")
        return 0
    if updated != text:
        PAGE.write_text(updated, encoding="utf-8")
    print(f"{PAGE.relative_to(ROOT)}: field table {'rewritten' if updated != text else 'up to date'}"
          f" ({len(field_reference())} fields)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
