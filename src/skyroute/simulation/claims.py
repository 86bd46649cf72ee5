"""The seed's claims, each checked on the requests every compared planner delivered.

Shahzaad et al. (IEEE Internet Computing; arXiv 2304.14622) state what their experiment
shows about delivery time, energy and wind. Each claim here is one small function that reads
per-request outcomes (:class:`Outcomes`, built from plans by :func:`outcomes_from_plans`) and
returns a :class:`Claim` with a verdict and the numbers behind it. The comparisons use only
the requests every planner named in the claim delivered, so a planner that fails on the hard
requests is not flattered by a mean over the easy ones. The verdict rules are the pure
functions :func:`fastest_of`, :func:`below_each`, :func:`low_counts_only` and
:func:`wind_extremes`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from skyroute.model.plan import Plan
from skyroute.simulation.seed_text import paraphrase

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

FLAGSHIPS = ("dijkstra", "floyd_warshall", "bellman_ford")
SEED_PLANNERS = ("los", *FLAGSHIPS, "energy_bellman_ford", "exhaustive")
"""The planners of the seed's experiment (``optimal`` and ``los_recharge_aware`` are not)."""

MIN_BIN_REQUESTS = 10
"""Fewest common requests an intermediate-node bin needs to count in a per-bin claim."""

WIND_GROUPS_DEG = ((0.0, 45.0), (45.0, 90.0), (90.0, 135.0), (135.0, 180.0))
"""Bins of the absolute mean relative wind [deg] of the wind claim: 0 tailwind ... 180 headwind."""

Verdict = Literal["confirmed", "contradicted", "not checked"]


@dataclass(frozen=True, slots=True)
class Claim:
    """One claim and what a run measured.

    Attributes
    ----------
    key
        Short stable identifier (``"time.exhaustive_fastest"``, ...).
    topic
        ``"delivery time"``, ``"energy"``, ``"wind"`` or ``"beyond the seed"``.
    text
        The claim paraphrased (:mod:`skyroute.simulation.seed_text`), not quoted.
    verdict
        ``"confirmed"``, ``"contradicted"``, or ``"not checked"`` (a planner is missing or
        no request qualifies).
    evidence
        The numbers behind the verdict.
    """

    key: str
    topic: str
    text: str
    verdict: Verdict
    evidence: str

    @property
    def where(self) -> str:
        """Where the seed makes the claim (section, paragraph, figure)."""
        return paraphrase(self.key).where


@dataclass(frozen=True, slots=True)
class Outcomes:
    """Per-request outcomes of several planners, aligned by request.

    Attributes
    ----------
    time_h
        Planner -> delivery time per request [h], NaN where not delivered.
    energy_pct
        Planner -> energy per request [% of one battery], NaN where not delivered.
    nodes
        Intermediate stations on each request's shortest path by length (-1: no path).
    routes
        Planner -> route per request (station ids; empty when not delivered).
    flown_km, transit_h
        Planner -> flown distance [km] and charging plus pad waiting [h] per request, NaN
        where not delivered (empty when not given).
    compute_ms
        Planner -> planning time per request [ms] (empty when not given).
    reasons
        Planner -> reason per request ("" when delivered; empty when not given).
    """

    time_h: Mapping[str, FloatArray]
    energy_pct: Mapping[str, FloatArray]
    nodes: IntArray
    routes: Mapping[str, Sequence[tuple[str, ...]]]
    flown_km: Mapping[str, FloatArray] = field(default_factory=dict)
    transit_h: Mapping[str, FloatArray] = field(default_factory=dict)
    compute_ms: Mapping[str, FloatArray] = field(default_factory=dict)
    reasons: Mapping[str, Sequence[str]] = field(default_factory=dict)

    @property
    def planners(self) -> list[str]:
        """Planner names, in the order given."""
        return list(self.time_h)

    def common(self, names: Sequence[str]) -> BoolArray:
        """Mask of the requests every named planner delivered."""
        mask = np.ones(self.nodes.shape, dtype=bool)
        for n in names:
            mask &= np.isfinite(self.time_h[n])
        return mask

    def means(self, names: Sequence[str], energy: bool = False) -> tuple[dict[str, float], int]:
        """Mean time [h] (or energy [%]) per planner over their common requests, and n."""
        mask = self.common(names)
        src = self.energy_pct if energy else self.time_h
        n = int(mask.sum())
        return {k: float(src[k][mask].mean()) if n else math.nan for k in names}, n


