"""A graph's parse graphs one per transcript, whether or not the log was merged by path."""

from __future__ import annotations

from dmpl_core.synthesis.andor import AndOrGraph


def per_transcript(graph: AndOrGraph) -> list[tuple[str, tuple[object, ...]]]:
    """(transcript id, steps) in the log's order: a log read as a stream keeps one parse
    graph per distinct path, with its transcripts' ids and positions."""
    rows = sorted((m, i, tuple(g.steps)) for at, g in enumerate(graph.graphs)
                  for m, i in zip(g.members or [at], g.ids, strict=True))
    return [(i, steps) for _, i, steps in rows]
