"""Cross-check plans in BlueSky: fly them headless and compare the timings, list the conflicts.

:func:`crosscheck` exports each planner's delivered plans as one BlueSky scenario
(:func:`skyroute.io.bluesky.build_scenario`), flies it in a separate BlueSky process in fast
time (:mod:`skyroute.simulation._bluesky_driver`), and reads back when each aircraft passed each
waypoint and which pairs lost separation. Each leg's BlueSky duration (its waypoint passage
minus the previous one, or minus the end of the vertical take-off for a run's first leg) is
compared with the planned one; the relative error is ``(BlueSky - skyroute) / skyroute``.
What BlueSky flies that skyroute's times leave out is given per leg, so the error can be
split by cause (:func:`causes`): the leg's length in BlueSky's geodesy against the plan's
(``geodesy``), and the time the speed changes at BlueSky's rotorcraft acceleration cost
(``speed_change_s``: from standstill after a take-off, down to a turn speed and back at a
fly-through station, down to the approach speed before a landing). The vertical phases
(``RunCheck``) are compared with the drone model's take-off and landing durations.

Requires the ``bluesky-simulator`` package (``pip install 'skyroute[bluesky]'``).
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from skyroute.errors import SkyrouteError, ValidationError
from skyroute.io.bluesky import Airborne, ExportSettings, Scenario, build_scenario
from skyroute.io.bluesky_checks import vertical_limits
from skyroute.io.bluesky_profile import speed_change_time_s, turn_exit_m
from skyroute.io.bluesky_render import leg_speeds, turn_deg
from skyroute.model.drones import TAKEOFF_LANDING_HOVER_S
from skyroute.model.network import Network
from skyroute.model.wind import Wind

EARTH_RADIUS_M = 6371008.8
"""Mean Earth radius [m] (offsets of a landing from its station)."""
DEFAULT_DT_S = 0.05
"""BlueSky time step [s] (its own default)."""


class BlueSkyUnavailable(SkyrouteError):
    """The ``bluesky-simulator`` package is not installed."""


class BlueSkyFailed(SkyrouteError):
    """BlueSky stopped with an error or rejected a scenario command."""


def bluesky_available() -> bool:
    """True if ``bluesky-simulator`` can be imported."""
    return importlib.util.find_spec("bluesky") is not None


def default_workdir() -> Path:
    """BlueSky's working folder (its navigation-data cache lives there).

    ``$SKYROUTE_BLUESKY_WORKDIR`` if set, else ``$XDG_CACHE_HOME/skyroute/bluesky`` (or
    ``~/.cache/skyroute/bluesky``).
    """
    env = os.environ.get("SKYROUTE_BLUESKY_WORKDIR")
    if env:
        return Path(env)
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "skyroute" / "bluesky"


@dataclass(frozen=True, slots=True)
class LegCheck:
    """One leg, planned and flown.

    Attributes
    ----------
    planner, request, callsign
        Whose leg, and the BlueSky aircraft that flew it.
    origin, target
        Station ids.
    planned_s, flown_s
        Leg duration in skyroute and in BlueSky [s] (``flown_s`` NaN if never completed).
    planned_arrival_s, flown_arrival_s
        Arrival at ``target``, relative to the scenario start [s].
    cross_track_m
        Distance from the station when BlueSky's aircraft crossed its plane [m].
    takes_off, after_turn
        The leg starts with a take-off / at a fly-through station (its turn ``turn_deg``
        [deg], 0 after a take-off).
    geodesy
        ``(BlueSky's length - planned length) / planned length`` of the leg.
    speed_change_s
        Time [s] the leg's speed changes at BlueSky's acceleration add to it.
    """

    planner: str
    request: str
    callsign: str
    origin: str
    target: str
    planned_s: float
    flown_s: float
    planned_arrival_s: float
    flown_arrival_s: float
    cross_track_m: float
    takes_off: bool = False
    after_turn: bool = False
    turn_deg: float = 0.0
    geodesy: float = 0.0
    speed_change_s: float = 0.0

    @property
    def relative_error(self) -> float:
        """``(flown - planned) / planned`` (NaN if not flown)."""
        return (self.flown_s - self.planned_s) / self.planned_s

    @property
    def residual_error(self) -> float:
        """The relative error less the leg's geodesy and speed changes."""
        expected = self.planned_s * (1.0 + self.geodesy) + self.speed_change_s
        return (self.flown_s - expected) / self.planned_s


@dataclass(frozen=True, slots=True)
class RunCheck:
    """The vertical phases of one airborne run in BlueSky.

    Attributes
    ----------
    callsign, planner, request
        The aircraft and whose plan it flies.
    takeoff_s, landing_s
        Flown: creation to cruise altitude; passage of the last station to deletion on its
        rooftop (stop and descent) [s] (NaN if not flown).
    takeoff_model_s, landing_model_s
        The same from the drone model: :data:`~skyroute.model.drones.TAKEOFF_LANDING_HOVER_S`,
        longer where the BlueSky type's vertical-speed limit does not allow it [s].
    climb_drift_m
        Largest horizontal distance from the pad during the climb [m].
    landing_offset_m
        Horizontal distance from the last station when deleted on its rooftop [m].
    landed_altitude_m, roof_m
        Altitude of its last position, and the rooftop's [m].
    first_altitude_m, first_ground_mps
        Altitude [m] and ground speed [m/s] at its first step after creation.
    """

    callsign: str
    planner: str
    request: str
    takeoff_s: float
    landing_s: float
    takeoff_model_s: float
    landing_model_s: float
    climb_drift_m: float
    landing_offset_m: float
    landed_altitude_m: float
    roof_m: float
    first_altitude_m: float = math.nan
    first_ground_mps: float = math.nan


@dataclass(frozen=True, slots=True)
class LossOfSeparation:
    """A pair of aircraft inside each other's protected zone in BlueSky.

    Attributes
    ----------
    planner
        Fleet.
    request_a, request_b
        Requests of the two aircraft.
    callsign_a, callsign_b
        BlueSky aircraft.
    start_s, end_s
        When it started and ended, relative to the scenario start [s].
    min_distance_m
        Closest horizontal distance seen [m].
    """

    planner: str
    request_a: str
    request_b: str
    callsign_a: str
    callsign_b: str
    start_s: float
    end_s: float
    min_distance_m: float


@dataclass(frozen=True)
class PlannerCheck:
    """One planner's fleet flown in BlueSky.

    Attributes
    ----------
    planner
        Name.
    scenario
        The scenario flown.
    legs
        Every leg, planned and flown.
    losses
        Losses of separation between two different plans of this planner (its fleet).
    deliveries
        Delivered plans flown.
    log
        BlueSky run log (steps, wall time, version, command errors).
    runs
        The vertical phases of each airborne run.
    """

    planner: str
    scenario: Scenario
    legs: tuple[LegCheck, ...]
    losses: tuple[LossOfSeparation, ...]
    deliveries: int
    log: dict[str, Any]
    runs: tuple[RunCheck, ...] = ()


def error_stats(legs: Sequence[LegCheck]) -> dict[str, float]:
    """Distribution of the legs' relative errors (fractions) and how many legs were flown."""
    err = np.array([leg.relative_error for leg in legs], dtype=np.float64)
    done = err[np.isfinite(err)]
    if done.size == 0:
        return {"legs": float(len(legs)), "flown": 0.0}
    a = np.abs(done)
    return {
        "legs": float(len(legs)),
        "flown": float(done.size),
        "mean": float(done.mean()),
        "mean_abs": float(a.mean()),
        "median_abs": float(np.median(a)),
        "p95_abs": float(np.percentile(a, 95)),
        "max_abs": float(a.max()),
    }


def causes(legs: Sequence[LegCheck], tolerance: float = 0.02) -> dict[str, dict[str, float]]:
    """The legs' relative errors split by cause, for first legs (after a take-off) and for
    legs after a fly-through station: per class the legs flown, the mean error, its mean
    geodesy share, its mean speed-change share (``speed_change_s / planned_s``), the mean
    and largest absolute residual (what is left), and how many legs are over
    ``tolerance``, in all and once geodesy and speed changes are taken out."""
    out: dict[str, dict[str, float]] = {}
    for name, pick in (("first", True), ("after_turn", False)):
        chosen = [leg for leg in legs if leg.takes_off == pick and math.isfinite(leg.flown_s)]
        if not chosen:
            continue
        err = np.array([leg.relative_error for leg in chosen])
        geo = np.array([leg.geodesy for leg in chosen])
        spd = np.array([leg.speed_change_s / leg.planned_s for leg in chosen])
        res = np.array([leg.residual_error for leg in chosen])
        out[name] = {
            "legs": float(len(chosen)),
            "mean": float(err.mean()),
            "max_abs": float(np.abs(err).max()),
            "geodesy": float(geo.mean()),
            "speed_change": float(spd.mean()),
            "residual_mean_abs": float(np.abs(res).mean()),
            "residual_max_abs": float(np.abs(res).max()),
            "over": float(np.sum(np.abs(err) > tolerance)),
            "residual_over": float(np.sum(np.abs(res) > tolerance)),
        }
    return out


def vertical_stats(runs: Sequence[RunCheck]) -> dict[str, float]:
    """Means of the flown and modelled vertical phases [s], how many runs landed (deleted on
    their rooftop) and the largest landing offset and climb drift [m]; empty if none."""
    if not runs:
        return {}
    landed = [r for r in runs if math.isfinite(r.landing_s)]
    lift = [r for r in runs if math.isfinite(r.takeoff_s)]

    def mean(values: list[float]) -> float:
        return float(np.mean(values)) if values else math.nan

    return {
        "runs": float(len(runs)),
        "landed": float(len(landed)),
        "takeoff_mean_s": mean([r.takeoff_s for r in lift]),
        "takeoff_model_mean_s": mean([r.takeoff_model_s for r in lift]),
        "takeoff_max_excess_s": max((r.takeoff_s - r.takeoff_model_s for r in lift),
                                    default=math.nan),
        "landing_mean_s": mean([r.landing_s for r in landed]),
        "landing_model_mean_s": mean([r.landing_model_s for r in landed]),
        "landing_max_excess_s": max((r.landing_s - r.landing_model_s for r in landed),
                                    default=math.nan),
        "landing_offset_max_m": max((r.landing_offset_m for r in landed), default=math.nan),
        "climb_drift_max_m": max((r.climb_drift_m for r in lift), default=math.nan),
    }


def run_bluesky(
    scenario: Scenario,
    workdir: Path | None = None,
    dt_s: float = DEFAULT_DT_S,
    timeout_s: float = 3600.0,
) -> dict[str, Any]:
    """Fly ``scenario`` in a headless BlueSky process; the driver's log.

    Raises
    ------
    BlueSkyUnavailable
        If ``bluesky-simulator`` is not installed.
    BlueSkyFailed
        If BlueSky fails or echoes a command error.
    """
    if not bluesky_available():
        raise BlueSkyUnavailable(
            "bluesky: the 'bluesky-simulator' package is not installed "
            "(pip install 'skyroute[bluesky]')"
        )
    if not math.isfinite(dt_s) or not 0.0 < dt_s <= 1.0:
        raise ValidationError(f"dt_s: got {dt_s!r}, expected a time step in (0, 1] s")
    wd = workdir or default_workdir()
    with tempfile.TemporaryDirectory(prefix="skyroute-bluesky-") as tmp:
        scn = Path(tmp) / "plans.scn"
        man = Path(tmp) / "manifest.json"
        out = Path(tmp) / "log.json"
        scn.write_text(scenario.text)
        man.write_text(json.dumps(scenario.manifest()))
        cmd = [
            sys.executable,
            "-m",
            "skyroute.simulation._bluesky_driver",
            str(scn),
            str(man),
            str(out),
            "--workdir",
            str(wd),
            "--dt",
            repr(dt_s),
        ]
        proc = subprocess.run(
            cmd, capture_output=True, text=True, timeout=timeout_s, cwd=tmp, check=False
        )
        if proc.returncode != 0 or not out.exists():
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-5:]
            raise BlueSkyFailed(f"BlueSky run failed (exit {proc.returncode}): {' | '.join(tail)}")
        log: dict[str, Any] = json.loads(out.read_text())
    if log["errors"]:
        raise BlueSkyFailed(f"BlueSky rejected scenario commands: {log['errors'][:3]}")
    return log


