"""The session RNG (§9.1): SplitMix64, whose whole state is one integer (cheap to persist)."""

from __future__ import annotations

_MASK = (1 << 64) - 1


def next_state(state: int) -> tuple[int, int]:
    """Advance the state; return (new state, 64 random bits)."""
    state = (state + 0x9E3779B97F4A7C15) & _MASK
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return state, z ^ (z >> 31)


def below(state: int, n: int) -> tuple[int, int]:
    """A uniform integer in [0, n) by Lemire's multiply-shift; returns (new state, value)."""
    state, bits = next_state(state)
    return state, (bits * n) >> 64


def seed_state(seed: int) -> int:
    return seed & _MASK
