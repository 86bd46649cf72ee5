"""The regime an experiment runs in: what one battery covers and where the time goes.

The seed credits LOS's speed to skipping nodes when no recharge is needed; whether that can
happen at all depends on how far one battery carries the drone compared with the segments
of the (scaled) network. This module measures it from a run: nodes flown through without
stopping, the share of segments one full battery can fly per payload, the requests no
planner can serve and why, and the split of delivery time into flight, charging and
waiting for a pad.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse.csgraph import breadth_first_order

from skyroute.model.drones import DroneSpec
from skyroute.model.evaluate import Context
from skyroute.model.network import Network
from skyroute.model.plan import Plan
from skyroute.model.wind import Wind
from skyroute.planners.base import flyable

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class FlownThrough:
    """Nodes passed without stopping by one planner's delivered plans.

    Attributes
    ----------
    planner
        Planner name.
    delivered
        Delivered plans.
    total
        Intermediate nodes flown through, summed over the delivered plans.
    plans_with_any
        Delivered plans that fly through at least one node.
    """

    planner: str
    delivered: int
    total: int
    plans_with_any: int

    @property
    def per_plan(self) -> float:
        """Mean flown-through nodes per delivered plan."""
        return self.total / self.delivered if self.delivered else math.nan


def flown_through(plans: Mapping[str, Sequence[Plan]]) -> list[FlownThrough]:
    """Flown-through nodes per planner (:attr:`~skyroute.model.plan.Plan.flown_through`)."""
    out = []
    for name, ps in plans.items():
        ok = [p for p in ps if p.delivered]
        counts = [p.flown_through for p in ok]
        out.append(FlownThrough(name, len(ok), sum(counts), sum(c > 0 for c in counts)))
    return out


def flyable_share(
    network: Network, drone: DroneSpec, winds: Sequence[Wind], payloads_kg: Sequence[float]
) -> dict[float, float]:
    """Share of segments one full battery flies from take-off to landing, per payload.

    Averaged over the given winds (each at time 0). A segment counts when its energy with one
    take-off and one landing fits in the usable battery (above the reserve).
    """
    out = {}
    for payload in payloads_kg:
        shares = [
            float(flyable(Context(network, drone, w), payload, 0.0).mean())
            if network.n_segments
            else math.nan
            for w in winds
        ]
        out[float(payload)] = float(np.mean(shares))
    return out


def cut_off(
    network: Network,
    drone: DroneSpec,
    wind: Wind,
    payload_kg: float,
    source: int,
    destination: int,
) -> bool:
    """True if no chain of segments, each flyable on one full battery, links the two."""
    mask = flyable(Context(network, drone, wind), payload_kg, 0.0)
    weights = np.where(mask, 1.0, np.inf)  # non-flyable segments are left out
    reach = breadth_first_order(
        network.matrix(weights), source, directed=True, return_predecessors=False
    )
    return destination not in {int(v) for v in reach}


def unservable(
    plans: Mapping[str, Sequence[Plan]],
    network: Network,
    drone: DroneSpec,
    wind_of: Mapping[str, Wind],
) -> dict[str, int]:
    """Requests no planner delivered, counted by why.

    ``"cut off at P kg"``: no chain of segments flyable on one battery links source and
    destination with that payload; otherwise the reason category of the last planner's plan.
    """
    names = list(plans)
    if not names:
        return {}
    counts: dict[str, int] = {}
    for i, p in enumerate(plans[names[0]]):
        if any(plans[n][i].delivered for n in names):
            continue
        req = p.request
        src, dst = network.index(req.source), network.index(req.destination)
        if cut_off(network, drone, wind_of[req.id], req.payload_kg, src, dst):
            key = f"cut off at {req.payload_kg:g} kg (no chain of one-battery segments)"
        else:
            last = plans[names[-1]][i]
            key = f"{last.reason.split(':')[0]} ({names[-1]})"
        counts[key] = counts.get(key, 0) + 1
    return dict(sorted(counts.items()))


@dataclass(frozen=True, slots=True)
class TimeSplit:
    """Mean flight, charging and pad-waiting time per delivery [h], on common requests."""

    planner: str
    flight_h: float
    charge_h: float
    wait_h: float
    n: int


def time_split(plans: Mapping[str, Sequence[Plan]]) -> list[TimeSplit]:
    """Flight / charge / wait split per planner over the requests every planner delivered."""
    names = list(plans)
    if not names:
        return []
    rows = len(plans[names[0]])
    common = [i for i in range(rows) if all(plans[n][i].delivered for n in names)]
    out = []
    for n in names:
        sel = [plans[n][i] for i in common]

        def mean(values: list[float]) -> float:
            return float(np.mean(values)) / 3600.0 if values else math.nan

        out.append(
            TimeSplit(
                n,
                mean([p.flight_s for p in sel]),
                mean([p.charge_s for p in sel]),
                mean([p.wait_s for p in sel]),
                len(common),
            )
        )
    return out


def strand_rate(plans: Mapping[str, Sequence[Plan]], planner: str) -> tuple[int, int, int]:
    """(requests, unsuccessful, unsuccessful that another planner delivered) of a planner."""
    ps = plans[planner]
    others = [n for n in plans if n != planner]
    failed = [i for i, p in enumerate(ps) if not p.delivered]
    stranded = sum(any(plans[n][i].delivered for n in others) for i in failed)
    return len(ps), len(failed), stranded


RECHARGING_BATTERIES = 1.9
"""Batteries a trip must need to count as a recharging trip: the seed's Figure 3(c) paths
use 190 % and 273.5 % of one battery (paraphrased from its wind paragraph)."""

RECHARGING_PAIR_SHARE = 0.10
"""Share of station pairs that must need more than :data:`RECHARGING_BATTERIES` batteries."""

SEED_FIRST_GROUPS_KM = 30.0
"""End of the seed's first two 15 km distance groups: it kept only those two, so its trips
also ran longer than this [km]."""


def pair_demand(
    network: Network, drone: DroneSpec, wind: Wind, payloads_kg: Sequence[float]
) -> tuple[FloatArray, FloatArray]:
    """Length [m] and batteries needed (mean over payloads) of every station pair's shortest path.

    Over ordered pairs of distinct stations with pads that a path links, the shortest path by
    length flown without a stop (one take-off, one landing), energy in units of the battery
    capacity (the reserve is not counted). The network is taken at its own distance scale.
    """
    from scipy.sparse import csr_array
    from scipy.sparse.csgraph import dijkstra

    targets = np.flatnonzero(network.pads > 0)
    dist, pred = dijkstra(
        network.matrix(network.length_m),
        directed=True,
        indices=targets,
        return_predecessors=True,
    )
    rows: list[int] = []
    cols: list[int] = []
    lengths: list[float] = []
    for i, s in enumerate(targets):
        for d in targets:
            if d == s or not math.isfinite(dist[i, d]):
                continue
            v = int(d)
            while v != s:
                u = int(pred[i, v])
                rows.append(len(lengths))
                cols.append(network.segment_index(u, v))
                v = u
            lengths.append(float(dist[i, d]))
    incidence = csr_array(
        (np.ones(len(rows)), (np.array(rows), np.array(cols))),
        shape=(len(lengths), network.n_segments),
    )
    ctx = Context(network, drone, wind)
    need = np.zeros(len(lengths))
    for payload in payloads_kg:
        e = ctx.prices(float(payload), 0.0).energy_j
        need += (
            incidence @ np.where(np.isfinite(e), e, np.inf) + drone.takeoff_j + drone.landing_j
        ) / drone.capacity_j
    return np.array(lengths), need / max(1, len(payloads_kg))


@dataclass(frozen=True, slots=True)
class ScaleDemand:
    """What trips need at one distance scale (over station pairs' shortest paths).

    Attributes
    ----------
    scale
        Distance scale.
    above_share
        Share of pairs needing more than :data:`RECHARGING_BATTERIES` batteries.
    farthest_km
        Longest shortest path [km].
    first_groups_share
        Share of pairs whose shortest path is at most :data:`SEED_FIRST_GROUPS_KM` long.
    """

    scale: float
    above_share: float
    farthest_km: float
    first_groups_share: float


def scale_demand(
    network: Network, drone: DroneSpec, wind: Wind, payloads_kg: Sequence[float], scale: float
) -> ScaleDemand:
    """:class:`ScaleDemand` of ``network`` (at its file's scale) multiplied by ``scale``."""
    lengths, need = pair_demand(network.scaled(scale), drone, wind, payloads_kg)
    km = lengths / 1000.0
    return ScaleDemand(
        scale,
        float((need > RECHARGING_BATTERIES).mean()) if need.size else math.nan,
        float(km.max()) if km.size else math.nan,
        float((km <= SEED_FIRST_GROUPS_KM).mean()) if km.size else math.nan,
    )


def recharging_scale(
    network: Network,
    drone: DroneSpec,
    wind: Wind,
    payloads_kg: Sequence[float],
    max_scale: int = 200,
) -> float:
    """The recharging regime's criterion: the smallest whole scale whose trips look like the seed's.

    The smallest whole distance scale at which (1) more than :data:`RECHARGING_PAIR_SHARE`
    of the station pairs need more than :data:`RECHARGING_BATTERIES` batteries on their
    shortest path by length (the seed's Figure 3(c) shows paths of 190 % and 273.5 % of a
    battery), (2) some pair's shortest path is longer than :data:`SEED_FIRST_GROUPS_KM`
    (the seed kept the first two of its 15 km groups, so longer trips existed) and (3) at
    least half of the pairs still fall in those first two groups (our reading of why the
    seed analysed only them). On the embedded Sydney CBD network, in the preset's wind and
    with the M200 V2's payloads, this gives 25.

    Parameters
    ----------
    network
        Network at its file's scale (``distance_scale`` is ignored).
    drone
        Drone flown (capacity, take-off and landing costs, energy model).
    wind
        Wind the trips are priced in (at time 0).
    payloads_kg
        Payload levels; the batteries needed are averaged over them.
    max_scale
        Largest scale tried.

    Raises
    ------
    ValidationError
        If no scale up to ``max_scale`` meets the criterion.
    """
    from skyroute.errors import ValidationError

    base = network.scaled(1.0)
    for scale in range(1, max_scale + 1):
        d = scale_demand(base, drone, wind, payloads_kg, float(scale))
        if (
            d.above_share > RECHARGING_PAIR_SHARE
            and d.farthest_km > SEED_FIRST_GROUPS_KM
            and d.first_groups_share >= 0.5
        ):
            return float(scale)
    raise ValidationError(
        f"network: no distance scale up to {max_scale} makes more than "
        f"{100 * RECHARGING_PAIR_SHARE:g} % of trips need {RECHARGING_BATTERIES:g} batteries"
    )
