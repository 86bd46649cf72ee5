"""The seed's claims beyond the time and energy rankings, and the fleet effect.

Each function returns a :class:`~skyroute.simulation.claims.Claim` like those of
:mod:`skyroute.simulation.claims`: the flagships' shorter-route mechanism, near-optimality,
LOS's similar energy, the exhaustive search's cost, Algorithm 1's convergence, the k claim
(:mod:`skyroute.simulation.checks`), Figure 3(c)'s pair (:mod:`skyroute.simulation.pairs`),
and how often exhaustive beats optimal because of the fleet.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from skyroute.model.plan import Plan
from skyroute.simulation.checks import KOutcome
from skyroute.simulation.claims import (
    SEED_PLANNERS,
    Claim,
    Outcomes,
    _present,
    _unchecked,
    _verdict,
)
from skyroute.simulation.pairs import WindPair, pick_pair
from skyroute.simulation.seed_text import paraphrase

NEAR_OPTIMAL_RATIO = 1.10
"""LOS counts as near-optimal when its mean delivery time is at most this times optimal's."""

SIMILAR_ENERGY = 0.10
"""LOS's energy counts as similar when within this fraction of each seed method's mean."""

LEVEL_H = 1e-9
"""Two delivery times closer than this are level [h]."""


def _mean(o: Outcomes, src: str, names: Sequence[str]) -> tuple[dict[str, float], int]:
    table = {"flown": o.flown_km, "transit": o.transit_h, "compute": o.compute_ms}[src]
    mask = o.common(names) if src != "compute" else np.ones(o.nodes.shape, dtype=bool)
    n = int(mask.sum())
    return {k: float(np.nanmean(table[k][mask])) if n else math.nan for k in names}, n


def claim_flagships_shorter_routes(o: Outcomes) -> Claim:
    """Flagships fly shorter routes than LOS but spend longer in transit at the nodes."""
    key, topic = "time.flagships_shorter_routes", "delivery time"
    text = paraphrase(key).text
    if not {"los", "dijkstra"} <= set(o.flown_km):
        return _unchecked(key, topic, text, "needs los and dijkstra")
    km, n = _mean(o, "flown", ["los", "dijkstra"])
    transit, _ = _mean(o, "transit", ["los", "dijkstra"])
    if n == 0:
        return _unchecked(key, topic, text, "no request delivered by both")
    shorter = km["dijkstra"] < km["los"]
    longer_transit = transit["dijkstra"] > transit["los"]
    return Claim(
        key,
        topic,
        text,
        _verdict(shorter and longer_transit),
        f"flown: dijkstra {km['dijkstra']:.2f} km vs los {km['los']:.2f} km "
        f"({'shorter' if shorter else 'not shorter'}); charging + pad waiting: dijkstra "
        f"{transit['dijkstra']:.3f} h vs los {transit['los']:.3f} h (mean over the {n} "
        "requests both delivered)",
    )


def claim_near_optimal(o: Outcomes) -> Claim:
    """LOS's mean delivery time within :data:`NEAR_OPTIMAL_RATIO` of optimal's."""
    key, topic = "los.near_optimal", "LOS"
    text = paraphrase(key).text
    if not {"los", "optimal"} <= set(o.time_h):
        return _unchecked(key, topic, text, "needs los and optimal")
    means, n = o.means(["los", "optimal"])
    if n == 0 or means["optimal"] <= 0:
        return _unchecked(key, topic, text, "no request delivered by both")
    ratio = means["los"] / means["optimal"]
    return Claim(
        key,
        topic,
        text,
        _verdict(ratio <= NEAR_OPTIMAL_RATIO),
        f"LOS/optimal mean delivery time {ratio:.3f} (los {means['los']:.3f} h, optimal "
        f"{means['optimal']:.3f} h, over the {n} requests both delivered)",
    )


def claim_los_similar_energy(o: Outcomes) -> Claim:
    """LOS's mean energy within :data:`SIMILAR_ENERGY` of every other seed method's."""
    key, topic = "energy.los_similar", "energy"
    text = paraphrase(key).text
    names = _present(o, SEED_PLANNERS)
    if "los" not in names or len(names) < 2:
        return _unchecked(key, topic, text, "needs los and another seed planner")
    means, n = o.means(names, energy=True)
    if n == 0:
        return _unchecked(key, topic, text, "no request delivered by every planner")
    rel = {k: means["los"] / v - 1.0 for k, v in means.items() if k != "los" and v > 0}
    worst = max(rel, key=lambda k: abs(rel[k]))
    return Claim(
        key,
        topic,
        text,
        _verdict(all(abs(r) <= SIMILAR_ENERGY for r in rel.values())),
        f"LOS {means['los']:.1f} % of a battery; largest gap {100 * rel[worst]:+.1f} % "
        f"against {worst} ({means[worst]:.1f} %; mean over the {n} requests all delivered)",
    )


