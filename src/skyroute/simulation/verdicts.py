"""Every claim of the seed checked in each regime, and the report's verdict sections.

:func:`regime_claims` gathers, for one regime's run, the claims of
:mod:`skyroute.simulation.claims` and :mod:`skyroute.simulation.claims_extra`, in the order
of :data:`CLAIM_ORDER`. :func:`verdict_table` puts two regimes side by side with the
qualifier their verdicts support (:func:`qualifier`); :func:`wind_lines` says which energy
model decided the wind verdict and :func:`fleet_lines` what "optimal" means in a fleet.
"""

from __future__ import annotations

import math
from itertools import pairwise
from typing import TYPE_CHECKING

from skyroute.simulation.checks import liu_wind_power
from skyroute.simulation.claims import (
    Claim,
    claim_wind,
    outcomes_from_plans,
    seed_claims,
    wind_sample,
)
from skyroute.simulation.claims_extra import (
    claim_converges,
    claim_exhaustive_costly,
    claim_exhaustive_vs_optimal,
    claim_flagships_shorter_routes,
    claim_k,
    claim_los_similar_energy,
    claim_near_optimal,
    claim_pair,
)
from skyroute.simulation.pairs import isolated_pairs
from skyroute.simulation.seed_text import PARAPHRASES

if TYPE_CHECKING:
    from skyroute.simulation.experiment import ExperimentResult

CLAIM_ORDER = tuple(PARAPHRASES)
"""Order of the claims in the report (that of
:data:`~skyroute.simulation.seed_text.PARAPHRASES`)."""

ONE_BATTERY = "holds only where a trip needs at most about one battery"
RECHARGING_ONLY = "holds only where trips need recharging"


def qualifier(one_battery: str, recharging: str) -> str:
    """What two regimes' verdicts support, in words.

    Parameters
    ----------
    one_battery, recharging
        The verdicts (``"confirmed"``, ``"contradicted"``, ``"not checked"``) in the
        one-battery and the recharging regime.
    """
    pair = (one_battery, recharging)
    if pair == ("confirmed", "confirmed"):
        return "holds in both regimes"
    if pair == ("confirmed", "contradicted"):
        return ONE_BATTERY
    if pair == ("contradicted", "confirmed"):
        return RECHARGING_ONLY
    if pair == ("contradicted", "contradicted"):
        return "holds in neither regime"
    if "confirmed" in pair and "contradicted" not in pair:
        return "holds where checked (one regime)"
    if "contradicted" in pair and "confirmed" not in pair:
        return "fails where checked (one regime)"
    return "not checked"


def regime_claims(result: ExperimentResult) -> list[Claim]:
    """Every claim checked on one regime's run, in :data:`CLAIM_ORDER`."""
    cap = result.drone.capacity_j
    o = outcomes_from_plans(result.plans, result.intermediate_nodes, cap)
    claims = seed_claims(o, wind_sample(result.plans, cap))
    claims += [
        claim_flagships_shorter_routes(o),
        claim_k(result.k_check, literal=True),
        claim_k(result.k_check, literal=False),
        claim_exhaustive_costly(o),
        claim_near_optimal(o),
        claim_converges(o),
        claim_los_similar_energy(o),
        claim_pair(isolated_pairs(result.plans), cap),
        claim_exhaustive_vs_optimal(o),
    ]
    if result.wind_check is not None:
        claims.append(claim_wind(result.wind_check.sample, "wind.crosswind_costliest_cmu"))
    else:
        claims.append(
            Claim(
                "wind.crosswind_costliest_cmu",
                "wind",
                PARAPHRASES["wind.crosswind_costliest_cmu"].text,
                "not checked",
                "no wind-check run",
            )
        )
    rank = {k: i for i, k in enumerate(CLAIM_ORDER)}
    return sorted(claims, key=lambda c: rank.get(c.key, len(rank)))


def _mark(verdict: str) -> str:
    return {"confirmed": "confirmed", "contradicted": "contradicted"}.get(verdict, "-")


def regimes(result: ExperimentResult) -> list[ExperimentResult]:
    """The run's regimes: the main run, then the recharging regime if it ran."""
    return [result] + ([result.recharging] if result.recharging is not None else [])


def verdict_table(result: ExperimentResult) -> list[str]:
    """The report's first table: each claim's verdict in every regime, with the qualifier."""
    runs = regimes(result)
    per = [{c.key: c for c in regime_claims(r)} for r in runs]
    names = [f"x{r.config.distance_scale:g}" for r in runs]
    head = ["claim (paraphrased, not quoted)", "where in the seed", *names]
    head += ["what the data support"] if len(runs) == 2 else []
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key in CLAIM_ORDER:
        cs = [p[key] for p in per]
        cells = [f"`{key}`: {cs[0].text}", cs[0].where, *(_mark(c.verdict) for c in cs)]
        if len(runs) == 2:
            cells.append(qualifier(cs[0].verdict, cs[1].verdict))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def evidence_lines(result: ExperimentResult) -> list[str]:
    """Each claim's numbers, per regime."""
    lines: list[str] = []
    for run in regimes(result):
        lines += [f"### Evidence at x{run.config.distance_scale:g}", ""]
        for c in regime_claims(run):
            lines.append(f"- `{c.key}` **{c.verdict}**: {c.evidence}.")
        lines.append("")
    return lines


