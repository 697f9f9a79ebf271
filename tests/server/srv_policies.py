"""Small self-made policy documents for the server tests."""

from typing import Any

# Asks, echoes each input, asks again: two acts per input.
ECHO: dict[str, Any] = {
    "dmpl": "1.0",
    "name": "echo",
    "main": {"@do": [
        {"@act": "`say something`"},
        {"await": ["input"], "@act": ["+", "`you said: `", ["get", "`text`", "_input"]]},
    ]},
}

# Ends the session (result "done") on "bye"; otherwise says "again".
ENDER: dict[str, Any] = {
    "dmpl": "1.0",
    "name": "ender",
    "main": {"@do": [
        {"@act": "`hi`"},
        {"await": ["input"], "@fork": [
            {"if": ["input", "`bye`"], "@pop": "`done`"},
            {"@act": "`again`"},
        ]},
    ]},
}


def slow(steps: int = 8, n: int = 20000) -> dict[str, Any]:
    """Each input runs ``steps`` heavy statements between two acts (tens of ms each)."""
    work = [{"@set": "`x`", "val": ["foldl", "+", 0, ["range", 0, n]]} for _ in range(steps)]
    return {
        "dmpl": "1.0",
        "name": "slow",
        "main": {"@do": [
            {"@act": "`ready`"},
            {"await": ["input"], "@do": [{"@act": "`working`"}, *work, {"@act": "`done`"}]},
        ]},
    }


# A runtime error (division by zero) on every input; the session stays usable.
FAULTY: dict[str, Any] = {
    "dmpl": "1.0",
    "name": "faulty",
    "main": {"@do": [
        {"@act": "`ok`"},
        {"await": ["input"], "@set": "`x`", "val": ["/", 1, 0]},
    ]},
}


# A planning fork (depth 1): every turn explains its plan; "help" preempts the recorded
# branch (a replan); the first input reads `later` before it is set (a warning).
PLANNER: dict[str, Any] = {
    "dmpl": "1.0",
    "name": "planner",
    "main": {"scheme": {"depth": 1}, "@fork": [
        {"note": "ask", "@do": [
            {"@act": "`hi`"},
            {"await": ["input"], "@act": "later"},
            {"@set": "`later`", "val": 1},
        ]},
        {"note": "help", "if": ["input", "`help`"], "@act": "`help!`"},
    ]},
}
