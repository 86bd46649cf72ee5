"""``skyroute crosscheck bluesky``: fly plans in BlueSky and compare the timings."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import click

from skyroute.cli._bluesky_input import load_input, plan_file_options, settings_from
from skyroute.cli._errors import ErrorGroup
from skyroute.cli._options import output_file, overwrite_option


@click.group("crosscheck", cls=ErrorGroup)
def crosscheck() -> None:
    """Check plans in an independent simulator."""


def _fmt(t: float) -> str:
    return f"{t:10.2f}" if math.isfinite(t) else "         -"


@crosscheck.command("bluesky")
@click.argument("source", metavar="PLAN.json|DIR", type=click.Path(exists=True, path_type=Path))
@plan_file_options
@click.option(
    "--max-deliveries",
    type=click.IntRange(min=1),
    default=None,
    help="Fly only each planner's first N delivered plans (by release time).",
)
@click.option(
    "--dt",
    "dt_s",
    type=float,
    default=0.05,
    show_default=True,
    help="BlueSky time step [s].",
)
@click.option(
    "--workdir",
    default=None,
    metavar="DIR",
    type=click.Path(path_type=Path),
    help="BlueSky working folder [~/.cache/skyroute/bluesky].",
)
@click.option(
    "--legs/--no-legs",
    "show_legs",
    default=None,
    help="Print every leg [plan files: yes; experiments: no].",
)
@click.option("--json", "json_out", default=None, metavar="FILE", help="Also write JSON to FILE.")
@overwrite_option
def crosscheck_bluesky(
    source: Path,
    network_path: str | None,
    distance_scale: float | None,
    wind_speed: float | None,
    wind_from: float | None,
    wind_file: str | None,
    planner_name: str | None,
    cruise_altitude_m: float | None,
    separation_m: float,
    vertical_separation_m: float,
    bank_deg: float | None,
    max_deliveries: int | None,
    dt_s: float,
    workdir: Path | None,
    show_legs: bool | None,
    json_out: str | None,
    overwrite: bool,
) -> None:
    """Fly PLAN.json (from 'skyroute plan --json') or an experiment folder in headless BlueSky.

    Prints each leg's skyroute and BlueSky arrival times and the relative error of its
    duration, the error distribution per planner, and BlueSky's losses of separation per
    planner: each planner's plans are one fleet, different planners' plans are alternatives
    and never count against each other.
    """
    from skyroute.io.files import atomic_write_text
    from skyroute.simulation.crosscheck import causes, error_stats, vertical_stats
    from skyroute.simulation.crosscheck import crosscheck as run_check

    output_file(json_out, overwrite, "--json", (".json",))
    is_dir = source.is_dir()
    plans, net, wind, drone = load_input(
        source, is_dir, network_path, distance_scale, wind_speed, wind_from, wind_file, planner_name
    )
    if max_deliveries is not None:
        kept: list[dict[str, Any]] = []
        count: dict[str, int] = {}
        for p in plans:
            if p.get("status") != "delivered":
                continue
            name = str(p.get("planner"))
            if count.get(name, 0) < max_deliveries:
                kept.append(p)
                count[name] = count.get(name, 0) + 1
        plans = kept
    settings = settings_from(
        cruise_altitude_m, separation_m, vertical_separation_m, bank_deg, drone
    )
    checks = run_check(plans, net, wind, settings, workdir, dt_s)
    legs_wanted = (not is_dir) if show_legs is None else show_legs
    report: list[dict[str, Any]] = []
    for check in checks:
        flown = sum(1 for a in check.scenario.aircraft if a.planner == check.planner)
        click.echo(
            f"{check.planner}: {check.deliveries} deliveries, {flown} "
            f"aircraft, type {check.scenario.aircraft_type}, BlueSky "
            f"{check.log.get('bluesky_version')} dt {check.log.get('dt_s')} s, "
            f"{check.log.get('wall_s', math.nan):.1f} s wall"
        )
        if legs_wanted:
            click.echo(
                "  request     from   to       skyroute arr  BlueSky arr   planned s   "
                "flown s   error %"
            )
            for leg in check.legs:
                err = 100.0 * leg.relative_error
                click.echo(
                    f"  {leg.request:<10.10} {leg.origin:<6.6} {leg.target:<6.6} "
                    f"{_fmt(leg.planned_arrival_s)}   {_fmt(leg.flown_arrival_s)}  "
                    f"{_fmt(leg.planned_s)} {_fmt(leg.flown_s)}  "
                    + (f"{err:+8.3f}" if math.isfinite(err) else "       -")
                )
        stats = error_stats(check.legs)
        if stats.get("flown"):
            click.echo(
                f"  legs {int(stats['legs'])} (flown {int(stats['flown'])}): relative error "
                f"mean {100 * stats['mean']:+.3f} %, |error| median "
                f"{100 * stats['median_abs']:.3f} %, p95 {100 * stats['p95_abs']:.3f} %, "
                f"max {100 * stats['max_abs']:.3f} %"
            )
        split = causes(check.legs)
        for name, c in split.items():
            click.echo(
                f"  {name.replace('_', ' ')} legs {int(c['legs'])}: mean {100 * c['mean']:+.3f} % "
                f"= geodesy {100 * c['geodesy']:+.3f} % + speed changes "
                f"{100 * c['speed_change']:+.3f} % + rest; |rest| mean "
                f"{100 * c['residual_mean_abs']:.3f} %, max {100 * c['residual_max_abs']:.3f} %; "
                f"over 2 %: {int(c['over'])} ({int(c['residual_over'])} after geodesy and speed "
                "changes)"
            )
        vertical = vertical_stats(check.runs)
        if vertical:
            click.echo(
                f"  take-off {vertical['takeoff_mean_s']:.1f} s (model "
                f"{vertical['takeoff_model_mean_s']:.1f} s), landing "
                f"{vertical['landing_mean_s']:.1f} s (model {vertical['landing_model_mean_s']:.1f} "
                f"s) on average; {int(vertical['landed'])}/{int(vertical['runs'])} landed, "
                f"within {vertical['landing_offset_max_m']:.1f} m of their pads, climbs within "
                f"{vertical['climb_drift_max_m']:.1f} m"
            )
        per = 1000.0 * len(check.losses) / check.deliveries
        click.echo(
            f"  losses of separation ({settings.separation_m:g} m / "
            f"{settings.vertical_separation_m:g} m): {len(check.losses)} "
            f"({per:.1f} per 1000 deliveries)"
        )
        for los in check.losses[:20]:
            click.echo(
                f"    {los.request_a} x {los.request_b}: from "
                f"{los.start_s + check.scenario.start_s:.1f} s to "
                f"{los.end_s + check.scenario.start_s:.1f} s, closest {los.min_distance_m:.1f} m"
            )
        if len(check.losses) > 20:
            click.echo(f"    ... {len(check.losses) - 20} more")
        report.append(
            {
                "planner": check.planner,
                "deliveries": check.deliveries,
                "errors": stats,
                "causes": split,
                "vertical": vertical,
                "runs": [dataclasses.asdict(r) for r in check.runs],
                "legs": [
                    {
                        "request": leg.request,
                        "from": leg.origin,
                        "to": leg.target,
                        "planned_s": leg.planned_s,
                        "flown_s": leg.flown_s if math.isfinite(leg.flown_s) else None,
                        "relative_error": (
                            leg.relative_error if math.isfinite(leg.relative_error) else None
                        ),
                        "after_turn": leg.after_turn,
                        "turn_deg": leg.turn_deg,
                        "geodesy": leg.geodesy,
                        "speed_change_s": leg.speed_change_s,
                        "cross_track_m": leg.cross_track_m,
                    }
                    for leg in check.legs
                ],
                "losses": [
                    {
                        "request_a": los.request_a,
                        "request_b": los.request_b,
                        "start_s": los.start_s + check.scenario.start_s,
                        "end_s": los.end_s + check.scenario.start_s,
                        "min_distance_m": los.min_distance_m,
                    }
                    for los in check.losses
                ],
                "log": check.log,
            }
        )
    if json_out:
        atomic_write_text(json_out, json.dumps(report, indent=1) + "\n")