def wind_lines(result: ExperimentResult) -> list[str]:
    """Which energy model decided the wind verdict, and why Liu cannot give the seed's shape."""
    drone = result.drone
    cfg = result.config
    payload = min(drone.payload_levels_kg or (0.0,))
    angles = (0.0, 45.0, 90.0, 135.0, 180.0)
    per_km = liu_wind_power(drone, cfg.wind_speed_mps, payload, angles)
    pct = [100.0 * e / drone.capacity_j for e in per_km]
    rising = all(b > a for a, b in pairwise(pct))
    shown = ", ".join(f"{a:g} deg {v:.2f}" for a, v in zip(angles, pct, strict=True))
    lines = [
        "## Wind: which energy model decided",
        "",
        f"The wind verdicts of the regimes above come from the drone's energy model "
        f"`{drone.energy_model.name}` (a Liu-type model: battery power from the airspeed and "
        "the mass), not from the seed's measurements. At a commanded ground speed the wind "
        "triangle makes the airspeed grow from tailwind to headwind, and in cruise the "
        "model's power grows with the airspeed: energy per km at "
        f"{cfg.wind_speed_mps:g} m/s wind and {payload:g} kg, by relative wind (0 tailwind, "
        f"180 headwind), in % of a battery: {shown}"
        + (
            " (rising monotonically). The least energy is therefore always the tailwind and "
            "the most the headwind, so with this model the claim cannot come out confirmed; "
            "the verdict is a property of the model, not a test of the paper's data."
            if rising
            else " (not monotonic here, so the model alone does not decide the shape)."
        ),
        "",
    ]
    checks = [(r, r.wind_check) for r in regimes(result) if r.wind_check is not None]
    if checks:
        w = checks[0][1]
        assert w is not None
        lines += [
            f"Measured again with the energy table `{w.model}` built from the five CMU M100 "
            f"flight logs ({w.drone}, {w.speed_mps:g} m/s ground speed, wind "
            f"{w.wind_mps:g} m/s, {w.requests} requests; `wind.crosswind_costliest_cmu` "
            "above): "
            + "; ".join(
                f"x{r.config.distance_scale:g} "
                + claim_wind(c.sample, "wind.crosswind_costliest_cmu").verdict
                for r, c in checks
                if c is not None
            )
            + ". The logs' relative winds are noisy (see docs/energy-fit.md), and a table "
            "cell holds as few as 3 samples; the result is reported whatever it shows.",
            "",
        ]
    lines += [
        f"The wind blows from {cfg.wind_from_deg:g} deg. The seed finds energy least with "
        "the wind or against it and least on paths whose segments run north or south, which "
        "puts its global wind on the north-south axis; the presets take the wind from the "
        "north (0 deg).",
        "",
    ]
    return lines


def fleet_lines(result: ExperimentResult) -> list[str]:
    """What 'optimal delivers no later' means when every planner plans for a fleet."""
    lines = [
        "## Optimal, and the fleet",
        "",
        "Each planner books the pads its plans use, and every later request meets those "
        "bookings. `optimal` is exact for one request against the pads as already booked, "
        "not for the fleet: a different plan now can leave the pads freer for later "
        "requests, so another planner can beat it on a request, and even on average. Per "
        "regime (`beyond.exhaustive_vs_optimal`):",
        "",
    ]
    for run in regimes(result):
        c = {x.key: x for x in regime_claims(run)}["beyond.exhaustive_vs_optimal"]
        lines.append(f"- x{run.config.distance_scale:g}: {c.evidence}.")
    lines += [
        "",
        "`skyroute sweep examples/scale-sweep.toml` tallies the same claim per cell "
        "(`claims.csv`), with how often and by how much in each cell's claims.",
        "",
    ]
    return lines


def k_table(result: ExperimentResult) -> list[str]:
    """The k-check runs of every regime as one table."""
    rows = [(r, k) for r in regimes(result) for k in r.k_check]
    if not rows:
        return []
    lines = [
        "## The k claim",
        "",
        "The exhaustive planner alone at each k, pruned (Yen over the segments one battery "
        "flies, this project's default) and literal (Yen over every segment: a path with a "
        "segment no battery flies is an unsuccessful composition).",
        "",
        "| regime | k | search | delivered | mean h |",
        "|---|---|---|---|---|",
    ]
    for r, k in rows:
        mean = "-" if math.isnan(k.mean_h) else f"{k.mean_h:.3f}"
        lines.append(
            f"| x{r.config.distance_scale:g} | {k.k} | {'literal' if k.literal else 'pruned'} "
            f"| {k.delivered}/{k.requests} | {mean} |"
        )
    return [*lines, ""]
