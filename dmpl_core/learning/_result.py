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
        """Write a PNG of the violations curve (needs the optional matplotlib)."""
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError as exc:
            raise DmplError(
                "plotting the violations needs matplotlib, an optional extra: pip install matplotlib"
            ) from exc
        steps = [v["fluents"] for v in self.violations]
        fractions = [100.0 * v["fraction"] for v in self.violations]
        labels = ["(none)"] + [f"+ {name}" for name in self.pursuit_order]
        fig, ax = plt.subplots(figsize=(max(4.0, 1.2 * len(steps)), 3.5))
        try:
            ax.plot(steps, fractions, marker="o")
            ax.set_xticks(steps, labels, rotation=30, ha="right")
            ax.set_ylabel("violated pairs (%)")
            ax.set_xlabel("fluents pursued")
            ax.set_title(f"Ranking pursuit ({self.pairs} preference pairs)")
            ax.set_ylim(bottom=0)
            fig.tight_layout()
            fig.savefig(path, format="png")
        except OSError as exc:
            raise DmplError(f"cannot write the plot to {path}: {exc}") from exc
        finally:
            plt.close(fig)
