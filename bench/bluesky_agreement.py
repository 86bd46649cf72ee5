"""How closely BlueSky's flights follow skyroute's plans: per-leg duration errors.

    python bench/bluesky_agreement.py [--requests 40] [--scale 1] [--seed 0] [--dt 0.05]

Plans seeded random requests on the embedded network (every planner, one wind), flies them
all in one headless BlueSky run and prints the distribution of the relative error of each
leg's duration, per planner, then split by cause (geodesy, the speed changes of take-off,
turns and landing, the rest) for first legs and legs after a fly-through station, and the
vertical phases against the drone model's. Needs ``bluesky-simulator``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from skyroute.io.geojson import load_network
from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind
from skyroute.planners import get_planner, planner_names
from skyroute.simulation.crosscheck import causes, crosscheck, error_stats, vertical_stats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=40)
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dt", type=float, default=0.05)
    parser.add_argument("--wind-speed", type=float, default=6.0)
    parser.add_argument("--wind-from", type=float, default=45.0)
    args = parser.parse_args()
    net = load_network(None).scaled(args.scale)
    drone = get_drone("m200v2")
    wind = ConstantWind(args.wind_speed, args.wind_from)
    rng = np.random.default_rng(args.seed)
    plans = []
    for i in range(args.requests):
        u, v = rng.choice(net.n_stations, size=2, replace=False)
        payload = float(rng.choice(drone.payload_levels_kg))
        # Released far apart so each plan is flown on its own pads (one request at a time).
        req = Request(f"r{i}", net.ids[int(u)], net.ids[int(v)], 4000.0 * i, payload)
        for name in planner_names():
            plans.append(get_planner(name).plan(Context(net, drone, wind), req).to_dict())
    t0 = time.perf_counter()
    checks = crosscheck(plans, net, wind, dt_s=args.dt)
    wall = time.perf_counter() - t0
    print(
        f"network {net.name}, distance scale {args.scale:g}, wind {args.wind_speed:g} m/s "
        f"from {args.wind_from:g} deg, {args.requests} requests, dt {args.dt:g} s, "
        f"BlueSky wall {wall:.0f} s"
    )
    print("| planner | legs | mean error % | median abs % | p95 abs % | max abs % |")
    print("|---|---|---|---|---|---|")
    every = []
    for c in checks:
        s = error_stats(c.legs)
        every.extend(c.legs)
        print(
            f"| {c.planner} | {int(s['flown'])}/{int(s['legs'])} | {100 * s['mean']:+.3f} | "
            f"{100 * s['median_abs']:.3f} | {100 * s['p95_abs']:.3f} | {100 * s['max_abs']:.3f} |"
        )
    s = error_stats(every)
    print(
        f"| all | {int(s['flown'])}/{int(s['legs'])} | {100 * s['mean']:+.3f} | "
        f"{100 * s['median_abs']:.3f} | {100 * s['p95_abs']:.3f} | {100 * s['max_abs']:.3f} |"
    )
    print()
    print("| legs | n | mean error % | geodesy % | speed changes % | rest: mean abs %, max abs % "
          "| over 2 % (after geodesy and speed changes) |")
    print("|---|---|---|---|---|---|---|")
    for name, c in causes(every).items():
        print(
            f"| {name} | {int(c['legs'])} | {100 * c['mean']:+.3f} | {100 * c['geodesy']:+.3f} | "
            f"{100 * c['speed_change']:+.3f} | {100 * c['residual_mean_abs']:.3f}, "
            f"{100 * c['residual_max_abs']:.3f} | {int(c['over'])} ({int(c['residual_over'])}) |"
        )
    v = vertical_stats([r for c in checks for r in c.runs])
    print()
    print(
        f"take-off {v['takeoff_mean_s']:.2f} s (model {v['takeoff_model_mean_s']:.2f} s, "
        f"largest excess {v['takeoff_max_excess_s']:.2f} s), landing {v['landing_mean_s']:.2f} s "
        f"(model {v['landing_model_mean_s']:.2f} s, largest excess "
        f"{v['landing_max_excess_s']:.2f} s); {int(v['landed'])}/{int(v['runs'])} landed, "
        f"within {v['landing_offset_max_m']:.1f} m of the pad"
    )


if __name__ == "__main__":
    main()
