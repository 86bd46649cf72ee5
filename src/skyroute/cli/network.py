"""``skyroute network ...``: inspect, price, draw, generate and build skyway networks."""

from __future__ import annotations

import csv
import io
import json
from typing import Any

import click
import numpy as np

from skyroute.cli._errors import ErrorGroup
from skyroute.cli._options import (
    IMAGE_SUFFIXES,
    _emit,
    _load,
    drone_options,
    file_options,
    make_drone,
    network_option,
    output_file,
    overwrite_option,
    wind_options,
)
from skyroute.cli._types import SEED, Finite
from skyroute.errors import ValidationError
from skyroute.io.geojson import save_network
from skyroute.io.osm import DEFAULT_STOREY_HEIGHT_M, DEFAULT_ZONE_CATEGORIES, ZONE_CATEGORIES
from skyroute.io.osm_network import DEFAULT_MIN_SPACING_M, DEFAULT_PADS
from skyroute.model.bounds import (
    LOS_RANGE_M,
    MAX_PADS_PER_STATION,
    MAX_STATIONS,
    MIN_STATION_SPACING_M,
)
from skyroute.model.network import DEFAULT_CLEARANCE_M, DEFAULT_LOS_RANGE_M


@click.group(cls=ErrorGroup)
def network() -> None:
    """Inspect, draw, generate and build skyway networks."""


@network.command("info")
@network_option
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def network_info(network_path: str | None, as_json: bool) -> None:
    """Stations, pads, no-fly zones, segments, components and mean out-degree."""
    net = _load(network_path)
    comps = net.components()
    info = {
        "name": net.name,
        "stations": net.n_stations,
        "pads": int(net.pads.sum()),
        "no_fly_zones": len(net.zones),
        "segments": net.n_segments,
        "components": len(comps),
        "component_sizes": [len(c) for c in comps],
        "mean_out_degree": round(net.mean_out_degree, 3),
        "los_range_m": net.los_range_m,
        "clearance_m": net.clearance_m,
    }
    banded = [z.name for z in net.zones if not z.limits.unlimited]
    timed = [z.name for z in net.zones if z.applicability]
    if banded or timed or net.cruise_altitude_m is not None:
        info["zones_with_vertical_limits"] = banded
        info["zones_with_time_windows"] = timed
        info["cruise_altitude_m"] = net.cruise_altitude_m
        info["ground_elevation_m"] = net.ground_elevation_m
    if as_json:
        click.echo(json.dumps(info, indent=2))
        return
    for key, value in info.items():
        if key == "component_sizes" and len(comps) == 1:
            continue
        if key.startswith("zones_with_"):
            continue  # listed zone by zone below
        click.echo(f"{key:>16}: {value}")
    for z in net.zones:
        if not z.limits.unlimited or z.applicability:
            window = ", time windows (treated as always active)" if z.applicability else ""
            click.echo(f"zone {z.name!r}: {z.limits.describe()}{window}")
    if len(comps) > 1:
        small = [net.ids[c[0]] for c in comps[1:6]]
        click.echo(
            f"warning: the network is disconnected; e.g. {', '.join(small)} cannot reach "
            "the largest component",
            err=True,
        )


