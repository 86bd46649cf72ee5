"""Shared input of ``skyroute export bluesky`` and ``skyroute crosscheck bluesky``: plans from a
plan file or an experiment folder, with the network and wind they were made with."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from skyroute.cli._options import NETWORK_FILE, WIND_FILE, file_options
from skyroute.cli._types import Finite
from skyroute.errors import ValidationError
from skyroute.io.bluesky import (
    CRUISE_CLEARANCE_M,
    MAX_CRUISE_ALTITUDE_M,
    MIN_CRUISE_CLEARANCE_M,
    SEPARATION_M,
    VERTICAL_SEPARATION_M,
    ExportSettings,
)
from skyroute.io.geojson import load_network
from skyroute.io.plans_json import (
    file_sha256,
    load_plans_json,
    network_source,
    read_context,
    refuse,
)
from skyroute.model.levels import DEFAULT_LEVEL_SPACING_M, levelled
from skyroute.model.network import Network
from skyroute.model.wind import ConstantWind, Wind, WindSeries

PLAN_FILE = "a plan file written by 'skyroute plan --json'"
"""What the ``PLAN.json`` argument expects, in words."""


def plan_file_options(f: Callable[..., Any]) -> Callable[..., Any]:
    """Network, distance scale and wind a plan file was made with, and the planner to pick."""
    options = [
        click.option(
            "--network",
            "network_path",
            default=None,
            metavar="FILE",
            help="Network the plans were made on (default: the one the plan file records, "
            "else sydney-cbd; experiments: their own).",
        ),
        click.option(
            "--distance-scale",
            type=float,
            default=None,
            help="Distance scale of the plans [plan files: the one they record, else 1; "
            "experiments: their own].",
        ),
        click.option("--wind-speed", type=float, default=None, help="Wind speed [m/s] [0]."),
        click.option(
            "--wind-from", type=float, default=None, help="Direction the wind blows FROM [deg] [0]."
        ),
        click.option(
            "--wind-file", default=None, metavar="FILE.csv", help="Piecewise-constant wind series."
        ),
        click.option(
            "--planner",
            "planner_name",
            default=None,
            help="Fly only this planner's plans (needed for export when several are present).",
        ),
        click.option(
            "--cruise-altitude-m",
            type=Finite(),
            default=None,
            help="Altitude flown [m] [the network's cruise altitude, else highest rooftop + "
            f"{CRUISE_CLEARANCE_M:g} m]; never inside a crossed zone's band. Every "
            "station is overflown at it, so it must clear the highest rooftop by at least "
            f"{MIN_CRUISE_CLEARANCE_M:g} m (altitude-hold error plus the drone's height); at "
            f"most {MAX_CRUISE_ALTITUDE_M:g} m (the ISA troposphere of the airspeed "
            "conversion).",
        ),
        click.option(
            "--separation-m",
            type=float,
            default=SEPARATION_M,
            show_default=True,
            help="Horizontal separation minimum [m].",
        ),
        click.option(
            "--vertical-separation-m",
            type=float,
            default=VERTICAL_SEPARATION_M,
            show_default=True,
            help="Vertical separation minimum [m].",
        ),
        click.option(
            "--bank-deg",
            type=float,
            default=None,
            help="Bank limit of the turns at fly-through stations; sets the turn speed [deg] "
            "[25, BlueSky's default].",
        ),
    ]
    for option in reversed(options):
        f = option(f)
    return f


def load_input(
    source: Path,
    experiment: bool,
    network_path: str | None,
    distance_scale: float | None,
    wind_speed: float | None,
    wind_from: float | None,
    wind_file: str | None,
    planner_name: str | None,
) -> tuple[list[dict[str, Any]], Network, Wind, str | None]:
    """Plans (filtered to ``planner_name``), the network at their scale, their wind and drone.

    A plan file that records its context (:mod:`skyroute.io.plans_json`) gives the network,
    distance scale and wind itself; an option that disagrees with it is refused. An error
    about a file names the option (or argument) that gave it. The drone is the catalogue
    name the plans were made with, or None when unknown (an experiment's own drone).
    """
    drone: str | None = None
    if experiment:
        from skyroute.simulation.plans_file import read_plans

        if wind_speed is not None or wind_from is not None or wind_file is not None:
            raise click.UsageError("an experiment folder carries its own wind; drop --wind-*")
        if distance_scale is not None:
            raise click.UsageError("an experiment folder carries its own --distance-scale")
        data = read_plans(source)
        cfg = data.config
        if cfg.get("wind_sweep"):
            raise ValidationError(
                "wind_sweep: the experiment gives each request its own wind; BlueSky flies one "
                "wind field for all, so sweep experiments cannot be exported"
            )
        with file_options(("--network", network_path, NETWORK_FILE)):
            net = load_network(network_path if network_path is not None else cfg.get("network"))
        drone = str(cfg["drone"]) if isinstance(cfg.get("drone"), str) else None
        net = net.scaled(data.distance_scale)
        levels = (cfg.get("levels"), cfg.get("level_spacing_m", DEFAULT_LEVEL_SPACING_M))
        wind: Wind = ConstantWind(float(cfg["wind_speed_mps"]), float(cfg["wind_from_deg"]))
        by_planner = data.plans
        plans = [p for group in by_planner.values() for p in group]
    else:
        if wind_file is not None and (wind_speed is not None or wind_from is not None):
            raise click.UsageError("--wind-file and --wind-speed/--wind-from exclude each other")
        with file_options(("PLAN.json", source, PLAN_FILE)):
            plans = load_plans_json(source)
        context = read_context(plans, str(source))
        if context is not None:
            network_path, distance_scale, wind_speed, wind_from, wind_file = _from_context(
                context, str(source), network_path, distance_scale, wind_speed, wind_from,
                wind_file,
            )
            drone = context.get("drone") if isinstance(context.get("drone"), str) else None
        with file_options(
            ("--network", network_path, NETWORK_FILE), ("--wind-file", wind_file, WIND_FILE)
        ):
            net = load_network(network_path)
            wind = (
                WindSeries.from_csv(wind_file)
                if wind_file
                else ConstantWind(wind_speed or 0.0, wind_from or 0.0)
            )
        scale = 1.0 if distance_scale is None else distance_scale
        net = net.scaled(scale) if scale != 1.0 else net
        planned = context.get("levels") if context is not None else None
        levels = (
            (planned.get("count"), planned.get("spacing_m", DEFAULT_LEVEL_SPACING_M))
            if isinstance(planned, dict)
            else (None, DEFAULT_LEVEL_SPACING_M)
        )
    # the network as the plans flew it, with their flight levels (checked by FlightLevels,
    # which names a bad count or spacing)
    net = levelled(net, *levels)
    names = sorted({str(p.get("planner")) for p in plans})
    if planner_name is not None:
        if planner_name not in names:
            raise ValidationError(
                f"planner: got {planner_name!r}, expected one of the planners in "
                f"{source}: {', '.join(names)}"
            )
        plans = [p for p in plans if p.get("planner") == planner_name]
    return plans, net, wind, drone


def _from_context(
    context: dict[str, Any],
    label: str,
    network_path: str | None,
    distance_scale: float | None,
    wind_speed: float | None,
    wind_from: float | None,
    wind_file: str | None,
) -> tuple[str | None, float, float | None, float | None, str | None]:
    """Network, scale and wind of a plan file's context, refusing options that disagree."""
    planned_net = context["network"]
    name, where, digest = (planned_net.get(k) for k in ("name", "source", "sha256"))
    described = f"network {name!r} ({Path(str(where)).name}, sha256 {str(digest)[:12]})"
    if network_path is not None:
        given_digest = _digest_or_none(network_path, network=True)
        if given_digest is not None and given_digest != digest:
            raise refuse(
                "--network",
                f"{Path(network_path).name} (sha256 {given_digest[:12]})",
                described,
                label,
            )
    else:
        network_path = str(where) if where is not None else None
        found = _digest_or_none(network_path, network=True)
        if found != digest:
            raise ValidationError(
                f"--network: {label} was planned on {described}, which "
                + ("is no longer there" if found is None else "has changed since")
                + "; give that network with --network"
            )
    scale = float(context["distance_scale"])
    if distance_scale is not None and distance_scale != scale:
        raise refuse("--distance-scale", f"{distance_scale:g}", f"distance scale {scale:g}", label)
    wind = context["wind"]
    if "file" in wind:
        if wind_speed is not None or wind_from is not None:
            raise refuse(
                "--wind-speed/--wind-from",
                f"{wind_speed} m/s from {wind_from} deg",
                f"the wind file {Path(str(wind['file'])).name}",
                label,
            )
        if wind_file is not None:
            given = file_sha256(wind_file)
            if given != wind.get("sha256"):
                raise refuse(
                    "--wind-file",
                    f"{Path(wind_file).name} (sha256 {given[:12]})",
                    f"the wind file {Path(str(wind['file'])).name} "
                    f"(sha256 {str(wind.get('sha256'))[:12]})",
                    label,
                )
        else:
            wind_file = str(wind["file"])
            found = _digest_or_none(wind_file, network=False)
            if found != wind.get("sha256"):
                raise ValidationError(
                    f"--wind-file: {label} was planned with the wind file {wind_file}, which "
                    + ("is no longer there" if found is None else "has changed since")
                    + "; give that file with --wind-file"
                )
        return network_path, scale, None, None, wind_file
    speed, frm = float(wind.get("speed_mps", 0.0)), float(wind.get("from_deg", 0.0))
    if wind_file is not None:
        raise refuse(
            "--wind-file", wind_file, f"a constant wind of {speed:g} m/s from {frm:g} deg", label
        )
    if wind_speed is not None and wind_speed != speed:
        raise refuse("--wind-speed", f"{wind_speed:g} m/s", f"{speed:g} m/s", label)
    if wind_from is not None and wind_from != frm:
        raise refuse("--wind-from", f"{wind_from:g} deg", f"{frm:g} deg", label)
    return network_path, scale, speed, frm, None


def _digest_or_none(path: str | None, network: bool) -> str | None:
    """The content hash of a network (or other file), None if it cannot be read."""
    try:
        return network_source(path)[1] if network else file_sha256(str(path))
    except (ValidationError, OSError):
        return None


def settings_from(
    cruise_altitude_m: float | None,
    separation_m: float,
    vertical_separation_m: float,
    bank_deg: float | None,
    drone: str | None = None,
) -> ExportSettings:
    """Export settings from the command-line options and the plans' drone."""
    return ExportSettings(
        cruise_altitude_m=cruise_altitude_m,
        separation_m=separation_m,
        vertical_separation_m=vertical_separation_m,
        bank_deg=bank_deg,
        drone=drone,
    )
