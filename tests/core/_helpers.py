"""Small helpers for core tests: run a program through a conversation."""

from __future__ import annotations

from typing import Any

from dmpl_core import Limits, Session, load_program


def session(program: Any, seed: int = 0, **limits: Any) -> Session:
    return Session(load_program(program), seed=seed, limits=Limits(**limits))


def acts_of(events: list[dict[str, Any]]) -> list[Any]:
    return [e["payload"] for e in events if e["type"] == "act"]


def errors_of(events: list[dict[str, Any]]) -> list[tuple[str, str]]:
    return [(e["code"], e["pointer"]) for e in events if e["type"] == "error"]


def talk(program: Any, *inputs: str, seed: int = 0) -> tuple[Session, list[list[Any]]]:
    """Start, then send each text; returns the session and the acts of every turn."""
    s = session(program, seed)
    turns = [s.start().acts]
    for text in inputs:
        turns.append(s.input(text=text).acts)
    return s, turns
