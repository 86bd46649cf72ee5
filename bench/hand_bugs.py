"""Put each bug the regression tests name back by hand and check that its test fails.

Usage::

    python bench/hand_bugs.py [NAME ...]

Copies the repository's ``src`` and ``tests`` into a temporary folder, applies one edit at a
time (an exact text replacement, checked to occur once), runs the test that pins the
behaviour with the copy first on ``PYTHONPATH``, and prints a table: every row should read
``caught``. The working tree is never modified.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Bug:
    """One deliberate bug: replace ``old`` by ``new`` in ``path``; ``test`` must then fail."""

    name: str
    path: str
    old: str
    new: str
    test: str


LOS_SCORE = "score = tt + stop.charge_s + stop.wait_s + ett"
BUGS = [
    Bug("los without tt", "planners/los.py", LOS_SCORE,
        "score = stop.charge_s + stop.wait_s + ett",
        "test_regressions_planners.py::test_los_first_hop_minimises_all_four_score_terms"),
    Bug("los without rt", "planners/los.py", LOS_SCORE, "score = tt + stop.wait_s + ett",
        "test_regressions_planners.py::test_los_first_hop_minimises_all_four_score_terms"),
    Bug("los without wt", "planners/los.py", LOS_SCORE, "score = tt + stop.charge_s + ett",
        "test_regressions_planners.py::test_los_first_hop_minimises_all_four_score_terms"),
    Bug("los without ett", "planners/los.py", LOS_SCORE,
        "score = tt + stop.charge_s + stop.wait_s",
        "test_regressions_planners.py::test_los_first_hop_minimises_all_four_score_terms"),
    Bug("exhaustive k + 50", "planners/exhaustive.py",
        "paths = k_shortest_paths(ctx, w, src, dst, self.k)",
        "paths = k_shortest_paths(ctx, w, src, dst, self.k + 50)",
        "test_regressions_planners.py::test_exhaustive_examines_exactly_k_paths"),
    Bug("yen k + 1", "planners/exhaustive.py", "yen(mat, src, dst, k,", "yen(mat, src, dst, k + 1,",
        "test_regressions_planners.py::test_k_shortest_paths_are_the_first_k_simple_paths"),
    Bug("price cache ignores payload", "model/evaluate.py",
        "key = (float(payload_kg), self.wind.state_at(t_s))\n        cached",
        "key = (0.0, self.wind.state_at(t_s))\n        cached",
        "test_regressions_cache.py::test_price_cache_is_keyed_by_payload"),
    Bug("single-segment cache ignores payload", "model/evaluate.py",
        "single = self._single.setdefault(key, {})",
        "single = self._single.setdefault((0.0, key[1]), {})",
        "test_regressions_cache.py::test_single_segment_cache_is_keyed_by_payload"),
    Bug("price cache ignores wind state", "model/evaluate.py",
        "key = (float(payload_kg), self.wind.state_at(t_s))\n        cached",
        "key = (float(payload_kg), 0)\n        cached",
        "test_regressions_cache.py::test_price_cache_is_keyed_by_wind_state"),
    Bug("caches as constructor fields (replace keeps them)", "model/evaluate.py",
        "_prices: dict[tuple[float, int], SegmentPrices] = field(\n"
        "        default_factory=dict, init=False, repr=False\n    )",
        "_prices: dict[tuple[float, int], SegmentPrices] = field(\n"
        "        default_factory=dict, repr=False\n    )",
        "test_regressions_cache.py::test_replacing_the_drone_or_network_drops_the_prices"),
    Bug("assigning the wind keeps the prices", "model/evaluate.py",
        "        if name in _CACHE_INPUTS and \"_memo\" in self.__dict__:\n"
        "            self._clear_caches()\n",
        "",
        "test_regressions_cache.py::test_assigning_the_wind_drops_the_prices"),
    Bug("floyd-warshall cache ignores the weights", "planners/flagships.py",
        "key = (mat.indptr.tobytes(), mat.indices.tobytes(), mat.data.tobytes())",
        "key = (mat.indptr.tobytes(), mat.indices.tobytes())",
        "test_regressions_cache.py::test_floyd_warshall_labels_follow_the_weights"),
    Bug("planners share one calendar in the simulator", "simulation/simulator.py",
        "calendar = base.copy()", "calendar = base",
        "test_regressions_simulation.py::test_each_planner_runs_on_its_own_calendar"),
    Bug("flattened calendar stale after reserve", "model/pads.py",
        "        self._next_id += 1\n        self._version += 1\n",
        "        self._next_id += 1\n",
        "test_regressions_simulation.py::test_flattened_calendar_follows_reserve_and_release"),
    Bug("flattened calendar stale after release", "model/pads.py",
        "        del self._ends[key][k]\n        self._version += 1\n",
        "        del self._ends[key][k]\n",
        "test_regressions_simulation.py::test_flattened_calendar_follows_reserve_and_release"),
    Bug("intermediate-node count off by one", "simulation/experiment.py",
        "hops - 1 if v ==", "hops if v ==",
        "test_regressions_simulation.py::test_intermediate_node_count"),
    Bug("energy claims the wrong way round", "simulation/claims.py",
        "_verdict(means[low] < means[high])", "_verdict(means[low] > means[high])",
        "test_regressions_simulation.py::test_energy_claim_points_the_right_way"),
    Bug("LOS time claim the wrong way round", "simulation/claims.py",
        "return bool(others) and all(means[who] < v for v in others)",
        "return bool(others) and all(means[who] > v for v in others)",
        "test_regressions_simulation.py::test_time_claims_point_the_right_way"),
    Bug("a tie is not fastest", "simulation/claims.py",
        "return bool(others) and all(means[who] <= v for v in others)",
        "return bool(others) and all(means[who] < v for v in others)",
        "test_regressions_simulation.py::test_fastest_claim_accepts_a_tie_and_rejects_a_loss"),
    Bug("gravity 9.8", "model/energy.py", "GRAVITY_MPS2 = 9.81", "GRAVITY_MPS2 = 9.8",
        "test_oracle_physics.py::test_hand_worked_values"),
    Bug("p95 is the 90th percentile", "simulation/report.py",
        "np.percentile(a, 95)", "np.percentile(a, 90)",
        "test_regressions_simulation.py::test_summary_statistics_and_their_labels"),
    Bug("requests never pair with the last offset", "simulation/workload.py",
        "offset = rng.integers(1, targets.size, size=n)",
        "offset = rng.integers(1, targets.size - 1, size=n) if targets.size > 2 else "
        "rng.integers(1, targets.size, size=n)",
        "test_regressions_simulation.py::test_request_pairs_are_uniform_over_ordered_pairs_of"
        "_pad_stations"),
    Bug("releases ignore the working-day start", "simulation/workload.py",
        "release = day * DAY_S + h0 * 3600.0 + (work - day * span)",
        "release = day * DAY_S + (work - day * span)",
        "test_regressions_simulation.py::test_releases_are_poisson_within_working_hours"),
    Bug("plan --charging ignored", "cli/plan.py",
        'options["charging"] = charging', 'options["charging"] = "full"',
        "test_regressions_cli.py::test_charging_option_reaches_the_optimal_planner"),
    Bug("plan --k ignored", "cli/plan.py", 'options["k"] = top_k', 'options["k"] = 100',
        "test_regressions_cli.py::test_k_option_reaches_the_exhaustive_planner"),
    Bug("hover wait may drain below the reserve", "model/evaluate.py",
        "if soc_start < drone.reserve_fraction - SOC_TOLERANCE:",
        "if soc_start < -SOC_TOLERANCE:",
        "test_regressions_planners.py::test_a_hovering_wait_below_the_reserve_is_refused"),
    Bug("search budget ignored (python engine)", "planners/optimal.py",
        "if max_expansions < 0:", "if max_expansions < -(10**9):",
        "test_regressions_planners.py::test_search_budget_stops_the_optimal_search"),
    Bug("search budget ignored (compiled engine)", "planners/_optimal_numba.py",
        "if max_expansions >= 0 and expanded > max_expansions:",
        "if max_expansions >= 0 and expanded > max_expansions + 10**9:",
        "test_regressions_planners.py::test_search_budget_stops_the_optimal_search"),
    Bug("network accepts mismatched lengths", "model/network.py",
        "            if shape != (n,):", "            if len(shape) != 1:",
        "test_regressions_model.py::test_mismatched_station_inputs_are_refused"),
    # core rules pinned in their own module's tests (docs/testing.md)
    Bug("pad wait left out of the delivery time", "model/evaluate.py",
        "            t, soc = stop.depart_s, stop.soc_after",
        "            t, soc = stop.arrive_s + stop.charge_s, stop.soc_after",
        "test_evaluate.py::test_a_pad_wait_counts_in_the_delivery_time"),
    Bug("reserve check without slack", "model/evaluate.py",
        "        if soc_after < reserve - SOC_TOLERANCE:", "        if soc_after < reserve:",
        "test_evaluate.py::test_the_reserve_check_has_a_rounding_slack_only"),
    Bug("single-segment cache ignores wind state (module test)", "model/evaluate.py",
        "single = self._single.setdefault(key, {})",
        "single = self._single.setdefault((key[0], 0), {})",
        "test_evaluate.py::test_single_segment_prices_follow_the_wind_state"),
    Bug("straight line without the distance scale", "model/network.py",
        "self.y[v] - self.y[u])) * self.distance_scale", "self.y[v] - self.y[u]))",
        "test_los_decisions.py::test_the_time_to_go_term_is_flown_at_the_distance_scale"),
    Bug("pad reserved from the landing", "simulation/simulator.py",
        "            stop.charge_start_s,\n", "            stop.arrive_s,\n",
        "test_simulator.py::test_commit_reserves_the_pad_from_the_charge_start_not_the_landing"),
    Bug("relative wind sign flipped", "model/wind.py",
        "wrap_deg(theta - np.degrees(np.asarray(heading_rad, dtype=np.float64)))",
        "wrap_deg(np.degrees(np.asarray(heading_rad, dtype=np.float64)) - theta)",
        "test_wind.py::test_relative_wind_sign_reaches_the_energy_model"),
]


def run(bug: Bug, work: Path) -> tuple[str, float]:
    """Apply one bug in ``work``, run its test, restore the file; ``(verdict, seconds)``."""
    target = work / "src" / "skyroute" / bug.path
    original = target.read_text()
    count = original.count(bug.old)
    if count != 1:
        return f"edit not applicable ({count} matches)", 0.0
    target.write_text(original.replace(bug.old, bug.new))
    env = dict(os.environ, PYTHONPATH=str(work / "src"))
    t0 = time.perf_counter()
    try:
        out = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:randomly", "-p",
             "no:cacheprovider", f"tests/{bug.test}"],
            cwd=work, env=env, capture_output=True, text=True, timeout=900,
        )
    finally:
        target.write_text(original)
    dt = time.perf_counter() - t0
    return ("caught" if out.returncode == 1 else f"NOT caught (exit {out.returncode})"), dt


def main(names: list[str]) -> int:
    bugs = [b for b in BUGS if not names or b.name in names]
    with tempfile.TemporaryDirectory(prefix="hand-bugs-") as tmp:
        work = Path(tmp)
        shutil.copytree(ROOT / "src", work / "src",
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        shutil.copytree(ROOT / "tests", work / "tests",
                        ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copy(ROOT / "pyproject.toml", work / "pyproject.toml")
        print("| bug | test | result | s |\n|---|---|---|---|")
        missed = 0
        for bug in bugs:
            verdict, dt = run(bug, work)
            missed += verdict != "caught"
            print(f"| {bug.name} | `{bug.test.split('::')[1]}` | {verdict} | {dt:.0f} |",
                  flush=True)
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
