"""The max-margin ranking LP of eq. 4.2, solved with SciPy's HiGHS.

For the chosen fluents F, with potentials u_f at the knots of f::

    minimise   sum_f (TV(u_f) + smoothness * CURV(u_f)) + c * sum_p xi_p
    subject to V(a_p) - V(b_p) >= 1 - xi_p,  xi_p >= 0       for every pair a_p > b_p

CURV is the integral of |lambda''| (the slope changes at the knots, over the knot range scaled
to [0, 1]); TV is the integral of |lambda'| (plus |u_0| when the fluent is sometimes absent,
since absence adds 0). Eq. 4.2 has only CURV: without TV a linear potential could be scaled
up for free until every margin held, so TV plays the part of the SVM norm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog
from scipy.sparse import coo_matrix, vstack

from dmpl_core.errors import DmplError


@dataclass(frozen=True)
class Design:
    """One fluent's part of the LP: knots, pair differences of weights, presence."""

    name: str
    knots: list[float]
    diff: NDArray[np.float64]  # (pairs, knots): weights(preferred) - weights(other)
    always_present: bool


@dataclass(frozen=True)
class Fit:
    """The potentials of one solved LP (unrounded) and its objective value."""

    potentials: dict[str, NDArray[np.float64]]
    objective: float


class _Rows:
    """Sparse constraint rows ``A x <= b`` built one at a time."""

    def __init__(self) -> None:
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.rhs: list[float] = []
        self.n = 0

    def add(self, entries: Sequence[tuple[int, float]], bound: float = 0.0) -> None:
        for col, val in entries:
            self.rows.append(self.n)
            self.cols.append(col)
            self.vals.append(val)
        self.rhs.append(bound)
        self.n += 1


def fit(
    designs: Sequence[Design],
    base_diff: NDArray[np.float64],
    smoothness: float,
    c: float,
) -> Fit:
    """Solve the LP for ``designs`` jointly; ``base_diff`` is a fixed utility difference per pair."""
    n_pairs = len(base_diff)
    offsets: list[int] = []
    col = 0
    for d in designs:
        offsets.append(col)
        col += len(d.knots)
    n_u = col
    xi0 = n_u
    col += n_pairs
    cost: list[float] = [0.0] * n_u + [c] * n_pairs
    bounds: list[tuple[float | None, float | None]] = [(None, None)] * n_u + [(0, None)] * n_pairs

    reg = _Rows()
    for d, off in zip(designs, offsets, strict=True):
        if d.always_present:
            # Only differences matter, so pin the first knot; the potential is shifted later.
            bounds[off] = (0.0, 0.0)
        else:
            col = _abs_of(reg, [(off, 1.0)], col, cost, bounds, 1.0)
        m = len(d.knots)
        for k in range(m - 1):
            col = _abs_of(reg, [(off + k + 1, 1.0), (off + k, -1.0)], col, cost, bounds, 1.0)
        if m >= 3:
            span = d.knots[-1] - d.knots[0]
            # Spacings under 0.1% of the range count as 0.1%, to keep the LP well conditioned.
            h = [max((d.knots[k + 1] - d.knots[k]) / span, 1e-3) for k in range(m - 1)]
            for k in range(1, m - 1):
                # slope_k - slope_{k-1}, slopes over the knot range scaled to [0, 1]
                entries = [
                    (off + k + 1, 1.0 / h[k]),
                    (off + k, -1.0 / h[k] - 1.0 / h[k - 1]),
                    (off + k - 1, 1.0 / h[k - 1]),
                ]
                col = _abs_of(reg, entries, col, cost, bounds, smoothness)

    a_pairs = _pair_block(designs, offsets, n_pairs, xi0, col)
    a_reg = coo_matrix((reg.vals, (reg.rows, reg.cols)), shape=(reg.n, col))
    a_ub = vstack([a_pairs, a_reg]).tocsr()
    b_ub = np.concatenate([-(1.0 - base_diff), np.asarray(reg.rhs)])
    res = linprog(np.asarray(cost), A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
    if res.status != 0 or res.x is None:
        raise DmplError(f"the ranking LP could not be solved: {res.message}")
    x = np.asarray(res.x)
    potentials = {
        d.name: x[off : off + len(d.knots)].copy() for d, off in zip(designs, offsets, strict=True)
    }
    return Fit(potentials, float(res.fun))


def _abs_of(
    reg: _Rows,
    entries: list[tuple[int, float]],
    col: int,
    cost: list[float],
    bounds: list[tuple[float | None, float | None]],
    weight: float,
) -> int:
    """Add t >= |sum entries| with cost ``weight * t``; return the next free column."""
    reg.add([*entries, (col, -1.0)])
    reg.add([*((j, -v) for j, v in entries), (col, -1.0)])
    cost.append(weight)
    bounds.append((0, None))
    return col + 1


def _pair_block(
    designs: Sequence[Design], offsets: Sequence[int], n_pairs: int, xi0: int, width: int
) -> coo_matrix:
    """Rows ``-D u - xi <= -(1 - base)`` for the pairs."""
    blocks = [(-d.diff, off) for d, off in zip(designs, offsets, strict=True)]
    rows: list[NDArray[np.int64]] = []
    cols: list[NDArray[np.int64]] = []
    vals: list[NDArray[np.float64]] = []
    for block, off in blocks:
        r, k = np.nonzero(block)
        rows.append(r)
        cols.append(k + off)
        vals.append(block[r, k])
    rows.append(np.arange(n_pairs))
    cols.append(xi0 + np.arange(n_pairs))
    vals.append(np.full(n_pairs, -1.0))
    return coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(n_pairs, width),
    )


def rounded(fit_: Fit, designs: Sequence[Design]) -> dict[str, NDArray[np.float64]]:
    """Potentials shifted (min 0 where only differences matter) and rounded to ~4 digits."""
    shifted: dict[str, NDArray[np.float64]] = {}
    for d in designs:
        u = fit_.potentials[d.name]
        shifted[d.name] = u - u.min() if d.always_present else u.copy()
    mag = max((float(np.abs(u).max()) for u in shifted.values()), default=0.0)
    decimals = 3 if mag == 0 else max(0, 3 - math.floor(math.log10(mag)))
    out: dict[str, NDArray[np.float64]] = {}
    for name, u in shifted.items():
        r = np.round(u, decimals)
        r[r == 0] = 0.0  # no -0.0 in the rules
        out[name] = r
    return out


def margins(
    potentials: dict[str, NDArray[np.float64]],
    designs: Sequence[Design],
    base_diff: NDArray[np.float64],
) -> NDArray[np.float64]:
    """V(preferred) - V(other) for every pair."""
    total = base_diff.copy()
    for d in designs:
        total += d.diff @ potentials[d.name]
    return total
