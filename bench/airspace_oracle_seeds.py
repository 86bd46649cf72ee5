"""``optimal`` around booked flights against the brute force on more seeds than the suite.

Runs the randomized family of ``tests/test_airspace_oracle.py`` (the same instance generator,
brute force and checks) on seeds outside the suite's ranges, and writes every instance's
answer (status, delivery time, route) to a JSON file, so that two versions of the search can
be compared instance by instance as well as against the brute force::

    python bench/airspace_oracle_seeds.py --full 240:480 --partial 1060:1120 --out after.json
    python bench/airspace_oracle_seeds.py --compare before.json after.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import test_airspace_oracle as family  # the suite's generator, brute force and checks


def _seeds(text: str) -> range:
    lo, hi = (int(v) for v in text.split(":"))
    return range(lo, hi)


def run(full: range, partial: range) -> dict[str, dict[str, object]]:
    """Every instance's outcome: agreement with the brute force and ``optimal``'s answer."""
    out: dict[str, dict[str, object]] = {}
    for charging, seeds in (("full", full), ("partial", partial)):
        for seed in seeds:
            o = family.outcome(seed, charging)
            try:
                family.check_outcome(o)
                agree, why = True, ""
            except AssertionError as exc:
                agree, why = False, str(exc)
            plan = o.plan
            out[f"{charging}:{seed}"] = {
                "agree": agree,
                "why": why,
                "brute": "over budget" if o.brute is None else
                ("certified" if o.brute.certified else "bounded"),
                "status": plan.status,
                "delivery_s": plan.delivery_time_s if math.isfinite(plan.delivery_time_s)
                else None,
                "route": [f.origin for f in plan.flights] + [f.target for f in plan.flights[-1:]],
                "ground_delay_s": plan.ground_delay_s,
            }
    return out


def compare(a: dict[str, dict[str, object]], b: dict[str, dict[str, object]]) -> list[str]:
    """Instances whose answers differ between two runs (delivery time to 1e-9 s, status)."""
    diff = []
    for key in sorted(set(a) | set(b)):
        x, y = a.get(key), b.get(key)
        if x is None or y is None:
            diff.append(f"{key}: only in one run")
            continue
        dx, dy = x["delivery_s"], y["delivery_s"]
        same_time = dx == dy or (
            isinstance(dx, float) and isinstance(dy, float) and abs(dx - dy) <= 1e-9
        )
        if x["status"] != y["status"] or not same_time:
            diff.append(f"{key}: {x['status']} {dx} vs {y['status']} {dy}")
    return diff


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", default="240:480", help="seeds lo:hi, charging to full")
    parser.add_argument("--partial", default="1060:1120", help="seeds lo:hi, partial charging")
    parser.add_argument("--out", type=Path, help="write the answers here (JSON)")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"))
    args = parser.parse_args()
    if args.compare:
        a, b = (json.loads(p.read_text()) for p in args.compare)
        diff = compare(a, b)
        print(f"{len(a)} vs {len(b)} instances, {len(diff)} with different answers")
        print("\n".join(diff))
        return
    t0 = time.perf_counter()
    found = run(_seeds(args.full), _seeds(args.partial))
    bad = [k for k, v in found.items() if not v["agree"]]
    kinds = {k: sum(v["brute"] == k for v in found.values())
             for k in ("certified", "bounded", "over budget")}
    print(f"{len(found)} instances in {time.perf_counter() - t0:.0f} s; brute force {kinds}; "
          f"{len(bad)} disagreements")
    for k in bad:
        print(k, found[k]["why"])
    if args.out:
        args.out.write_text(json.dumps(found, indent=1))


if __name__ == "__main__":
    main()