@network.command("segments")
@network_option
@drone_options
@click.option("--payload-kg", type=Finite(0.0), required=True, help="Payload [kg].")
@wind_options
@click.option("--csv", "as_csv", is_flag=True, help="Print CSV instead of the table.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of the table.")
@click.option("--out", default=None, metavar="FILE", help="Write to FILE instead of stdout.")
@overwrite_option
def network_segments(
    network_path: str | None,
    drone: str,
    energy_model: str | None,
    distance_scale: float,
    payload_kg: float,
    wind_speed: float | None,
    wind_from: float | None,
    as_csv: bool,
    as_json: bool,
    out: str | None,
    overwrite: bool,
) -> None:
    """One row per directed segment: length, heading, relative wind, time and energy.

    \b
    Prints a table by default, or --csv / --json with the columns
    from, to          station ids
    length_m          flown length (times --distance-scale) [m]
    heading_deg       direction flown, degrees clockwise from north (as --wind-from)
    relative_wind_deg wind relative to the heading: 0 tailwind, +-180 headwind, +-90 cross
    time_s, energy_j  flight time [s] and energy [J]; empty/null where the wind forbids it
    """
    from skyroute.model.pricing import price_segments
    from skyroute.model.wind import ConstantWind

    if as_csv and as_json:
        raise click.UsageError("choose one output format: --csv or --json (or neither: a table)")
    fmt = "csv" if as_csv else "json" if as_json else "table"
    output_file(out, overwrite)
    net = _load(network_path, distance_scale)
    spec = make_drone(drone, energy_model)
    wind = ConstantWind(wind_speed or 0.0, wind_from or 0.0)
    from skyroute.model.request import validate_payload

    validate_payload(payload_kg, spec)
    seg = net.segments
    prices = price_segments(
        spec, net.length_m, seg.heading_rad, seg.climb_m, payload_kg, wind.speed_mps, wind.from_deg
    )
    # Compass bearing (clockwise from north), the convention of --wind-from; the model's
    # heading beta is counter-clockwise from east.
    heading_deg = np.mod(90.0 - np.degrees(seg.heading_rad), 360.0)
    rows = [
        {
            "from": net.ids[int(seg.src[k])],
            "to": net.ids[int(seg.dst[k])],
            "length_m": round(float(net.length_m[k]), 3),
            "heading_deg": round(float(heading_deg[k]), 3),
            "relative_wind_deg": round(float(prices.relative_wind_deg[k]), 3),
            "time_s": float(prices.time_s[k]) if prices.feasible[k] else None,
            "energy_j": float(prices.energy_j[k]) if prices.feasible[k] else None,
        }
        for k in range(net.n_segments)
    ]
    if fmt == "json":
        _emit(json.dumps(rows, indent=1) + "\n", out, overwrite)
        return
    if fmt == "table":
        _emit(_segments_table(rows), out, overwrite)
        return
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["from", "to"])
    writer.writeheader()
    for row in rows:
        writer.writerow(
            {
                k: ("" if v is None else (f"{v:.6g}" if isinstance(v, float) else v))
                for k, v in row.items()
            }
        )
    _emit(buf.getvalue(), out, overwrite)


def _segments_table(rows: list[dict[str, Any]]) -> str:
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    table = Table(title=f"{len(rows)} directed segments", box=None)
    heads = (
        "from",
        "to",
        "length [km]",
        "heading [deg from N]",
        "rel. wind [deg]",
        "time [min]",
        "energy [Wh]",
    )
    for h in heads:
        table.add_column(Text(h), justify="left" if h in ("from", "to") else "right")
    for r in rows:
        ok = r["time_s"] is not None
        table.add_row(
            r["from"],
            r["to"],
            f"{r['length_m'] / 1000:.3f}",
            f"{r['heading_deg']:.1f}",
            f"{r['relative_wind_deg']:+.1f}",
            f"{r['time_s'] / 60:.2f}" if ok else "infeasible",
            f"{r['energy_j'] / 3600:.2f}" if ok else "-",
        )
    buf = io.StringIO()
    Console(file=buf, width=120, no_color=True, highlight=False).print(table)
    return buf.getvalue()


@network.command("map")
@network_option
@click.option("--out", required=True, metavar="FILE.png", help="PNG file to write.")
@overwrite_option
def network_map_cmd(network_path: str | None, out: str, overwrite: bool) -> None:
    """Draw the network: stations sized by pads, no-fly zones, segments."""
    from skyroute.viz.maps import network_map

    output_file(out, overwrite, suffixes=IMAGE_SUFFIXES)
    net = _load(network_path)
    network_map(net, out)
    click.echo(f"wrote {out}")