def outcomes_from_plans(
    plans: Mapping[str, Sequence[Plan]], nodes: Mapping[str, int], capacity_j: float
) -> Outcomes:
    """Outcomes of plans given in the same request order for every planner.

    Parameters
    ----------
    plans
        Planner -> plans, one per request, in one request order shared by every planner.
    nodes
        Request id -> intermediate nodes on its shortest path by length.
    capacity_j
        Battery capacity [J] (energy is reported in % of it).
    """
    first = next(iter(plans.values()), [])
    time_h: dict[str, FloatArray] = {}
    energy_pct: dict[str, FloatArray] = {}
    routes: dict[str, list[tuple[str, ...]]] = {}
    flown: dict[str, FloatArray] = {}
    transit: dict[str, FloatArray] = {}
    compute: dict[str, FloatArray] = {}
    reasons: dict[str, list[str]] = {}
    for name, ps in plans.items():
        if [p.request.id for p in ps] != [p.request.id for p in first]:
            raise ValueError(f"plans of {name} are not in the request order of the others")
        time_h[name] = np.array(
            [p.delivery_time_s / 3600.0 if p.delivered else math.nan for p in ps], dtype=float
        )
        energy_pct[name] = np.array(
            [100.0 * p.energy_j / capacity_j if p.delivered else math.nan for p in ps],
            dtype=float,
        )
        routes[name] = [p.route if p.delivered else () for p in ps]
        flown[name] = np.array([p.flown_m / 1000.0 if p.delivered else math.nan for p in ps])
        transit[name] = np.array(
            [(p.charge_s + p.wait_s) / 3600.0 if p.delivered else math.nan for p in ps]
        )
        compute[name] = np.array([p.compute_ms for p in ps], dtype=float)
        reasons[name] = ["" if p.delivered else p.reason for p in ps]
    hops = np.array([nodes[p.request.id] for p in first], dtype=np.int64)
    return Outcomes(time_h, energy_pct, hops, routes, flown, transit, compute, reasons)


# --- verdict rules (pure) ---------------------------------------------------------------


def fastest_of(means: Mapping[str, float], who: str) -> bool:
    """True if ``who`` has the least value of all (ties with another count as least)."""
    others = [v for k, v in means.items() if k != who]
    return bool(others) and all(means[who] <= v for v in others)


def below_each(means: Mapping[str, float], who: str) -> bool:
    """True if ``who``'s value is strictly below every other's."""
    others = [v for k, v in means.items() if k != who]
    return bool(others) and all(means[who] < v for v in others)


def low_counts_only(bins: Sequence[tuple[int, float, float]]) -> bool:
    """True if A beats B in the low bins only and loses in the high ones.

    ``bins`` are (intermediate nodes, mean of A, mean of B). Bins where A and B are level
    (within 1e-9 relative) support neither side and are set aside. The claim holds when,
    in increasing node count, some split leaves A below B in every remaining bin before it
    and above B in every one from it on, with at least one bin on each side.
    """
    wins = [a < b for _, a, b in sorted(bins) if abs(a - b) > 1e-9 * max(abs(a), abs(b), 1e-300)]
    return any(all(wins[:s]) and not any(wins[s:]) for s in range(1, len(wins)))


