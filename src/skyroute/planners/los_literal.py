"""Algorithm 1 of the seed as printed: the LOS walk without this project's no-revisit rule.

The printed algorithm (Shahzaad et al., "Line-of-Sight Heuristic Composition", Algorithm 1)
moves, whenever the shortest path cannot be flown on the battery, to the neighbour with the
least travel + recharge + wait + straight-line time to go; it keeps no set of visited nodes,
and the text argues that the time-to-go term steers the walk to the destination so that it
converges. :class:`LosLiteralPlanner` is :class:`~skyroute.planners.los.LosPlanner` with any
node allowed again, plus one guard: a walk about to fly, from a stop, a segment it has
already flown from a stop is stopped as unsuccessful with the reason ``cycle: ...``. At
both stops it left on a full battery and chose the same next node, so, pad waits aside, it
would repeat itself forever. Each segment is flown at most once from a stop, so every walk
ends. The experiment counts the walks the guard stopped (the seed's convergence claim).
A destination no path reaches is reported as ``no route`` before the walk starts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from skyroute.planners.los import LosPlanner


@dataclass
class LosLiteralPlanner(LosPlanner):
    """Algorithm 1 as printed (revisits allowed), with the cycle guard."""

    name: str = "los_literal"
    revisits: ClassVar[bool] = True