def same_fleet_pair(a: Airborne, b: Airborne) -> bool:
    """True if ``a`` and ``b`` fly two different plans of one planner's fleet.

    Plans of different planners are alternatives for the same requests, not one fleet
    (``skyroute plan --json`` writes one plan per planner for one request): their aircraft
    never share the sky, so a meeting between them is no loss of separation. The runs of one
    plan (one aircraft per take-off) are one drone and never meet themselves.
    """
    return a.planner == b.planner and a.request != b.request


def compare(
    scenario: Scenario, log: Mapping[str, Any]
) -> tuple[list[LegCheck], list[LossOfSeparation]]:
    """Planned vs flown legs, and losses of separation within each planner's fleet."""
    legs: list[LegCheck] = []
    flown = log["aircraft"]
    bank = scenario.settings.bank
    for a in scenario.aircraft:
        rec = flown.get(a.callsign, {})
        crossings = {int(k): (t, x) for k, t, x in rec.get("crossings", [])}
        times = [float(rec.get("cruise_s", math.nan))]
        for k in range(1, len(a.waypoints)):
            times.append(crossings.get(k, (math.nan, math.nan))[0])
        dist = rec.get("leg_dist_m") or [math.nan] * len(a.legs)
        speeds = leg_speeds(a, bank)
        for k, leg in enumerate(a.legs):
            start, end = times[k], times[k + 1]
            v0, v1 = speeds[k]
            shift = leg.tas_mps - leg.ground_mps  # airspeed above ground speed (headwind)
            g0 = max(v0 - shift, 0.5) if k else 0.0
            change = speed_change_time_s(leg.ground_mps, g0)
            change += speed_change_time_s(leg.ground_mps, max(v1 - shift, 0.5))
            if k and v0 < a.legs[k - 1].tas_mps - 0.05:  # the slow turn before accelerating
                exit_m = min(turn_exit_m(v0, bank), leg.length_m)
                change += exit_m / g0 - exit_m / leg.ground_mps
            legs.append(
                LegCheck(
                    planner=a.planner,
                    request=a.request,
                    callsign=a.callsign,
                    origin=leg.origin,
                    target=leg.target,
                    planned_s=leg.arrive_s - leg.depart_s,
                    flown_s=end - start,
                    planned_arrival_s=leg.arrive_s,
                    flown_arrival_s=end,
                    cross_track_m=crossings.get(k + 1, (math.nan, math.nan))[1],
                    takes_off=k == 0,
                    after_turn=k > 0,
                    turn_deg=(
                        turn_deg(a.legs[k - 1].track_rad, leg.track_rad) if k else 0.0
                    ),
                    geodesy=float(dist[k]) / leg.length_m - 1.0,
                    speed_change_s=change,
                )
            )
    owner = {a.callsign: a for a in scenario.aircraft}
    losses = []
    for ev in log["los"]:
        ac_a, ac_b = owner.get(ev["a"]), owner.get(ev["b"])
        if ac_a is None or ac_b is None or not same_fleet_pair(ac_a, ac_b):
            continue
        losses.append(
            LossOfSeparation(
                planner=ac_a.planner,
                request_a=ac_a.request,
                request_b=ac_b.request,
                callsign_a=ac_a.callsign,
                callsign_b=ac_b.callsign,
                start_s=float(ev["start_s"]),
                end_s=float(ev["end_s"]),
                min_distance_m=float(ev["min_dist_m"]),
            )
        )
    return legs, losses


