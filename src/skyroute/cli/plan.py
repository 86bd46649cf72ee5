"""``skyroute plan``: plan one delivery with one or every planner."""

from __future__ import annotations

import json
import math
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TextIO

import click

from skyroute.cli._options import (
    IMAGE_SUFFIXES,
    _load,
    apply_levels,
    drone_options,
    levels_options,
    make_drone,
    network_option,
    output_file,
    overwrite_option,
    planner_tuning,
    planner_tuning_options,
    resolve_wind,
    wind_file_option,
    wind_options,
)
from skyroute.cli._types import Finite
from skyroute.model.bounds import MAX_ALL_PAIRS_STATIONS, MAX_TIME_S


def read_outlines(path: str) -> dict[str, Any]:
    """A GeoJSON FeatureCollection of outlines to draw under the map."""
    from skyroute.errors import ValidationError

    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValidationError(
            f"--outlines {path}: cannot read ({exc.strerror}); expected a GeoJSON "
            "FeatureCollection file"
        ) from exc
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValidationError(f"--outlines {path}: not a GeoJSON text file ({exc})") from exc
    if not isinstance(data, dict) or data.get("type") != "FeatureCollection":
        raise ValidationError(f"--outlines {path}: expected a GeoJSON FeatureCollection")
    if not isinstance(data.get("features"), list):
        raise ValidationError(f"--outlines {path}: 'features' must be a list")
    return data


KERNEL_NOTE_AFTER_S = 1.0
"""Kernel preparation longer than this [s] is compilation, not a load from the cache."""
KERNEL_NOTE = (
    "note: compiling the planners' numba kernels (once after an install or upgrade, about "
    "20 s; later runs load them from numba's cache); compilation is not counted in "
    "compute [ms]"
)


def prepare_kernels(err: TextIO | None = None, note_after_s: float = KERNEL_NOTE_AFTER_S) -> None:
    """Compile, or load from numba's on-disk cache, the planners' kernels before any timing.

    A plan's ``compute_ms`` is its planner's own wall time; without this the first plan on a
    fresh cache would also count the one-off compilation of the kernels (about 20 s). When
    ``err`` is a terminal and the preparation takes longer than ``note_after_s`` (a load from
    the cache takes a fraction of a second) a note says what is happening.

    Parameters
    ----------
    err
        Where the note goes (None: ``sys.stderr``).
    note_after_s
        Delay before the note [s].
    """
    from skyroute.planners import warm_up

    stream = sys.stderr if err is None else err
    timer: threading.Timer | None = None
    if stream.isatty():
        timer = threading.Timer(note_after_s, lambda: print(KERNEL_NOTE, file=stream, flush=True))
        timer.daemon = True
        timer.start()
    try:
        warm_up()
    finally:
        if timer is not None:
            timer.cancel()


