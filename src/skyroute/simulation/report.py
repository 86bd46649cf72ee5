"""The summary table, the claims, the regime and sensitivity sections of ``report.md``."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from skyroute.model.network import Network
from skyroute.model.plan import Plan
from skyroute.simulation.claims import Claim, outcomes_from_plans, seed_claims, wind_sample
from skyroute.simulation.conflicts import conflicts_section
from skyroute.simulation.deconfliction import deconfliction_rows, deconfliction_section
from skyroute.simulation.regime import (
    flown_through,
    flyable_share,
    strand_rate,
    time_split,
    unservable,
)
from skyroute.simulation.sensitivity import sensitivity_tables
from skyroute.simulation.verdicts import (
    evidence_lines,
    fleet_lines,
    k_table,
    regimes,
    verdict_table,
    wind_lines,
)

if TYPE_CHECKING:
    from skyroute.simulation.experiment import ExperimentResult

FLAGSHIPS = ("dijkstra", "floyd_warshall", "bellman_ford")
WIND_BINS_DEG = (-180.0, -135.0, -90.0, -45.0, 0.0, 45.0, 90.0, 135.0, 180.0)
DISTANCE_BANDS_KM = ((0.0, 15.0), (15.0, 30.0))


@dataclass(frozen=True, slots=True)
class Summary:
    """Per-planner statistics over its delivered requests.

    Times in hours, energy in % of one battery, compute time in ms.
    """

    planner: str
    requests: int
    delivered: int
    mean_h: float
    median_h: float
    p95_h: float
    energy_pct: float
    stops: float
    wait_h: float
    compute_ms_mean: float
    compute_ms_median: float

    @property
    def success_pct(self) -> float:
        """Delivered share [%]."""
        return 100.0 * self.delivered / self.requests if self.requests else math.nan


def summarise(name: str, plans: list[Plan], capacity_j: float) -> Summary:
    """Statistics of one planner's plans."""
    ok = [p for p in plans if p.delivered]
    t = np.array([p.delivery_time_s for p in ok]) / 3600.0
    ms = np.array([p.compute_ms for p in plans])

    def stat(f: Any, a: np.ndarray) -> float:
        return float(f(a)) if a.size else math.nan

    return Summary(
        planner=name,
        requests=len(plans),
        delivered=len(ok),
        mean_h=stat(np.mean, t),
        median_h=stat(np.median, t),
        p95_h=stat(lambda a: np.percentile(a, 95), t),
        energy_pct=stat(np.mean, np.array([100.0 * p.energy_j / capacity_j for p in ok])),
        stops=stat(np.mean, np.array([p.n_stops for p in ok], dtype=float)),
        wait_h=stat(np.mean, np.array([p.wait_s for p in ok]) / 3600.0),
        compute_ms_mean=stat(np.mean, ms),
        compute_ms_median=stat(np.median, ms),
    )


TABLE_HEADER = (
    "planner",
    "success %",
    "mean h",
    "median h",
    "p95 h",
    "energy % batt.",
    "stops",
    "wait h",
    "compute ms mean",
    "compute ms median",
)


def table_rows(summaries: list[Summary]) -> list[list[str]]:
    """The summary table as strings."""
    rows = []
    for s in summaries:
        rows.append(
            [
                s.planner,
                f"{s.success_pct:.1f}",
                f"{s.mean_h:.2f}",
                f"{s.median_h:.2f}",
                f"{s.p95_h:.2f}",
                f"{s.energy_pct:.1f}",
                f"{s.stops:.2f}",
                f"{s.wait_h:.2f}",
                f"{s.compute_ms_mean:.2f}",
                f"{s.compute_ms_median:.2f}",
            ]
        )
    return rows


def markdown_table(header: tuple[str, ...] | list[str], rows: list[list[str]]) -> str:
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def claims(result: ExperimentResult) -> list[Claim]:
    """The core claims of the seed checked on this run (:mod:`skyroute.simulation.claims`)
    and how often exhaustive beats optimal (the claims a sweep tallies per cell;
    :func:`skyroute.simulation.verdicts.regime_claims` has every claim)."""
    from skyroute.simulation.claims_extra import claim_exhaustive_vs_optimal

    cap = result.drone.capacity_j
    o = outcomes_from_plans(result.plans, result.intermediate_nodes, cap)
    return [*seed_claims(o, wind_sample(result.plans, cap)), claim_exhaustive_vs_optimal(o)]