def run_checks(scenario: Scenario, log: Mapping[str, Any]) -> list[RunCheck]:
    """The vertical phases of every airborne run, flown and as the drone model has them."""
    out = []
    up, down = vertical_limits(scenario.aircraft_type)
    t_model = TAKEOFF_LANDING_HOVER_S
    for a in scenario.aircraft:
        rec = log["aircraft"].get(a.callsign, {})
        first, last = a.waypoints[0], a.waypoints[-1]
        climb = a.legs[0].cruise_altitude_m - first.roof_m
        descent = a.legs[-1].cruise_altitude_m - last.roof_m
        crossings = {int(k): t for k, t, _ in rec.get("crossings", [])}
        passed = crossings.get(len(a.waypoints) - 1, math.nan)
        end = rec.get("last") or [math.nan] * 5
        begin = rec.get("first") or [math.nan] * 5
        offset = math.nan
        if math.isfinite(end[1]):
            dy = math.radians(end[1] - last.lat) * EARTH_RADIUS_M
            dx = math.radians(end[2] - last.lon) * math.cos(math.radians(last.lat)) * EARTH_RADIUS_M
            offset = math.hypot(dx, dy)
        out.append(
            RunCheck(
                callsign=a.callsign,
                planner=a.planner,
                request=a.request,
                takeoff_s=float(rec.get("cruise_s", math.nan)) - float(
                    rec.get("created_s", math.nan)
                ),
                landing_s=float(rec.get("deleted_s", math.nan)) - passed,
                takeoff_model_s=max(t_model, climb / up),
                landing_model_s=max(t_model, descent / down),
                climb_drift_m=float(rec.get("climb_drift_m", math.nan)),
                landing_offset_m=offset,
                landed_altitude_m=float(end[3]),
                roof_m=last.roof_m,
                first_altitude_m=float(begin[3]),
                first_ground_mps=float(begin[4]),
            )
        )
    return out