@network.command("generate")
@click.option(
    "--stations",
    type=click.IntRange(2, MAX_STATIONS),
    required=True,
    help=f"Number of stations (2 to {MAX_STATIONS}).",
)
@click.option("--seed", type=SEED, required=True, help="Random seed (0 to 2**63 - 1).")
@click.option(
    "--los-range-m",
    type=Finite(*LOS_RANGE_M),
    default=1000.0,
    show_default=True,
    help=f"Line-of-sight range [m] ({LOS_RANGE_M[0]:g} to {LOS_RANGE_M[1]:g}).",
)
@click.option("--out", required=True, metavar="FILE.geojson", help="GeoJSON file to write.")
@overwrite_option
def network_generate(
    stations: int, seed: int, los_range_m: float, out: str, overwrite: bool
) -> None:
    """Generate a seeded synthetic city-like network of exactly --stations stations."""
    from skyroute.model.synthetic import synthetic_network

    output_file(out, overwrite, suffixes=(".geojson", ".json"))
    net = synthetic_network(stations, seed, los_range_m=los_range_m)
    save_network(net, out, exclusive=not overwrite)
    click.echo(
        f"wrote {out}: {net.n_stations} stations, {len(net.zones)} no-fly zones, "
        f"{net.n_segments} segments (mean out-degree {net.mean_out_degree:.1f})"
    )


def _bbox(value: str | None) -> tuple[float, float, float, float] | None:
    if value is None:
        return None
    parts = value.split(",")
    try:
        w, s, e, n = (float(p) for p in parts)
    except ValueError:
        raise ValidationError(f"bbox: got {value!r}, expected four numbers W,S,E,N [deg]") from None
    return w, s, e, n


