"""Reading the README and docs/ pages: fenced code blocks, commands, links, headings.

The convention (docs/index.md, "Conventions of these pages"): commands live in
```sh fences, one command per line, no ``$ `` prompt, an optional trailing
``# comment``; Python examples in ```python fences; synopses, output and other
text in ```text (``toml`` for case and study files). Every fence names its
language.
"""
from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path

from helpers import ROOT

FENCE = re.compile(r"^(`{3,})([^`]*)$")
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
CODE_SPAN = re.compile(r"(`+).+?\1")
SHELL_OPERATORS = {"|", "||", ";", "&", ">", ">>", "<", "2>", "2>&1"}


@dataclass(frozen=True)
class Block:
    """One fenced code block: its page, first line number (1-based), language and text."""

    page: Path
    line: int
    lang: str
    text: str


def where(page: Path, line: int) -> str:
    """``PAGE:LINE``, the page relative to the checkout where it is inside it."""
    return f"{page.relative_to(ROOT) if page.is_relative_to(ROOT) else page}:{line}"


def pages() -> list[Path]:
    """The README first, then the docs/ pages by name (the order their examples run in)."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def blocks(page: Path) -> list[Block]:
    """The fenced code blocks of a Markdown page, in order (an unclosed fence: ValueError)."""
    out, opener, start, lang, body = [], None, 0, "", []
    for no, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        m = FENCE.match(line.rstrip())
        if opener is None and m:
            opener, start, lang, body = m.group(1), no, m.group(2).strip(), []
        elif opener is not None and m and m.group(2).strip() == "" and \
                len(m.group(1)) >= len(opener):
            out.append(Block(page, start, lang, "\n".join(body) + "\n"))
            opener = None
        elif opener is not None:
            body.append(line)
    if opener is not None:
        raise ValueError(f"{page}:{start}: fence not closed")
    return out


def outside_fences(page: Path) -> list[str]:
    """The lines of a page that are not inside a fenced block."""
    lines, inside = [], None
    for line in page.read_text(encoding="utf-8").splitlines():
        m = FENCE.match(line.rstrip())
        if m and (inside is None or (m.group(2).strip() == "" and len(m.group(1)) >= len(inside))):
            inside = m.group(1) if inside is None else None
        elif inside is None:
            lines.append(line)
    return lines


def commands(block: Block) -> list[tuple[int, str, list[str]]]:
    """(line number, command text, argv tokens) of every command line of an ``sh`` block.

    Raises ValueError for a line the convention does not allow (a ``$`` prompt,
    a continuation backslash, pipes or redirections)."""
    out = []
    for offset, raw in enumerate(block.text.splitlines(), 1):
        line = raw.strip()
        at = where(block.page, block.line + offset)
        if not line or line.startswith("#"):
            continue
        try:
            tokens = shlex.split(line, comments=True) if not line.endswith("\\") else ["\\"]
        except ValueError as exc:
            raise ValueError(f"{at}: {line!r}: {exc}") from None
        if tokens[0] in ("$", "\\") or SHELL_OPERATORS & set(tokens):
            raise ValueError(f"{at}: {line!r}: one plain command per line (no $ prompt, "
                             "no continuation, no pipes or redirections; && joins steps)")
        out.append((block.line + offset, shlex.join(tokens), tokens))
    return out


def slug(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces -> '-'."""
    text = CODE_SPAN.sub(lambda m: m.group(0).strip("`"), heading.strip()).lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """The heading anchors of a page."""
    return {slug(line.lstrip("#")) for line in outside_fences(page) if line.startswith("#")}


def links(page: Path) -> list[str]:
    """Relative link targets of a page (web and mail links, links in code left out)."""
    text = "\n".join(CODE_SPAN.sub("", line) for line in outside_fences(page))
    return [t for t in LINK.findall(text)
            if not re.match(r"^[a-z][a-z0-9+.-]*:", t, re.IGNORECASE)]