def unproven_counts(plans: dict[str, list[Plan]]) -> dict[str, tuple[int, int]]:
    """Per planner that claims optimality: ``(plans not proven optimal, plans)``."""
    out = {}
    for name, ps in plans.items():
        flagged = [p for p in ps if p.proven_optimal is not None]
        if flagged:
            out[name] = (sum(p.proven_optimal is False for p in flagged), len(ps))
    return out


def _settings(result: ExperimentResult) -> list[str]:
    cfg = result.config
    drone = result.drone
    net = result.network
    pads = (
        f"{cfg.pads_per_station} per station (override)"
        if cfg.pads_per_station is not None
        else f"{int(net.pads.sum())} from the network file"
    )
    reserve = (
        f"{cfg.reserve_pct:g} % (set)"
        if cfg.reserve_pct is not None
        else f"{100 * drone.reserve_fraction:g} % (the catalogue drone's)"
    )
    return [
        f"- preset: {cfg.preset}",
        f"- network: {net.name} ({net.n_stations} stations, {len(net.zones)} no-fly zones, "
        f"{net.n_segments} segments), distance scale {cfg.distance_scale:g} "
        f"(farthest station pair {_farthest_km(result):.1f} km, longest segment "
        f"{float(net.length_m.max()) / 1000 if net.n_segments else math.nan:.1f} km flown)",
        f"- pads: {pads}",
        f"- drone: {drone.name}, {drone.battery_wh:.1f} Wh, reserve {reserve}, ground speed "
        f"{drone.cruise_speed_mps:g} m/s, full charge in {cfg.full_charge_s / 60:g} min, "
        f"energy model {drone.energy_model.name}",
        f"- requests: {cfg.requests} (seed {cfg.seed}), Poisson arrivals over working days "
        f"08:00-18:00, {cfg.requests_per_day:g} per day on average; payloads "
        f"{', '.join(f'{p:g}' for p in drone.payload_levels_kg)} kg",
        (
            "- wind: each request one of the eight compass directions at "
            f"{cfg.wind_speed_mps:g} m/s"
            if cfg.wind_sweep
            else f"- wind: {cfg.wind_speed_mps:g} m/s from {cfg.wind_from_deg:g} deg"
        ),
        f"- background pad utilisation: {100 * cfg.background_utilisation:.0f} %",
        *_levels_line(net),
        f"- planners: {', '.join(result.plans)}",
        f"- simulation wall time: {result.wall_s:.1f} s",
    ]


def _levels_line(net: Network) -> list[str]:
    """The flight levels flown, as a settings line (none without levels)."""
    lv = net.levels
    if lv is None:
        return []
    return [
        f"- flight levels: {lv.levels.count} heading sectors, level 0 at {lv.base_m:g} m, "
        f"{lv.levels.spacing_m:g} m apart (docs/model.md, Flight levels)"
    ]


def _farthest_km(result: ExperimentResult) -> float:
    net = result.network
    dx = net.x[:, None] - net.x[None, :]
    dy = net.y[:, None] - net.y[None, :]
    return float(np.sqrt(dx * dx + dy * dy).max()) * net.distance_scale / 1000.0


def regime_lines(result: ExperimentResult) -> list[str]:
    """The report's Regime section: what one battery covers, and where the time goes."""
    plans = result.plans
    lines = ["## Regime", ""]
    lines += [
        "Nodes flown through without stopping (the mechanism the seed credits for LOS), "
        "per delivered plan:",
        "",
        "| planner | delivered | flown-through nodes | per plan | plans with any |",
        "|---|---|---|---|---|",
    ]
    for f in flown_through(plans):
        share = 100.0 * f.plans_with_any / f.delivered if f.delivered else math.nan
        lines.append(
            f"| {f.planner} | {f.delivered} | {f.total} | {f.per_plan:.2f} | {share:.1f} % |"
        )
    winds = list({id(w): w for w in result.winds.values()}.values())
    shares = flyable_share(result.network, result.drone, winds, result.drone.payload_levels_kg)
    lines += [
        "",
        "Segments one full battery flies from take-off to landing (above the reserve), per "
        "payload: "
        + ", ".join(f"{p:g} kg {100 * v:.1f} %" for p, v in shares.items())
        + ".",
    ]
    cut = unservable(plans, result.network, result.drone, result.winds)
    total = sum(cut.values())
    lines.append("")
    if total:
        lines.append(
            f"Requests no planner delivered: {total} of {len(result.requests)} ("
            + "; ".join(f"{k}: {v}" for k, v in cut.items())
            + ")."
        )
    else:
        lines.append("Every request was delivered by at least one planner.")
    if "los" in plans:
        n, failed, stranded = strand_rate(plans, "los")
        lines += [
            "",
            f"LOS (Algorithm 1, no revisits) strands itself on {stranded} of {n} requests "
            f"({100 * stranded / n:.1f} %) that another planner delivered; {failed} "
            "unsuccessful in all.",
        ]
    split = time_split(plans)
    if split:
        lines += [
            "",
            f"Where the delivery time goes (mean hours over the {split[0].n} requests every "
            "planner delivered):",
            "",
            "| planner | flight h | charge h | wait h | total h |",
            "|---|---|---|---|---|",
        ]
        for t in split:
            lines.append(
                f"| {t.planner} | {t.flight_h:.3f} | {t.charge_h:.3f} | {t.wait_h:.3f} | "
                f"{t.flight_h + t.charge_h + t.wait_h:.3f} |"
            )
    return [*lines, ""]