def crosscheck(
    plans: Sequence[Mapping[str, Any]],
    network: Network,
    wind: Wind,
    settings: ExportSettings | None = None,
    workdir: Path | None = None,
    dt_s: float = DEFAULT_DT_S,
) -> list[PlannerCheck]:
    """Fly every planner's delivered ``plans`` (``Plan.to_dict`` shape) in BlueSky and compare.

    Each planner's plans are one fleet; different planners' plans are alternatives for the
    same requests. All fleets fly in one scenario (one BlueSky process): with conflict
    resolution off, BlueSky's aircraft do not react to each other, so this is the same as one
    run per fleet; losses of separation are counted only between two plans of the same
    planner (:func:`same_fleet_pair`), per planner.
    """
    delivered = [p for p in plans if p.get("status") == "delivered"]
    if not delivered:
        raise ValidationError("plans: none is delivered, nothing to fly")
    scenario = build_scenario(delivered, network, wind, settings)
    log = run_bluesky(scenario, workdir, dt_s)
    legs, losses = compare(scenario, log)
    vertical = run_checks(scenario, log)
    meta = {k: v for k, v in log.items() if k not in ("aircraft", "los")}
    out = []
    for name in dict.fromkeys(str(p.get("planner")) for p in delivered):
        out.append(
            PlannerCheck(
                name,
                scenario,
                tuple(leg for leg in legs if leg.planner == name),
                tuple(x for x in losses if x.planner == name),
                sum(1 for p in delivered if p.get("planner") == name),
                meta,
                tuple(r for r in vertical if r.planner == name),
            )
        )
    return out
