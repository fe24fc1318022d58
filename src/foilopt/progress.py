"""Progress bars for long work (tqdm on stderr): rate, ETA, failures; quiet when disabled.

On a terminal the bar redraws in place; in a log (not a terminal) it writes a line at most
every few seconds, so logs stay short.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import Any

from tqdm import tqdm


def bar(
    iterable: Iterable | None = None,
    *,
    total: int | None = None,
    desc: str = "",
    enabled: bool = True,
    unit: str | None = None,
) -> Any:
    """A tqdm progress bar (``update(n)``, ``set_postfix(failed=...)``, ``close()``); ``unit``
    counts points by default where there is no iterable."""
    tty = sys.stderr.isatty()
    return tqdm(
        iterable, total=total, desc=desc, disable=not enabled, file=sys.stderr, mininterval=0.2 if tty else 5.0,
        dynamic_ncols=True, unit=unit or ("pt" if iterable is None else "it"), leave=True,
    )  # fmt: skip
