"""The README and the docs/ pages: the generated field table is current, every case field
is documented, every fence names its language, relative links resolve, and every
documented command and Python example runs (how, and with which limits:
tests/doc_commands.py)."""
from __future__ import annotations

import importlib.util
import shlex
import subprocess
import sys
import time
from pathlib import Path

import pytest

from doc_blocks import Block, anchors, blocks, commands, links, pages, where
from doc_commands import (EXPECTED_EXIT, argv, check_not_run, kind, limited,
                          only_cycle_limit_failures, outputs, run, steps, workdir)
from helpers import ROOT
from ringsim_ti.case import field_reference

CASE_FILES = ROOT / "docs" / "case-files.md"
LANGUAGES = {"sh", "python", "text", "toml"}


def _case_reference():
    spec = importlib.util.spec_from_file_location("case_reference",
                                                  ROOT / "scripts" / "case_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ------------------------------------------------------------------ field reference
def test_field_table_is_what_case_reference_generates():
    ref = _case_reference()
    assert ref.generated_block(CASE_FILES.read_text(encoding="utf-8")) == ref.table(), \
        "docs/case-files.md: field table out of date; run python scripts/case_reference.py"


def test_case_reference_rewrites_only_the_table_between_the_markers():
    ref = _case_reference()
    text = CASE_FILES.read_text(encoding="utf-8")
    stale = ref.splice(text, "| field |\n|---|\n| `engine.bore` |\n")
    assert stale != text and ref.splice(stale, ref.table()) == text
    with pytest.raises(ValueError, match="markers"):
        ref.splice(text.replace(ref.END, ""), ref.table())
    res = subprocess.run([sys.executable, str(ROOT / "scripts" / "case_reference.py"),
                          "--check"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_case_files_page_documents_every_field():
    text = CASE_FILES.read_text(encoding="utf-8")
    missing = [row[0] for row in field_reference() if f"`{row[0]}`" not in text]
    assert not missing, f"docs/case-files.md lacks: {missing}"


# ------------------------------------------------------------------ conventions, links
def test_every_fence_names_its_language():
    bad = [f"{where(b.page, b.line)}: ```{b.lang}" for p in pages()
           for b in blocks(p) if b.lang not in LANGUAGES]
    assert not bad, f"fences need one of {sorted(LANGUAGES)}: {bad}"


def test_relative_links_resolve():
    broken = []
    for page in pages() + [ROOT / "CHANGELOG.md"]:
        for target in links(page):
            path, _, anchor = target.partition("#")
            dest = (page.parent / path) if path else page
            if not dest.exists():
                broken.append(f"{page.relative_to(ROOT)}: {target} (no such file)")
            elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                broken.append(f"{page.relative_to(ROOT)}: {target} (no such heading)")
    assert not broken, broken


def test_command_extraction_follows_the_convention(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("```sh\n# a comment line\nringsim check a.toml   # trailing\n\n"
                    "pip install -e . && ringsim run a.toml -o a.h5\n```\n"
                    "```text\nringsim run [--set PATH=VALUE]\n```\n")
    sh, text = blocks(page)
    assert (sh.lang, text.lang) == ("sh", "text")
    got = [tokens for _, _, tokens in commands(sh)]
    assert got == [["ringsim", "check", "a.toml"],
                   ["pip", "install", "-e", ".", "&&", "ringsim", "run", "a.toml", "-o", "a.h5"]]
    assert steps(got[1]) == [["pip", "install", "-e", "."], ["ringsim", "run", "a.toml", "-o", "a.h5"]]
    assert outputs(steps(got[1])[1]) == ["a.h5"]
    for line in ("$ ringsim check a.toml", "ringsim check a.toml | head", "ringsim run \\"):
        with pytest.raises(ValueError, match="one plain command per line"):
            commands(Block(page, 1, "sh", line + "\n"))


def test_readme_commands_are_extracted():
    found = {text for b in blocks(ROOT / "README.md") if b.lang == "sh"
             for _, text, _ in commands(b)}
    assert shlex.join(["pip", "install", "-e", ".", "&&", "ringsim", "run",
                       "cases/ea111/engine_map.toml", "-o", "ea111.h5"]) in found
    assert shlex.join(["pip", "install", "-e", ".[test]", "&&", "python", "-m", "pytest",
                       "-q"]) in found


def test_not_run_steps_are_checked_for_what_they_name():
    assert check_not_run(["pip", "install", "-e", ".[test]"]) is None
    assert "no extra" in check_not_run(["pip", "install", "-e", ".[nosuchextra]"])
    assert "no pyproject" in check_not_run(["pip", "install", "-e", "nosuchdir"])


# ------------------------------------------------------------------ running them all
def _run_step(at: str, text: str, step: list[str], cwd: Path, log: list) -> list[str]:
    """Run one step of a documented command line; its failures."""
    if kind(step):
        problem = check_not_run(step)
        return [f"{at}: {shlex.join(step)}: {problem}"] if problem else []
    cmd = limited(step, cwd)
    t0 = time.perf_counter()
    res = run(argv(cmd), cwd)
    log.append(f"{time.perf_counter() - t0:6.1f} s  {shlex.join(cmd)}")
    expected = EXPECTED_EXIT.get(text, 0)
    ok = res.returncode == expected
    if not ok and res.returncode == 1 and cmd != step and cmd[1] == "run":
        problem = only_cycle_limit_failures(cwd / outputs(step)[0]) if outputs(step) else \
            "no store to read the failures from"
        ok = problem is None
    failures = [] if ok else [f"{at}: {shlex.join(cmd)}: exit {res.returncode} "
                              f"(expected {expected})\n{res.stderr[-1500:]}"]
    for out in outputs(step):
        path = cwd / out
        if not path.exists() or (path.is_dir() and not any(path.iterdir())):
            failures.append(f"{at}: {shlex.join(cmd)}: wrote nothing at {out}")
    return failures


def _run_python(block: Block, cwd: Path, log: list) -> list[str]:
    at = where(block.page, block.line)
    script = cwd / f"example_{block.page.stem}_{block.line}.py"
    script.write_text(block.text, encoding="utf-8")
    t0 = time.perf_counter()
    res = run([sys.executable, script.name], cwd)
    log.append(f"{time.perf_counter() - t0:6.1f} s  python block {at}")
    return [] if res.returncode == 0 else \
        [f"{at}: python example: exit {res.returncode}\n{res.stderr[-1500:]}"]


def test_every_documented_command_and_example_runs(tmp_path):
    cwd, failures, log = workdir(tmp_path), [], []
    for page in pages():
        for block in blocks(page):
            if block.lang == "python":
                failures += _run_python(block, cwd, log)
            elif block.lang == "sh":
                for line, text, tokens in commands(block):
                    for step in steps(tokens):
                        failures += _run_step(where(page, line), text, step, cwd, log)
    print("\n".join(log))
    assert len(log) >= 10, log          # the README alone documents more commands than that
    assert not failures, "\n\n".join(failures)