def wind_extremes(group_means: Sequence[float]) -> bool:
    """True if energy is least with the wind or against it and most in a crosswind.

    ``group_means`` are the mean energies per :data:`WIND_GROUPS_DEG` bin (tail, quartering
    tail, quartering head, head); the least must be the first or the last, the most one of
    the two middle bins. NaN bins (no plan) make the claim unchecked, so they return False.
    """
    values = list(group_means)
    if len(values) != len(WIND_GROUPS_DEG) or not all(math.isfinite(v) for v in values):
        return False
    return int(np.argmin(values)) in (0, 3) and int(np.argmax(values)) in (1, 2)


# --- the claims ---------------------------------------------------------------------------


def _present(o: Outcomes, names: Sequence[str]) -> list[str]:
    return [n for n in names if n in o.time_h]


def _verdict(ok: bool) -> Verdict:
    return "confirmed" if ok else "contradicted"


def _unchecked(key: str, topic: str, text: str, why: str) -> Claim:
    return Claim(key, topic, text, "not checked", why)


def _listing(means: Mapping[str, float], unit: str) -> str:
    return ", ".join(f"{k} {v:.3f} {unit}" for k, v in sorted(means.items(), key=lambda kv: kv[1]))


def claim_exhaustive_fastest(o: Outcomes) -> Claim:
    """Delivery time: the exhaustive top-k search is the fastest of the seed's planners."""
    key, topic = "time.exhaustive_fastest", "delivery time"
    text = paraphrase(key).text
    names = _present(o, SEED_PLANNERS)
    if "exhaustive" not in names or len(names) < 2:
        return _unchecked(key, topic, text, "needs exhaustive and another seed planner")
    means, n = o.means(names)
    if n == 0:
        return _unchecked(key, topic, text, "no request delivered by every planner")
    tied = [k for k, v in means.items() if k != "exhaustive" and v == means["exhaustive"]]
    tie = f"; tied with {', '.join(tied)}" if tied else ""
    return Claim(
        key,
        topic,
        text,
        _verdict(fastest_of(means, "exhaustive")),
        f"{_listing(means, 'h')} (mean over the {n} requests all delivered){tie}",
    )


def claim_los_faster_than_others(o: Outcomes) -> Claim:
    """Delivery time: LOS is faster than the flagships and energy-weighted Bellman-Ford."""
    key, topic = "time.los_faster", "delivery time"
    text = paraphrase(key).text
    names = _present(o, ("los", *FLAGSHIPS, "energy_bellman_ford"))
    if "los" not in names or len(names) < 2:
        return _unchecked(key, topic, text, "needs los and another of the seed's methods")
    means, n = o.means(names)
    if n == 0:
        return _unchecked(key, topic, text, "no request delivered by every planner")
    return Claim(
        key,
        topic,
        text,
        _verdict(below_each(means, "los")),
        f"{_listing(means, 'h')} (mean over the {n} requests all delivered)",
    )


def claim_flagships_identical(o: Outcomes) -> Claim:
    """Delivery time: Dijkstra, Floyd-Warshall and Bellman-Ford give the same answers."""
    key, topic = "time.flagships_identical", "delivery time"
    text = paraphrase(key).text
    names = _present(o, FLAGSHIPS)
    if len(names) < 2:
        return _unchecked(key, topic, text, "needs at least two of the flagships")
    ref = names[0]
    differ = 0
    total = len(o.nodes)
    for i in range(total):
        a = o.time_h[ref][i]
        for other in names[1:]:
            b = o.time_h[other][i]
            same_t = (math.isnan(a) and math.isnan(b)) or a == b
            if not same_t or o.routes[ref][i] != o.routes[other][i]:
                differ += 1
                break
    evidence = (
        f"same routes and delivery times on all {total} requests"
        if differ == 0
        else f"routes or times differ on {differ} of {total} requests"
    )
    return Claim(key, topic, text, _verdict(differ == 0), evidence)


def node_bins(
    o: Outcomes, a: str, b: str, energy: bool = False
) -> list[tuple[int, float, float, int]]:
    """Per intermediate-node count: (count, mean of a, mean of b, n) on their common requests."""
    mask = o.common([a, b]) & (o.nodes >= 0)
    src = o.energy_pct if energy else o.time_h
    out = []
    for k in sorted({int(v) for v in o.nodes[mask]}):
        sel = mask & (o.nodes == k)
        out.append((k, float(src[a][sel].mean()), float(src[b][sel].mean()), int(sel.sum())))
    return out


