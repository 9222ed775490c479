"""Input errors: one clear line naming file, field, value and what is allowed."""
from __future__ import annotations

VALUE_CHARS = 60     # longest value shown in a message (longer ones end in "...")


class InputError(Exception):
    """Bad user input, reported as ``FILE: FIELD = VALUE: REASON (allowed ...)``.

    The CLI prints ``ringsim: error: <message>`` and exits with code 2.
    """

    def __init__(self, file: str, field: str, value, reason: str, allowed: str | None = None):
        self.file = str(file)
        self.field = field
        self.value = value
        self.reason = reason
        self.allowed = allowed
        super().__init__(self.message())

    def message(self) -> str:
        value = short_value(self.value)
        text = f"{self.file}: {self.field or '<file>'} = {value}: {self.reason}"
        if self.allowed:
            text += f" (allowed {self.allowed})"
        return one_line(text)


def plain(value):
    """numpy scalars and arrays as the Python numbers and lists they hold, so a
    message shows ``1e+300``, not ``np.float64(1e+300)``."""
    if type(value).__module__ == "numpy":
        if hasattr(value, "tolist"):
            return value.tolist()
        if hasattr(value, "item"):
            return value.item()
    if isinstance(value, (list, tuple)):
        return type(value)(plain(v) for v in value)
    return value


def short_value(value, limit: int = VALUE_CHARS) -> str:
    """repr of a value, plain Python, cut to ``limit`` characters."""
    try:
        text = repr(plain(value))
    except (RecursionError, ValueError):   # a pathologically nested value, a huge int
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def one_line(text: str) -> str:
    """The text with every non-printable character (newline, NUL, escape...) written
    as its escape sequence: a message is one terminal line whatever the input held."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii")
                   for ch in text)
