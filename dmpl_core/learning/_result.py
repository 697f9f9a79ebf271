"""The learned utility: rules, pursuit order, violation curve, warnings."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from dmpl_core.errors import DmplError, Issue

from ._potentials import utility_of_rules


@dataclass
class LearnedUtility:
    """What ranking pursuit learned.

    ``rules`` are ``{"fluent", "points"}`` utility rules (§6.1) in pursuit order;
    ``violations`` has one entry per pursuit step, the first for the empty model
    (the data of the dissertation's figure 5.3b).
    """

    rules: list[dict[str, Any]]
    pursuit_order: list[str]
    violations: list[dict[str, Any]]
    warnings: list[Issue] = field(default_factory=list)
    pairs: int = 0
    settings: dict[str, Any] = field(default_factory=dict)

    def utility(self, situation: Mapping[str, Any]) -> float:
        """The learned utility of ``situation``, as the runtime computes it."""
        return utility_of_rules(self.rules, situation)

    def to_json(self) -> dict[str, Any]:
        return {
            "rules": self.rules,
            "pursuit_order": self.pursuit_order,
            "violations": self.violations,
            "warnings": [dict(w.to_json(), severity=w.severity) for w in self.warnings],
            "pairs": self.pairs,
            "settings": self.settings,
        }

    def plot(self, path: str) -> None:
        """Write a PNG: the violations curve (figure 5.3b) over the learned potentials (5.3a).

        Needs the optional matplotlib.
        """
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError as exc:
            raise DmplError(
                "plotting the violations needs matplotlib, an optional extra: pip install matplotlib"
            ) from exc
        cols = max(1, min(4, len(self.rules)))
        rows = 1 + (len(self.rules) + cols - 1) // cols
        fig = plt.figure(figsize=(max(6.0, 2.6 * cols), 3.2 + 2.2 * (rows - 1)))
        try:
            grid = fig.add_gridspec(rows, cols, height_ratios=[1.4] + [1.0] * (rows - 1))
            self._plot_violations(fig.add_subplot(grid[0, :]))
            for i, rule in enumerate(self.rules):
                ax = fig.add_subplot(grid[1 + i // cols, i % cols])
                xs, us = zip(*rule["points"], strict=True)
                ax.plot(xs, us, marker=".")
                ax.set_title(rule["fluent"], fontsize=9)
                ax.tick_params(labelsize=7)
            fig.tight_layout()
            fig.savefig(path, format="png")
        except OSError as exc:
            raise DmplError(f"cannot write the plot to {path}: {exc}") from exc
        finally:
            plt.close(fig)

    def _plot_violations(self, ax: Any) -> None:
        steps = [v["fluents"] for v in self.violations]
        ax.plot(steps, [100.0 * v["fraction"] for v in self.violations], marker="o")
        labels = ["(none)"] + [f"+ {name}" for name in self.pursuit_order]
        ax.set_xticks(steps, labels, rotation=20, ha="right", fontsize=8)
        ax.set_ylabel("violated pairs (%)")
        ax.set_title(f"Ranking pursuit ({self.pairs} preference pairs)")
        ax.set_ylim(bottom=0)
