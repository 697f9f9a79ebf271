"""Names the validator knows: statement keys (§3.1), built-in operators (§2.6) and symbols (§2.7)."""

from __future__ import annotations

from dmpl_core.operators import BUILTIN_NAMES, READ_ONLY_SYMBOLS

EFFECTS: frozenset[str] = frozenset(
    ["@act", "@set", "@def", "@run", "@use", "@pop", "@hop", "@do", "@fork"]
)
EFFECT_ORDER: tuple[str, ...] = ("@act", "@set", "@def", "@run", "@use", "@pop", "@hop", "@do", "@fork")
FLAGS: frozenset[str] = frozenset(["if", "await", "once"])
META: frozenset[str] = frozenset(["id", "note"])
# modifier -> the effects it belongs to
MODIFIERS: dict[str, tuple[str, ...]] = {
    "val": ("@set", "@def"),
    "args": ("@run",),
    "import": ("@use",),
    "scheme": ("@fork",),
}
# effect -> the modifier it cannot do without
REQUIRED_MODIFIER: dict[str, str] = {"@set": "val", "@def": "val"}
STATEMENT_KEYS: frozenset[str] = EFFECTS | FLAGS | META | frozenset(MODIFIERS)

DOCUMENT_KEYS: tuple[str, ...] = (
    "dmpl", "name", "description", "fluents", "utility", "preferences", "intents", "nlu",
    "components", "main",
)
NLU_KEYS: tuple[str, ...] = ("threshold", "embedding", "char_weight", "nearest_weight")
DMPL_VERSION = "1.0"

SCHEME_KEYS: tuple[str, ...] = ("greedy", "depth", "mcts", "random")
SCHEME_OPTIONS: tuple[str, ...] = ("model", "idle")  # §10.1: beside depth (idle: and mcts)
MCTS_KEYS: tuple[str, ...] = ("iterations", "depth", "time_ms", "exploration")

BUILTIN_OPERATORS: frozenset[str] = BUILTIN_NAMES
BUILTIN_SYMBOLS: frozenset[str] = READ_ONLY_SYMBOLS
# plain strings that never need a binding in expression position
PREDEFINED: frozenset[str] = BUILTIN_OPERATORS | BUILTIN_SYMBOLS

MAX_LEVEL = 100
MAX_DOCUMENT_CHARS = 20 * 1024 * 1024
MAX_ISSUES = 500


def is_literal(s: str) -> bool:
    """A backticked string literal (§2.2)."""
    return len(s) >= 2 and s[0] == "`" and s[-1] == "`"


def esc(key: str) -> str:
    """Escape one JSON Pointer reference token (RFC 6901)."""
    if "~" in key or "/" in key:
        return key.replace("~", "~0").replace("/", "~1")
    return key