def claim_energy_bf_low_counts(o: Outcomes) -> Claim:
    """Delivery time: energy-BF beats the flagships at low intermediate-node counts only."""
    key, topic = "time.energy_bf_low_counts", "delivery time"
    text = paraphrase(key).text
    if not {"energy_bellman_ford", "dijkstra"} <= set(o.time_h):
        return _unchecked(key, topic, text, "needs energy_bellman_ford and dijkstra")
    rows = node_bins(o, "energy_bellman_ford", "dijkstra")
    used = [(k, a, b) for k, a, b, n in rows if n >= MIN_BIN_REQUESTS]
    shown = "; ".join(
        f"{k} nodes: {a:.3f} vs {b:.3f} h (n={n}{'' if n >= MIN_BIN_REQUESTS else ', too few'})"
        for k, a, b, n in rows
    )
    if len(used) < 2:
        return _unchecked(
            key, topic, text, f"fewer than two bins with {MIN_BIN_REQUESTS} requests: {shown}"
        )
    return Claim(
        key,
        topic,
        text,
        _verdict(low_counts_only(used)),
        f"energy-BF vs Dijkstra per bin ({MIN_BIN_REQUESTS}+ common requests count): {shown}",
    )


def _energy_pair(o: Outcomes, key: str, low: str, high: str) -> Claim:
    topic, text = "energy", paraphrase(key).text
    if not {low, high} <= set(o.time_h):
        return _unchecked(key, topic, text, f"needs {low} and {high}")
    means, n = o.means([low, high], energy=True)
    if n == 0:
        return _unchecked(key, topic, text, "no request delivered by both")
    rel = 100.0 * (means[low] - means[high]) / means[high] if means[high] else math.nan
    return Claim(
        key,
        topic,
        text,
        _verdict(means[low] < means[high]),
        f"{low} {means[low]:.1f} % vs {high} {means[high]:.1f} % of a battery ({low} "
        f"{rel:+.1f} % relative to {high}; mean over the {n} requests both delivered)",
    )


def claim_flagships_below_los(o: Outcomes) -> Claim:
    """Energy: the flagships use slightly less energy than LOS."""
    return _energy_pair(
        o,
        "energy.flagships_below_los",
        "dijkstra",
        "los",
    )


def claim_energy_bf_below_flagships(o: Outcomes) -> Claim:
    """Energy: energy-weighted Bellman-Ford uses less energy than the flagships."""
    return _energy_pair(
        o,
        "energy.energy_bf_below_flagships",
        "energy_bellman_ford",
        "dijkstra",
    )


def claim_exhaustive_lowest_energy(o: Outcomes) -> Claim:
    """Energy: the exhaustive search uses the least energy of the seed's planners."""
    key, topic = "energy.exhaustive_lowest", "energy"
    text = paraphrase(key).text
    names = _present(o, SEED_PLANNERS)
    if "exhaustive" not in names or len(names) < 2:
        return _unchecked(key, topic, text, "needs exhaustive and another seed planner")
    means, n = o.means(names, energy=True)
    if n == 0:
        return _unchecked(key, topic, text, "no request delivered by every planner")
    return Claim(
        key,
        topic,
        text,
        _verdict(fastest_of(means, "exhaustive")),
        f"{_listing(means, '%')} of a battery (mean over the {n} requests all delivered)",
    )


@dataclass(frozen=True, slots=True)
class WindSample:
    """Delivered plans' mean absolute relative wind [deg] and energy per flown km [% / km].

    The wind of a plan is :attr:`~skyroute.model.plan.Plan.mean_abs_relative_wind_deg`
    (0 tailwind, 90 crosswind, 180 headwind on every leg); the circular mean would not do,
    since under one wind it is the same for every route between two stations.
    """

    abs_relative_wind_deg: FloatArray
    energy_pct_per_km: FloatArray