def claim_lines(result: ExperimentResult) -> list[str]:
    """The report's claims section: each claim's numbers per regime, then the LOS variants."""
    lines = [
        "## The seed's claims, as measured here",
        "",
        "Each claim is checked on the requests every planner it names delivered; the "
        "verdicts are in the first table.",
        "",
        *evidence_lines(result),
    ]
    for run in regimes(result):
        lines += _variant_lines(run)
    return [*lines, ""]


def _variant_lines(run: ExperimentResult) -> list[str]:
    variants = [n for n in ("los_literal", "los_recharge_aware") if n in run.plans]
    if "los" not in run.plans or not variants:
        return []
    o = outcomes_from_plans(run.plans, run.intermediate_nodes, run.drone.capacity_j)
    parts = []
    for v in variants:
        means, n = o.means(["los", v])
        fails = {k: sum(not p.delivered for p in run.plans[k]) for k in means}
        parts.append(
            f"{v} {means[v]:.3f} h vs los {means['los']:.3f} h on the {n} requests both "
            f"delivered, unsuccessful {fails[v]} vs {fails['los']}"
        )
    return [
        f"LOS variants at x{run.config.distance_scale:g} (los_literal: Algorithm 1 as "
        "printed, revisits allowed, stopped if it cycles; los_recharge_aware: not the "
        "seed's, its time to go also counts the recharging the remaining straight line "
        "needs): " + "; ".join(parts) + ".",
        "",
    ]


def sensitivity_lines(result: ExperimentResult) -> list[str]:
    """The report's scale-sensitivity section (empty without sensitivity runs)."""
    if not result.sensitivity:
        return []
    text = {c.key: f"`{c.key}`" for c in claims(result)}
    n = result.sensitivity[0].requests
    return [
        "## Scale sensitivity",
        "",
        f"The same settings at other distance scales, {n} requests each (drawn with the same "
        "seed; fewer than the main run to keep the job short). Mean delivery time [h] / "
        "energy [% of a battery] on the requests every planner delivered at that scale, "
        "then each core claim's verdict (yes: confirmed, no: contradicted, -: not "
        "checked; the claims are paraphrased in the first table).",
        "",
        sensitivity_tables(result.sensitivity, text),
        "",
    ]


def verdict_lines(result: ExperimentResult) -> list[str]:
    """The report's first section: the regimes and every claim's verdict in each."""
    runs = regimes(result)
    intro = [
        "## The seed's claims in "
        + ("both regimes" if len(runs) == 2 else f"one regime (x{result.config.distance_scale:g})"),
        "",
    ]
    if len(runs) == 2:
        r = runs[1]
        intro += [
            f"x{result.config.distance_scale:g} is the one-battery regime (station distances "
            f"span the seed's 0-30 km bands; one battery covers almost every trip); "
            f"x{r.config.distance_scale:g} is the recharging regime, the smallest whole "
            "scale at which more than 10 % of station pairs need more than 1.9 batteries on "
            "their shortest path, some pair lies beyond 30 km, and most still within it "
            "(the seed's Figure 3(c) paths use 190 % and 273.5 % of a battery, and it kept "
            "only the first two 15 km groups; `skyroute.simulation.regime.recharging_scale`). "
            + "; ".join(
                f"x{x.config.distance_scale:g}: {_above(x):.1f} % of delivered plans above "
                f"1.9 batteries, {_within(x):.1f} % within 30 km flown"
                for x in runs
            )
            + ". Each claim is paraphrased, not quoted; its evidence is further down.",
            "",
        ]
    return [*intro, *verdict_table(result), ""]