def _fmt_time(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "-"
    m, s = divmod(seconds, 60.0)
    h, m = divmod(m, 60.0)
    return f"{int(h)}:{int(m):02d}:{s:04.1f}"


@click.command("plan")
@network_option
@drone_options
@click.option("--source", required=True, help="Source station id.")
@click.option("--destination", required=True, help="Destination station id.")
@click.option("--payload-kg", type=Finite(0.0), required=True, help="Payload [kg].")
@click.option(
    "--release-s",
    type=Finite(0.0, MAX_TIME_S),
    default=0.0,
    show_default=True,
    help=f"Release time [s] (0 to {MAX_TIME_S:g}).",
)
@wind_options
@wind_file_option
@levels_options
@click.option(
    "--planner", "planner_name", default="all", show_default=True, help="Planner name, or 'all'."
)
@planner_tuning_options
@click.option(
    "--success-probability",
    type=float,
    default=None,
    metavar="P",
    help="Plan with the energy inflated to this quantile of the model's per-flight error "
    "(a model fitted with 'skyroute energy fit'), so every charge keeps the reserve with "
    "probability P; the plan reports the probability of arriving without depletion.",
)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@click.option("--map", "map_path", default=None, metavar="FILE.png", help="Draw the plans.")
@click.option(
    "--html",
    "html_path",
    default=None,
    metavar="FILE.html",
    help="Write the interactive map with the plans as one self-contained file (opens offline).",
)
@click.option(
    "--outlines",
    default=None,
    metavar="FILE.geojson",
    help="With --html: GeoJSON outlines (buildings, coastline) drawn under the map.",
)
@overwrite_option
def plan_cmd(
    network_path: str | None,
    drone: str,
    energy_model: str | None,
    distance_scale: float,
    source: str,
    destination: str,
    payload_kg: float,
    release_s: float,
    wind_speed: float | None,
    wind_from: float | None,
    wind_file: str | None,
    levels: int | None,
    level_spacing_m: float,
    planner_name: str,
    charging: str,
    top_k: int,
    success_probability: float | None,
    as_json: bool,
    map_path: str | None,
    html_path: str | None,
    outlines: str | None,
    overwrite: bool,
) -> None:
    """Plan one delivery with one planner or all of them.

    --json and --html record with every plan what it was planned on (network name and
    content hash, distance scale, wind or wind file hash, drone, energy model), which
    'skyroute export bluesky' and 'crosscheck bluesky' read back.

    compute [ms] is each planner's own wall time. The planners' numba kernels are compiled
    (once after an install, about 20 s, with a note on a terminal) or loaded from numba's
    cache before any planner runs, so that time is in no plan's compute time.
    """
    from skyroute.io.plans_json import plan_context
    from skyroute.model.evaluate import Context
    from skyroute.model.request import Request, validate_request
    from skyroute.planners import get_planner, planner_names
    from skyroute.planners.confidence import (
        check_success_probability,
        plan_dict,
        plan_with_success_probability,
    )

    output_file(map_path, overwrite, "--map", IMAGE_SUFFIXES)
    output_file(html_path, overwrite, "--html", (".html", ".htm"))
    if outlines is not None and html_path is None:
        raise click.UsageError("--outlines draws under the --html map: give --html FILE.html")
    outline_data = read_outlines(outlines) if outlines is not None else None
    if planner_name != "all":
        get_planner(planner_name)  # an unknown name fails before any work
    net = apply_levels(_load(network_path, distance_scale), levels, level_spacing_m)
    spec = make_drone(drone, energy_model)
    wind = resolve_wind(wind_speed, wind_from, wind_file, release_s)
    request = Request("cli", source, destination, release_s, payload_kg)
    validate_request(request, net, spec)
    if success_probability is not None:
        check_success_probability(success_probability, spec.energy_model)
    names = planner_names() if planner_name == "all" else [planner_name]
    names, skipped = _skip_all_pairs(names, net.n_stations, planner_name == "all")
    ctx = Context(net, spec, wind)
    prepare_kernels()  # compile or load the kernels now: no plan's compute time counts it
    plans = []
    with _progress(len(names)) as step:
        for name in names:
            step(name)
            planner = get_planner(name, **planner_tuning(name, charging, top_k))
            if success_probability is None:
                plans.append(planner.plan(ctx, request))
            else:
                plans.append(
                    plan_with_success_probability(planner, ctx, request, success_probability)
                )
    for note in skipped.values():
        click.echo(f"note: {note}", err=True)
    context = plan_context(
        network_path=network_path,
        network_name=net.name,
        distance_scale=distance_scale,
        wind_speed=wind_speed,
        wind_from=wind_from,
        wind_file=wind_file,
        drone=spec.name,
        energy_model=energy_model,
        levels=None if net.levels is None else net.levels.levels.as_dict(),
    )
    dicts = [{**plan_dict(p), "context": context} for p in plans]
    if map_path:
        from skyroute.viz.maps import network_map

        network_map(net, map_path, plans=plans, title=f"{source} -> {destination}, {payload_kg} kg")
    if html_path:
        from skyroute.io.files import atomic_write_text
        from skyroute.web.page import map_data, render_page

        data = map_data(
            net,
            planners=[p.planner for p in plans],
            wind=wind.at(release_s),
            drone_name=spec.name,
            capacity_j=spec.capacity_j,
            max_payload_kg=spec.max_payload_kg,
            outlines=outline_data,
        )
        page = render_page(data, mode="standalone", plans=dicts)
        atomic_write_text(html_path, page)
    if as_json:
        click.echo(json.dumps(dicts, indent=1))
        return
    _print_plans(plans, spec.capacity_j, skipped)
    if success_probability is not None:
        for p in plans:
            click.echo(_success_line(p))


def _success_line(plan: Any) -> str:
    s = plan.extra["success"]
    head = (
        f"{plan.planner}: energy x{s['energy_factor']:.3f} (success probability "
        f"{s['success_probability']:g}, {s['method']} on {s['flights']} flights)"
    )
    if "route_arrival_probability" not in s:
        return head
    legs = ", ".join(f"{p:.3f}" for p in s["leg_arrival_probability"])
    return (
        f"{head}: P(arrive without depletion) route {s['route_arrival_probability']:.3f}, "
        f"legs {legs}; energy margin {100 * s['energy_margin']:.1f} %"
    )


def _skip_all_pairs(
    names: list[str], n_stations: int, asked_all: bool
) -> tuple[list[str], dict[str, str]]:
    """Leave the all-pairs planners out of ``--planner all`` on large networks."""
    from skyroute.planners import ALL_PAIRS_PLANNERS

    if n_stations <= MAX_ALL_PAIRS_STATIONS:
        return names, {}
    skipped = {}
    for name in names:
        if name in ALL_PAIRS_PLANNERS:
            if asked_all:
                skipped[name] = (
                    f"{name} skipped: it computes all pairs (O(n^3)) and the network has "
                    f"{n_stations} stations, above {MAX_ALL_PAIRS_STATIONS}; ask for it alone "
                    f"with --planner {name} to run it anyway"
                )
            else:
                click.echo(
                    f"note: {name} computes all pairs (O(n^3)) of {n_stations} stations: this "
                    "may take minutes",
                    err=True,
                )
    return [n for n in names if n not in skipped], skipped


@contextmanager
def _progress(total: int) -> Iterator[Callable[[str], None]]:
    """A spinner naming the planner at work (on a terminal only)."""
    from rich.console import Console

    console = Console(file=sys.stderr)
    if not console.is_terminal:
        yield lambda name: None
        return
    with console.status("planning") as status:
        done = [0]

        def step(name: str) -> None:
            done[0] += 1
            status.update(f"planning with {name} ({done[0]}/{total})")

        yield step


def _print_plans(plans: list[Any], capacity_j: float, skipped: dict[str, str]) -> None:
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    table = Table(title="plans", show_lines=False)
    for col in (
        "planner",
        "status",
        "delivery [h:mm:ss]",
        "energy [Wh]",
        "energy [% battery]",
        "stops [count]",
        "route [station ids]",
        "proven optimal",
        "compute [ms]",
    ):
        # Text, not a markup string: rich would read "[Wh]" as a style tag and drop it.
        table.add_column(Text(col), overflow="fold")
    for p in plans:
        table.add_row(
            p.planner,
            p.status if p.delivered else f"{p.status}: {p.reason}",
            _fmt_time(p.delivery_time_s),
            f"{p.energy_j / 3600:.1f}" if p.delivered else "-",
            f"{100 * p.energy_j / capacity_j:.0f}" if p.delivered else "-",
            str(p.n_stops),
            " ".join(p.route),
            {True: "yes", False: "no", None: "-"}[p.proven_optimal],
            f"{p.compute_ms:.2f}",
        )
    for name in skipped:
        table.add_row(name, "skipped: network too large for all-pairs", "-", "-", "-", "-", "",
                      "-")
    Console(file=sys.stdout, width=180).print(table)