def claim_exhaustive_costly(o: Outcomes) -> Claim:
    """The exhaustive search takes the longest to plan of the seed's methods."""
    key, topic = "cost.exhaustive_slowest_to_compute", "compute time"
    text = paraphrase(key).text
    names = [n for n in _present(o, SEED_PLANNERS) if n in o.compute_ms]
    if "exhaustive" not in names or len(names) < 2:
        return _unchecked(key, topic, text, "needs exhaustive and another seed planner")
    ms, n = _mean(o, "compute", names)
    nxt = min((k for k in ms if k != "exhaustive"), key=lambda k: -ms[k])
    return Claim(
        key,
        topic,
        text,
        _verdict(all(ms["exhaustive"] > v for k, v in ms.items() if k != "exhaustive")),
        f"mean planning time over all {n} requests: exhaustive {ms['exhaustive']:.2f} ms, "
        f"next {nxt} {ms[nxt]:.2f} ms",
    )


def claim_converges(o: Outcomes) -> Claim:
    """Algorithm 1 as printed (``los_literal``) never cycles."""
    key, topic = "los.converges", "LOS"
    text = paraphrase(key).text
    if "los_literal" not in o.reasons:
        return _unchecked(key, topic, text, "needs los_literal")
    reasons = o.reasons["los_literal"]
    cycles = sum(r.startswith("cycle:") for r in reasons)
    failed = sum(bool(r) for r in reasons)
    revisits = sum(
        len(set(route)) < len(route) for route in o.routes.get("los_literal", []) if route
    )
    return Claim(
        key,
        topic,
        text,
        _verdict(cycles == 0),
        f"los_literal: {cycles} of {len(reasons)} walks stopped by the cycle guard, "
        f"{failed} unsuccessful in all, {revisits} delivered walks revisit a node",
    )


def claim_exhaustive_vs_optimal(o: Outcomes) -> Claim:
    """Exhaustive is never faster than optimal on a request (the fleet effect, measured)."""
    key, topic = "beyond.exhaustive_vs_optimal", "beyond the seed"
    text = paraphrase(key).text
    if not {"exhaustive", "optimal"} <= set(o.time_h):
        return _unchecked(key, topic, text, "needs exhaustive and optimal")
    mask = o.common(["exhaustive", "optimal"])
    d = o.time_h["optimal"][mask] - o.time_h["exhaustive"][mask]
    worse = d > LEVEL_H
    means, n = o.means(["exhaustive", "optimal"])
    by = f", by {60 * float(d[worse].mean()):.1f} min on average" if worse.any() else ""
    return Claim(
        key,
        topic,
        text,
        _verdict(not worse.any()),
        f"exhaustive faster than optimal on {int(worse.sum())} of {n} requests{by}; means "
        f"exhaustive {means['exhaustive']:.3f} h, optimal {means['optimal']:.3f} h",
    )


def claim_k(rows: Sequence[KOutcome], literal: bool) -> Claim:
    """Fewer than the largest k leaves requests unsuccessful (the literal or pruned search)."""
    key = "time.k_literal" if literal else "time.k_pruned"
    topic, text = "delivery time", paraphrase(key).text
    mine = sorted((r for r in rows if r.literal == literal), key=lambda r: r.k)
    if len(mine) < 2:
        return _unchecked(key, topic, text, "needs the k-check runs at two k or more")
    top = mine[-1]
    fewer = [r for r in mine[:-1] if r.delivered < top.delivered]
    shown = "; ".join(
        f"k={r.k}: {r.delivered}/{r.requests} delivered, {r.mean_h:.3f} h" for r in mine
    )
    return Claim(key, topic, text, _verdict(bool(fewer)), f"exhaustive alone, {shown}")


def claim_pair(pairs: Sequence[WindPair], capacity_j: float) -> Claim:
    """Of two routes alike but for the wind, the one facing the wind more costs more."""
    key, topic = "wind.pair", "wind"
    text = paraphrase(key).text
    best = pick_pair(pairs)
    if best is None:
        return _unchecked(
            key,
            topic,
            text,
            "no request has two delivered routes of the same length and stops that differ "
            "enough in wind (pairs.py's tolerances)",
        )
    more = sum(p.head_costs_more for p in pairs)
    slower = sum(p.head.delivery_time_s > p.tail.delivery_time_s for p in pairs)
    h, t = best.head, best.tail

    def show(p: Plan) -> str:
        return (
            f"{p.planner} {' '.join(p.route)}: {p.flown_m / 1000:.1f} km, {p.n_stops} stops, "
            f"|wind| {p.mean_abs_relative_wind_deg:.0f} deg, "
            f"{100 * p.energy_j / capacity_j:.0f} % of a battery, {p.delivery_time_s / 3600:.2f} h"
        )

    return Claim(
        key,
        topic,
        text,
        _verdict(2 * more > len(pairs)),
        f"of {len(pairs)} isolated pairs the route facing the wind more uses more energy in "
        f"{more} and takes longer in {slower}; Figure (c), request {h.request.id}: "
        f"{show(h)} against {show(t)}",
    )


__all__ = [
    "claim_converges",
    "claim_exhaustive_costly",
    "claim_exhaustive_vs_optimal",
    "claim_flagships_shorter_routes",
    "claim_k",
    "claim_los_similar_energy",
    "claim_near_optimal",
    "claim_pair",
]