@network.command("build")
@click.option("--osm", "osm_path", required=True, metavar="FILE", help=".osm.pbf or .osm file.")
@click.option("--bbox", default=None, metavar="W,S,E,N", help="Area to keep [deg].")
@click.option(
    "--zones",
    "zone_files",
    multiple=True,
    metavar="FILE",
    help="UAS-zone file (ED-269 JSON or GeoJSON); several may follow one --zones.",
)
@click.option(
    "--osm-zones",
    default=",".join(DEFAULT_ZONE_CATEGORIES),
    show_default=True,
    help=f"OSM no-fly categories, comma separated, or 'none' ({', '.join(ZONE_CATEGORIES)}).",
)
@click.option(
    "--stations",
    type=click.IntRange(1, MAX_STATIONS),
    default=None,
    help="Most stations to place (default: until every building is covered).",
)
@click.option(
    "--min-height-m",
    type=Finite(0.0, 1000.0),
    default=0.0,
    show_default=True,
    help="Lowest rooftop a station may use [m].",
)
@click.option(
    "--pads-per-station",
    type=click.IntRange(1, MAX_PADS_PER_STATION),
    default=DEFAULT_PADS,
    show_default=True,
    help="Recharging pads of every station.",
)
@click.option(
    "--los-range-m",
    type=Finite(*LOS_RANGE_M),
    default=DEFAULT_LOS_RANGE_M,
    show_default=True,
    help="Line-of-sight range [m].",
)
@click.option(
    "--clearance-m",
    type=Finite(0.0, 10_000.0),
    default=DEFAULT_CLEARANCE_M,
    show_default=True,
    help="Clearance around no-fly zones (sideways) and buildings (sideways, above and "
    "below) [m].",
)
@click.option(
    "--cruise-altitude-m",
    type=Finite(0.0, 9000.0),
    default=None,
    help="Altitude segments fly at [m above ground] (default: rooftop to rooftop).",
)
@click.option(
    "--coverage-radius-m",
    type=Finite(0.0, 100_000.0, low_open=True),
    default=None,
    help="Service radius of a station [m] (default: half the line-of-sight range).",
)
@click.option(
    "--min-spacing-m",
    type=Finite(MIN_STATION_SPACING_M, 100_000.0),
    default=DEFAULT_MIN_SPACING_M,
    show_default=True,
    help="Smallest distance between two stations [m].",
)
@click.option(
    "--ground-elevation-m",
    type=Finite(-500.0, 9000.0),
    default=None,
    help="Ground height above mean sea level [m] (needed for AMSL zone limits).",
)
@click.option(
    "--storey-height-m",
    type=Finite(0.5, 20.0),
    default=DEFAULT_STOREY_HEIGHT_M,
    show_default=True,
    help="Height of one storey for buildings known by building:levels [m].",
)
@click.option(
    "--unknown-height-m",
    type=Finite(0.0, 1000.0),
    default=None,
    help="Obstacle height of a building without a known height [m] (default: the median "
    "of the known heights).",
)
@click.option(
    "--no-building-obstacles",
    is_flag=True,
    help="Let segments pass through buildings (only zones cut them; for comparison).",
)
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the siting's ties.")
@click.option("--name", default=None, help="Network name (default: the OSM file's name).")
@click.option("--json", "as_json", is_flag=True, help="Print the build report as JSON.")
@click.option("--out", required=True, metavar="FILE.geojson", help="GeoJSON file to write.")
@overwrite_option
@click.argument("more_zone_files", nargs=-1, metavar="[ZONES_FILE]...")
def network_build(
    osm_path: str,
    bbox: str | None,
    zone_files: tuple[str, ...],
    more_zone_files: tuple[str, ...],
    osm_zones: str,
    stations: int | None,
    min_height_m: float,
    pads_per_station: int,
    los_range_m: float,
    clearance_m: float,
    cruise_altitude_m: float | None,
    coverage_radius_m: float | None,
    min_spacing_m: float,
    ground_elevation_m: float | None,
    storey_height_m: float,
    unknown_height_m: float | None,
    no_building_obstacles: bool,
    seed: int,
    name: str | None,
    as_json: bool,
    out: str,
    overwrite: bool,
) -> None:
    """Build a network from OpenStreetMap buildings and UAS-zone files.

    Stations go on rooftops with a known height, chosen by greedy maximum coverage of the
    buildings; no-fly zones come from OSM features (aerodromes, heliports, military sites,
    prisons by default) and from the --zones files, with their vertical limits. Every
    building is an obstacle: a segment is kept only if its flown path clears each one by
    --clearance-m (the stations' own buildings excepted).
    """
    from skyroute.io.osm_network import OsmBuildOptions, build_osm_network, build_report

    output_file(out, overwrite, suffixes=(".geojson", ".json"))
    cats = tuple(c.strip() for c in osm_zones.split(",") if c.strip() and c.strip() != "none")
    options = OsmBuildOptions(
        bbox=_bbox(bbox),
        stations=stations,
        min_height_m=min_height_m,
        pads_per_station=pads_per_station,
        los_range_m=los_range_m,
        clearance_m=clearance_m,
        cruise_altitude_m=cruise_altitude_m,
        coverage_radius_m=coverage_radius_m,
        min_spacing_m=min_spacing_m,
        ground_elevation_m=ground_elevation_m,
        storey_height_m=storey_height_m,
        zone_categories=cats,
        seed=seed,
        name=name,
        building_obstacles=not no_building_obstacles,
        unknown_height_m=unknown_height_m,
    )
    # "--zones a.json b.json": click gives the first to --zones, the rest as arguments.
    zones = (*zone_files, *more_zone_files)
    named = [("--zones", path, "a UAS-zone file (ED-269 JSON or GeoJSON)") for path in zones]
    with file_options(("--osm", osm_path, "an OpenStreetMap file (.osm.pbf or .osm)"), *named):
        built = build_osm_network(osm_path, zones, options)
    save_network(built.network, out, exclusive=not overwrite)
    report = build_report(built)
    report["out"] = out
    if as_json:
        click.echo(json.dumps(report, indent=2))
        return
    for line in report["lines"]:
        click.echo(line)
    click.echo(f"wrote {out}")