def wind_sample(plans: Mapping[str, Sequence[Plan]], capacity_j: float) -> WindSample:
    """Every delivered plan that flies, over all planners."""
    alpha, per_km = [], []
    for ps in plans.values():
        for p in ps:
            a = p.mean_abs_relative_wind_deg if p.delivered else math.nan
            if math.isfinite(a) and p.flown_m > 0:
                alpha.append(a)
                per_km.append(100.0 * p.energy_j / capacity_j / (p.flown_m / 1000.0))
    return WindSample(np.array(alpha, dtype=float), np.array(per_km, dtype=float))


def wind_group_means(sample: WindSample) -> list[tuple[float, int]]:
    """Mean energy per km and count in each :data:`WIND_GROUPS_DEG` bin of |relative wind|."""
    a = np.abs(sample.abs_relative_wind_deg)
    out = []
    for g, (lo, hi) in enumerate(WIND_GROUPS_DEG):
        sel = (a >= lo) & ((a < hi) if g < len(WIND_GROUPS_DEG) - 1 else (a <= hi))
        n = int(sel.sum())
        out.append((float(sample.energy_pct_per_km[sel].mean()) if n else math.nan, n))
    return out


def claim_wind(sample: WindSample, key: str = "wind.crosswind_costliest") -> Claim:
    """Wind: least energy with the wind or against it, most with a crosswind.

    ``key`` names the claim (``"wind.crosswind_costliest_cmu"`` for the flight-log table).
    """
    topic = "wind"
    text = paraphrase(key).text
    groups = wind_group_means(sample)
    shown = "; ".join(
        f"{lo:.0f}-{hi:.0f} deg: {m:.2f} %/km (n={n})"
        for (lo, hi), (m, n) in zip(WIND_GROUPS_DEG, groups, strict=True)
    )
    if any(n == 0 for _, n in groups):
        return _unchecked(key, topic, text, f"a wind bin has no plan: {shown}")
    return Claim(
        key,
        topic,
        text,
        _verdict(wind_extremes([m for m, _ in groups])),
        "energy per flown km over all delivered plans, by the mean absolute relative wind "
        f"of their legs (0 tailwind, 180 headwind): {shown}",
    )


def claim_optimal_fastest(o: Outcomes) -> Claim:
    """Beyond the seed: the exact planner's mean delivery time is the least of all."""
    key, topic = "beyond.optimal_fastest", "beyond the seed"
    text = paraphrase(key).text
    if "optimal" not in o.time_h or len(o.time_h) < 2:
        return _unchecked(key, topic, text, "needs optimal and another planner")
    parts, ok = [], True
    for name in o.planners:
        if name == "optimal":
            continue
        means, n = o.means(["optimal", name])
        if n == 0:
            parts.append(f"{name}: no common request")
            continue
        mask = o.common(["optimal", name])
        d = o.time_h["optimal"][mask] - o.time_h[name][mask]
        tol = 1e-9
        ok &= means["optimal"] <= means[name] + tol
        parts.append(
            f"{name} {means[name]:.3f} vs optimal {means['optimal']:.3f} h "
            f"(n={n}; optimal faster on {int((d < -tol).sum())}, level on "
            f"{int((abs(d) <= tol).sum())}, slower on {int((d > tol).sum())})"
        )
    return Claim(key, topic, text, _verdict(ok), "; ".join(parts))


def seed_claims(o: Outcomes, wind: WindSample) -> list[Claim]:
    """Every claim of the seed, then ``optimal`` against each planner."""
    return [
        claim_exhaustive_fastest(o),
        claim_los_faster_than_others(o),
        claim_flagships_identical(o),
        claim_energy_bf_low_counts(o),
        claim_flagships_below_los(o),
        claim_energy_bf_below_flagships(o),
        claim_exhaustive_lowest_energy(o),
        claim_wind(wind),
        claim_optimal_fastest(o),
    ]
