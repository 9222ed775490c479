"""Progress of ``ringsim run`` and ``ringsim study`` on stderr.

On a terminal: a tqdm bar. Elsewhere (a CI log, nohup, a pipe) a bar would be
nothing or a mess of carriage returns, so a plain line is printed instead, at most
every PLAIN_INTERVAL_S seconds and once at the end:
``ringsim run: 5/24 cases done, cycle 12/100, converged 5, failed 0, 34 s elapsed``.
Quiet: nothing.
"""
from __future__ import annotations

import sys
import time

PLAIN_INTERVAL_S = 10.0   # seconds between two plain progress lines


class Progress:
    """A count of finished cases (``total``) with a status text, shown on ``stream``."""

    def __init__(self, total: int, prefix: str, quiet: bool = False, stream=None,
                 interval: float = PLAIN_INTERVAL_S, clock=time.monotonic):
        self.total, self.prefix, self.interval, self.clock = total, prefix, interval, clock
        self.stream = sys.stderr if stream is None else stream
        self.quiet = quiet
        self.n, self.text = 0, ""
        self.start = self.last = clock()
        self.bar = None
        self.plain = not quiet and not _is_terminal(self.stream)
        if not quiet and not self.plain:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=prefix, unit="case", file=self.stream,
                            leave=False, dynamic_ncols=True)

    def update(self, n: int, text: str) -> None:
        """n cases finished so far; text: the rest of the status (cycle, counts)."""
        self.n, self.text = n, text
        if self.bar is not None:
            self.bar.n = n
            self.bar.set_postfix_str(text)
            self.bar.refresh()
        elif self.plain and self.clock() - self.last >= self.interval:
            self._line()

    def close(self) -> None:
        """The bar removed, or the final plain line."""
        if self.bar is not None:
            self.bar.close()
        elif self.plain:
            self._line()

    def _line(self) -> None:
        self.last = self.clock()
        text = f", {self.text}" if self.text else ""
        print(f"{self.prefix}: {self.n}/{self.total} cases done{text}, "
              f"{self.last - self.start:.0f} s elapsed", file=self.stream, flush=True)


def _is_terminal(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):     # a closed or replaced stream
        return False
