"""What keeping booked flights apart in the air costs a fleet: the report's deconfliction table.

With ``--deconflict`` every fleet books its plans' flights and every later plan keeps clear of
them (:mod:`skyroute.model.airspace`); the same request stream is also run without, and the two
are compared per planner on the requests both delivered: conflicts left, extra delivery time
and energy, ground delays and pad holds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from skyroute.model.network import Network
from skyroute.model.plan import Plan
from skyroute.simulation.conflicts import fleet_conflicts


@dataclass(frozen=True, slots=True)
class DeconflictionRow:
    """One planner's fleet with and without deconfliction.

    Attributes
    ----------
    planner
        Fleet.
    delivered, delivered_free
        Deliveries with deconfliction, and without.
    conflicts, conflicts_free
        Conflicts of every kind (corridor, station, crossing) with and without.
    extra_time_s, extra_energy_j
        Mean extra delivery time [s] and energy [J] on the requests delivered both ways.
    delayed
        Deliveries that took off later than their release.
    ground_delay_s, hold_s
        Mean ground delay at the source and mean time held on pads, over the deliveries [s].
    """

    planner: str
    delivered: int
    delivered_free: int
    conflicts: int
    conflicts_free: int
    extra_time_s: float
    extra_energy_j: float
    delayed: int
    ground_delay_s: float
    hold_s: float


def deconfliction_rows(
    network: Network,
    deconflicted: Mapping[str, Sequence[Plan]],
    free: Mapping[str, Sequence[Plan]],
    headway_s: float,
) -> list[DeconflictionRow]:
    """The table's rows, one per planner of ``deconflicted``."""
    rows = []
    for name, plans in deconflicted.items():
        other = {p.request.id: p for p in free.get(name, ())}
        done = [p for p in plans if p.delivered]
        both = [(p, other[p.request.id]) for p in done if p.request.id in other]
        both = [(p, q) for p, q in both if q.delivered]
        rows.append(
            DeconflictionRow(
                planner=name,
                delivered=len(done),
                delivered_free=sum(1 for p in other.values() if p.delivered),
                conflicts=len(fleet_conflicts(plans, network, headway_s, planner=name)),
                conflicts_free=len(
                    fleet_conflicts(list(other.values()), network, headway_s, planner=name)
                ),
                extra_time_s=_mean([p.delivery_time_s - q.delivery_time_s for p, q in both]),
                extra_energy_j=_mean([p.energy_j - q.energy_j for p, q in both]),
                delayed=sum(1 for p in done if p.ground_delay_s > 0),
                ground_delay_s=_mean([p.ground_delay_s for p in done]),
                hold_s=_mean([p.hold_s for p in done]),
            )
        )
    return rows


def _mean(values: Sequence[float]) -> float:
    return float(np.mean(values)) if len(values) else math.nan


def deconfliction_section(rows: Sequence[DeconflictionRow], headway_s: float) -> str:
    """The report's Markdown section comparing the fleets with and without deconfliction."""
    lines = [
        "## Deconfliction",
        "",
        f"Every fleet booked its flights and every later plan kept a {headway_s:g} s headway "
        "from them on corridors, stations and crossings: `optimal` by its exact search around "
        "the booked flights, the other planners on their own routes and stops by ground delays "
        "and pad holds (ours, not the seed's). The same requests without deconfliction for "
        "comparison; extra time and energy on the requests delivered both ways.",
        "",
        "| planner | delivered | without | conflicts | without | extra time [s] "
        "| extra energy [Wh] | delayed take-offs | mean ground delay [s] | mean hold [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.planner} | {r.delivered} | {r.delivered_free} | {r.conflicts} "
            f"| {r.conflicts_free} | {r.extra_time_s:.1f} | {r.extra_energy_j / 3600.0:.2f} "
            f"| {r.delayed} | {r.ground_delay_s:.1f} | {r.hold_s:.1f} |"
        )
    return "\n".join(lines) + "\n"
