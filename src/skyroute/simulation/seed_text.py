"""What the seed claims, restated in this project's words, with where the paper says it.

Every entry is a paraphrase (not a quotation) of one measurable statement of Shahzaad et al.,
"Optimizing Drone Delivery in Smart Cities" (IEEE Internet Computing; arXiv 2304.14622),
keeping the reason the paper gives where it gives one. ``where`` names the section (and the
paragraph heading or figure) so a reader can find it; the paper's figure numbers are those
of its three figures (Figure 3 has panels (a)-(d)). Entries whose key starts with
``beyond.`` are this project's own statements, not the seed's.
"""

from __future__ import annotations

from dataclasses import dataclass

_TIME = "Experiments and Results, 'Average Delivery Time', Fig. 3(a)"
_WIND = "Experiments and Results, 'Relative Wind Effect on Energy Consumption'"
_ENERGY = f"{_WIND}, Fig. 3(d)"


@dataclass(frozen=True, slots=True)
class Paraphrase:
    """One claim: our restatement and where the seed makes it."""

    text: str
    where: str


PARAPHRASES: dict[str, Paraphrase] = {
    "time.exhaustive_fastest": Paraphrase(
        "exhaustive search has the lowest delivery times of all methods; the paper's reason: "
        "it considers all the possible compositions (of its top-k paths)",
        _TIME,
    ),
    "time.los_faster": Paraphrase(
        "apart from exhaustive search, LOS delivers faster than every other method (the "
        "three flagships and energy-based Bellman-Ford); the paper's reason: LOS can skip "
        "nodes where no recharge is needed",
        f"{_TIME}; Conclusion",
    ),
    "time.flagships_shorter_routes": Paraphrase(
        "the flagships choose routes that can be shorter in distance than LOS's but stop at "
        "nodes with longer transit times (recharging and waiting), which is why they are "
        "slower",
        _TIME,
    ),
    "time.flagships_identical": Paraphrase(
        "Dijkstra, Floyd-Warshall and Bellman-Ford return the same paths and delivery "
        "times; the paper's reason: they differ only with negative edge weights, and there "
        "are none",
        _TIME,
    ),
    "time.energy_bf_low_counts": Paraphrase(
        "energy-based Bellman-Ford is slower than LOS, and faster than the three flagships "
        "only when few intermediate nodes lie between source and destination; the paper's "
        "reason: it prefers short, wind-favoured edges with short recharges, while with more "
        "nodes the waiting at each node adds up",
        _TIME,
    ),
    "time.k_literal": Paraphrase(
        "exhaustive search keeps the k = 100 shortest paths by distance because smaller k "
        "gave unsuccessful compositions (the battery runs out before the next node under "
        "the wind and payload); checked with Yen over every segment (the literal reading)",
        "Experiments and Results, 'Average Delivery Time'",
    ),
    "time.k_pruned": Paraphrase(
        "the same k claim, checked with this project's default search (Yen over the "
        "segments one battery can fly)",
        "Experiments and Results, 'Average Delivery Time'",
    ),
    "cost.exhaustive_slowest_to_compute": Paraphrase(
        "exhaustive search pays for its delivery times with the highest execution time of "
        "the methods (the paper expects it to become infeasible on larger networks)",
        "Experiments and Results, 'Average Delivery Time'",
    ),
    "los.near_optimal": Paraphrase(
        "the LOS heuristic composes near-optimal services (checked here as LOS's mean "
        "delivery time within 10 % of the exact optimum's; the 10 % is this project's)",
        "Abstract; Introduction; 'Line-of-Sight Heuristic Composition'",
    ),
    "los.converges": Paraphrase(
        "adding the straight-line travel time to the destination to the neighbour score "
        "steers Algorithm 1 towards the destination, so the walk converges (checked on "
        "los_literal, Algorithm 1 as printed: no walk stopped by the cycle guard)",
        "'Line-of-Sight Heuristic Composition', text after Algorithm 1",
    ),
    "energy.flagships_below_los": Paraphrase(
        "the flagships use slightly less energy than LOS; the paper's reason: they pick "
        "shorter paths, and distance is where the energy goes",
        _ENERGY,
    ),
    "energy.energy_bf_below_flagships": Paraphrase(
        "energy-based Bellman-Ford uses slightly less energy than the flagships, since it "
        "favours paths of lower energy",
        _ENERGY,
    ),
    "energy.exhaustive_lowest": Paraphrase(
        "exhaustive search uses the least energy of all methods; the paper's reason: its "
        "paths are both short and wind-favoured",
        _ENERGY,
    ),
    "energy.los_similar": Paraphrase(
        "LOS delivers faster than the other methods while its energy stays close to theirs "
        "(checked here as LOS's mean energy within 10 % of each seed method's; the 10 % is "
        "this project's)",
        "Conclusion; Fig. 3(d)",
    ),
    "wind.crosswind_costliest": Paraphrase(
        "energy is least when the drone flies with the wind (0 deg) or against it (+-180 "
        "deg) and highest in a crosswind, so paths whose segments run mostly north or south "
        "use the least; the paper's reasons: a headwind adds translational lift, a tailwind "
        "reduces drag",
        f"{_WIND}, Fig. 3(b)",
    ),
    "wind.crosswind_costliest_cmu": Paraphrase(
        "the same wind claim, with the energy of every segment taken from the table built "
        "from the CMU M100 flight logs instead of the Liu model",
        f"{_WIND}, Fig. 3(b)",
    ),
    "wind.pair": Paraphrase(
        "of two paths of the same distance, the one on which the drone flies farther "
        "against the global wind uses more energy (the paper's example: 273.5 % against "
        "190 % of a battery), and picking the better-oriented path shortens recharging and "
        "delivery",
        f"{_WIND}, Fig. 3(c)",
    ),
    "beyond.optimal_fastest": Paraphrase(
        "(this project's) optimal delivers no later, on average, than each other planner; "
        "each plan is optimal against the pads as already booked, not for the fleet",
        "not in the seed",
    ),
    "beyond.exhaustive_vs_optimal": Paraphrase(
        "(this project's) exhaustive is never faster than optimal on a request; where it is, "
        "that is the fleet: earlier plans booked the pads differently",
        "not in the seed",
    ),
}
"""Claim key -> paraphrase and where the seed says it."""


def paraphrase(key: str) -> Paraphrase:
    """The paraphrase of a claim key (KeyError for an unknown key)."""
    return PARAPHRASES[key]
