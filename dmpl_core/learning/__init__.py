"""Learned utility from preferences (semantics §6.4): ranking pursuit over piecewise-linear potentials."""

from ._potentials import utility_of_rules
from ._pursuit import learn_utility
from ._result import LearnedUtility
from ._trajectories import preferences_from_trajectories, trajectory_pairs

__all__ = [
    "LearnedUtility",
    "learn_utility",
    "preferences_from_trajectories",
    "trajectory_pairs",
    "utility_of_rules",
]
