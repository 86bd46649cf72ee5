"""Scale sensitivity: the same experiment at several distance scales, summarised.

Which of the seed's claims hold depends on how many hops one battery spans, so the main job
also runs its settings at the scales of :data:`~skyroute.simulation.experiment.
SENSITIVITY_SCALES` (with fewer requests) and tabulates, per scale, the mean delivery time
and energy of each planner on the requests every planner delivered, and each claim's verdict.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from skyroute.model.plan import Plan
from skyroute.simulation.claims import outcomes_from_plans, seed_claims, wind_sample
from skyroute.simulation.claims_extra import claim_exhaustive_vs_optimal


@dataclass(frozen=True, slots=True)
class ScaleOutcome:
    """What one run at one distance scale measured.

    Attributes
    ----------
    scale
        Distance scale.
    requests
        Requests in the run.
    common
        Requests every planner delivered (the means are over these).
    time_h, energy_pct
        Planner -> mean delivery time [h] and energy [% of a battery] on the common requests.
    delivered
        Planner -> delivered requests.
    flown_through
        Planner -> mean nodes flown through per delivered plan.
    verdicts
        Claim key -> verdict.
    """

    scale: float
    requests: int
    common: int
    time_h: dict[str, float]
    energy_pct: dict[str, float]
    delivered: dict[str, int]
    flown_through: dict[str, float]
    verdicts: dict[str, str]


def scale_outcome(
    scale: float,
    plans: Mapping[str, Sequence[Plan]],
    nodes: Mapping[str, int],
    capacity_j: float,
) -> ScaleOutcome:
    """Summarise one run's plans (every planner in one request order)."""
    o = outcomes_from_plans(plans, nodes, capacity_j)
    names = o.planners
    time_h, n = o.means(names)
    energy, _ = o.means(names, energy=True)
    delivered = {k: int(sum(p.delivered for p in ps)) for k, ps in plans.items()}
    through = {}
    for k, ps in plans.items():
        ok = [p.flown_through for p in ps if p.delivered]
        through[k] = sum(ok) / len(ok) if ok else math.nan
    checked = [*seed_claims(o, wind_sample(plans, capacity_j)), claim_exhaustive_vs_optimal(o)]
    verdicts: dict[str, str] = {c.key: c.verdict for c in checked}
    requests = len(next(iter(plans.values()), []))
    return ScaleOutcome(scale, requests, n, time_h, energy, delivered, through, verdicts)


def _mark(verdict: str) -> str:
    return {"confirmed": "yes", "contradicted": "no"}.get(verdict, "-")


def sensitivity_tables(outcomes: Sequence[ScaleOutcome], claim_text: Mapping[str, str]) -> str:
    """Markdown: mean time and energy per planner and scale, then the verdicts per scale.

    ``claim_text`` maps each claim key to the words shown for it.
    """
    if not outcomes:
        return ""
    scales = [f"x{o.scale:g}" for o in outcomes]
    names = list(outcomes[0].time_h)
    head = ["planner", *(f"{s} h / % batt." for s in scales)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name in names:
        cells = [
            f"{o.time_h.get(name, math.nan):.2f} / {o.energy_pct.get(name, math.nan):.0f}"
            for o in outcomes
        ]
        lines.append("| " + " | ".join([name, *cells]) + " |")
    lines.append(
        "| requests (common) | " + " | ".join(f"{o.requests} ({o.common})" for o in outcomes) + " |"
    )
    through = outcomes[0].flown_through
    probe = "optimal" if "optimal" in through else names[0]
    lines.append(
        f"| flown-through nodes per plan ({probe}) | "
        + " | ".join(f"{o.flown_through.get(probe, math.nan):.2f}" for o in outcomes)
        + " |"
    )
    lines += ["", "| claim | " + " | ".join(scales) + " |", "|---|" + "---|" * len(scales)]
    for key, text in claim_text.items():
        lines.append(
            f"| {text} | " + " | ".join(_mark(o.verdicts.get(key, "")) for o in outcomes) + " |"
        )
    return "\n".join(lines)
