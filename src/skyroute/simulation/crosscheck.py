"""Cross-check plans in BlueSky: fly them headless and compare the timings, list the conflicts.

:func:`crosscheck` exports each planner's delivered plans as one BlueSky scenario
(:func:`skyroute.io.bluesky.build_scenario`), flies it in a separate BlueSky process in fast
time (:mod:`skyroute.simulation._bluesky_driver`), and reads back when each aircraft passed each
waypoint and which pairs lost separation. Each leg's BlueSky duration (its waypoint passage
minus the previous one, or minus the aircraft's creation for a run's first leg) is compared
with the planned one; the relative error is ``(BlueSky - skyroute) / skyroute``.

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
from skyroute.model.network import Network
from skyroute.model.wind import Wind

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

    @property
    def relative_error(self) -> float:
        """``(flown - planned) / planned`` (NaN if not flown)."""
        return (self.flown_s - self.planned_s) / self.planned_s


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
    """

    planner: str
    scenario: Scenario
    legs: tuple[LegCheck, ...]
    losses: tuple[LossOfSeparation, ...]
    deliveries: int
    log: dict[str, Any]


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
    for a in scenario.aircraft:
        rec = flown.get(a.callsign, {})
        crossings = {int(k): (t, x) for k, t, x in rec.get("crossings", [])}
        times = [float(rec.get("created_s", math.nan))]
        for k in range(1, len(a.waypoints)):
            times.append(crossings.get(k, (math.nan, math.nan))[0])
        for k, leg in enumerate(a.legs):
            start, end = times[k], times[k + 1]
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
            )
        )
    return out
