"""Keep the cyclic garbage collector's full passes short.

The process holds a large, long-lived object graph (the framework, scikit-learn, the
compiled programs). A full collection walks all of it (tens of milliseconds on the
development machine, seen as the p99 of turn latency); moving it to the permanent
generation leaves the collector the objects turns actually create.
"""

from __future__ import annotations

import gc


def settle(collect: bool = False) -> None:
    """Freeze what is alive now (after collecting garbage first when ``collect``), and let
    the collector run from now on (``dmpl serve`` starts with it off)."""
    if collect:
        gc.collect()
    gc.freeze()
    gc.enable()