def _delivered(run: ExperimentResult) -> list[Plan]:
    return [p for ps in run.plans.values() for p in ps if p.delivered]


def _above(run: ExperimentResult) -> float:
    ok = _delivered(run)
    cap = run.drone.capacity_j
    return 100.0 * sum(p.energy_j > 1.9 * cap for p in ok) / len(ok) if ok else math.nan


def _within(run: ExperimentResult) -> float:
    ok = _delivered(run)
    return 100.0 * sum(p.flown_m <= 30_000.0 for p in ok) / len(ok) if ok else math.nan


def recharging_lines(result: ExperimentResult) -> list[str]:
    """Settings, summary table and regime of the recharging regime (if it ran)."""
    run = result.recharging
    if run is None:
        return []
    summaries = [summarise(n, p, run.drone.capacity_j) for n, p in run.plans.items()]
    lines = [
        f"## The recharging regime (x{run.config.distance_scale:g})",
        "",
        "Its rows are in `results_recharging.csv` (the columns of `results.csv`).",
        "",
        *_settings(run),
        "",
        markdown_table(TABLE_HEADER, table_rows(summaries)),
        "",
    ]
    regime = regime_lines(run)
    regime[0] = f"### Regime at x{run.config.distance_scale:g}"
    return [*lines, *regime]


def render_markdown(
    result: ExperimentResult, summaries: list[Summary], pair: tuple[Plan, Plan] | None
) -> str:
    """The text of ``report.md``."""
    lines = [
        "# skyroute experiment report",
        "",
        *verdict_lines(result),
        "## Settings",
        "",
        *_settings(result),
        "",
        "## Summary",
        "",
        markdown_table(TABLE_HEADER, table_rows(summaries)),
        "",
        "Times, energies and stops are over each planner's delivered requests, compute times "
        "over all its requests; the claims below compare planners on the requests both "
        "delivered. Each planner runs on its own copy of the pad calendars, so its earlier "
        "choices shape the waits its later requests meet.",
        "",
    ]
    lines += regime_lines(result)
    lines += recharging_lines(result)
    lines += claim_lines(result)
    lines += k_table(result)
    lines += wind_lines(result)
    lines += fleet_lines(result)
    reasons: dict[str, int] = {}
    for plans in result.plans.values():
        for p in plans:
            if not p.delivered:
                key = p.planner + ": " + p.reason.split(":")[0]
                reasons[key] = reasons.get(key, 0) + 1
    unproven = unproven_counts(result.plans)
    if unproven:
        lines += [
            "",
            "Plans not proven optimal (a wind series, hovering waits that slowed the plan, or "
            "the search budget): "
            + "; ".join(f"{n} {bad} of {total}" for n, (bad, total) in unproven.items())
            + ".",
        ]
    if reasons:
        lines += [
            "",
            "Unsuccessful requests by planner and reason: "
            + "; ".join(f"{k} {v}" for k, v in sorted(reasons.items()))
            + ".",
        ]
    lines += ["", *sensitivity_lines(result)]
    lines += [
        "## Figures",
        "",
        "![(a)](fig_a_delivery_time_vs_nodes.png)",
        "",
        "![(b)](fig_b_energy_vs_relative_wind.png)",
        "",
    ]
    if pair is not None:
        a, b = pair
        lines += [
            f"Figure (c) shows request {a.request.id}: {a.planner} flies "
            f"{' '.join(a.route)} and {b.planner} flies {' '.join(b.route)} (the pair of "
            "`wind.pair`).",
            "",
        ]
    else:
        lines += [
            "Figure (c): no request has two delivered routes of the same length and stops "
            "that differ enough in wind (`skyroute.simulation.pairs`), so none is drawn.",
            "",
        ]
    lines += [
        "![(c)](fig_c_alternative_paths.png)",
        "",
        "![(d)](fig_d_energy_vs_nodes.png)",
        "",
        "![(e)](fig_e_summary_table.png)",
        "",
    ]
    headway = result.config.conflict_headway_s
    lines.append(
        conflicts_section(result.plans, headway, result.network, result.config.deconflict)
    )
    if result.undeconflicted is not None:
        rows = deconfliction_rows(result.network, result.plans, result.undeconflicted, headway)
        lines += ["", deconfliction_section(rows, headway)]
    return "\n".join(lines)
