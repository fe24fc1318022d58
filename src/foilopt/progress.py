"""A dependency-free progress line for long loops (stderr; quiet when disabled)."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")


def progress(items: Iterable[T], label: str, total: int | None = None, enabled: bool = True) -> Iterator[T]:
    """Yield ``items`` while printing ``label  i/n  rate  elapsed`` to stderr.

    On a terminal the line is redrawn in place; elsewhere (logs, CI) a line is
    printed at most every 10% of the work, so logs stay short.
    """
    items = list(items) if total is None else items
    n = len(items) if total is None else total  # type: ignore[arg-type]
    if not enabled or n == 0:
        yield from items
        return
    tty = sys.stderr.isatty()
    start = time.perf_counter()
    step = max(1, n // 10)
    for i, item in enumerate(items, 1):
        yield item
        if tty or i % step == 0 or i == n:
            dt = time.perf_counter() - start
            line = f"{label}  {i}/{n}  {i / dt if dt > 0 else 0:.1f}/s  {dt:.1f} s"
            sys.stderr.write(("\r" + line) if tty else (line + "\n"))
            sys.stderr.flush()
    if tty:
        sys.stderr.write("\n")
