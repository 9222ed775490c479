"""The README: the two fresh-machine commands, the CI entry point, links to every docs page,
and a size a newcomer reads (the reference lives in docs/)."""
from helpers import ROOT

README = ROOT / "README.md"
RUN_MAP = "pip install -e . && ringsim run cases/ea111/engine_map.toml -o ea111.h5"
RUN_TESTS = 'pip install -e ".[test]" && python -m pytest -q'


def test_readme_has_the_two_fresh_machine_commands():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert RUN_MAP in lines
    assert RUN_TESTS in lines


def test_ci_runs_exactly_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    commands = [line for line in ci if line.strip() and not line.startswith("#")
                and not line.startswith(("set ", "cd "))]
    assert commands == [RUN_TESTS]


def test_readme_links_every_docs_page():
    text = README.read_text(encoding="utf-8")
    missing = [p.name for p in sorted((ROOT / "docs").glob("*.md"))
               if f"(docs/{p.name})" not in text]
    assert not missing, f"README links no {missing}"


def test_readme_stays_a_short_page():
    size = len(README.read_bytes())
    assert size < 10_000, f"README.md is {size} bytes; move reference text to docs/"
