"""Utility of a situation (§6.1), outside a running session."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .machine import Machine
from .program import Program


def utility_of(program: Program, variables: Mapping[str, Any]) -> float | None:
    """The program's utility of ``variables``; None when the program has no utility rules.

    Raises ``DmplRuntimeError`` (with the failing rule's pointer) when a rule fails.
    """
    if not program.has_utility:
        return None
    m = Machine(program)
    m.vars = dict(variables)
    m.env = m.vars
    return m.utility()
