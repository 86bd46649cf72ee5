"""Fly a BlueSky scenario headless and log what happened (run as its own process).

``python -m skyroute.simulation._bluesky_driver SCENARIO.scn MANIFEST.json OUT.json
--workdir DIR [--dt S]`` starts BlueSky as a detached simulation node (no networking, no GUI),
loads the scenario (``IC``) and steps it in fast time from Python until every scheduled
command has run and no aircraft is left. It writes to ``OUT.json``:

* for every aircraft of the manifest, its creation time, when it reached its first cruise
  altitude (the end of its vertical take-off), the time it crossed each of its waypoints (the
  instant its along-track position relative to the waypoint changes sign, the waypoint's
  plane across the inbound leg, interpolated linearly between steps; with the cross-track
  distance there), its deletion (once landed), its first and last samples
  ``[t, lat, lon, alt, ground speed]``; the lengths of its legs
  in BlueSky's own geodesy (``bluesky.tools.geo.qdrdist``), and the largest horizontal
  distance from its pad while it climbed;
* every loss of separation BlueSky's conflict detection reported (pair, start, end, closest
  horizontal distance seen);
* command errors BlueSky echoed.

BlueSky keeps its state in module globals, so one process flies one scenario; this is why the
cross-check runs it as a child process. When no aircraft is airborne the clock jumps to the next
scheduled command instead of stepping through idle time.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

EARTH_RADIUS_M = 6371008.8
"""Mean Earth radius [m] (local flat-earth offsets around a waypoint)."""


class _Track:
    """Waypoint crossings of one aircraft."""

    def __init__(self, waypoints: list[list[Any]], cruise_m: float) -> None:
        self.lat = np.array([float(w[1]) for w in waypoints])
        self.lon = np.array([float(w[2]) for w in waypoints])
        self.cruise_m = cruise_m
        self.next = 1
        self.created_s = math.nan
        self.deleted_s = math.nan
        self.cruise_s = math.nan
        self.climb_drift_m = 0.0
        self.last: list[float] = []
        self.first: list[float] = []
        self.crossings: list[list[float]] = []
        self.prev: tuple[float, float, float] | None = None  # (t, along, cross)

    def _offsets(self, k: int, lat: float, lon: float) -> tuple[float, float]:
        """Along- and cross-track offset [m] from waypoint ``k`` along the leg into it."""
        lat_k, lon_k = self.lat[k], self.lon[k]
        coslat = math.cos(math.radians(lat_k))
        ux = math.radians(lon_k - self.lon[k - 1]) * coslat
        uy = math.radians(lat_k - self.lat[k - 1])
        norm = math.hypot(ux, uy) or 1.0
        ux, uy = ux / norm, uy / norm
        dx = math.radians(lon - lon_k) * coslat * EARTH_RADIUS_M
        dy = math.radians(lat - lat_k) * EARTH_RADIUS_M
        return dx * ux + dy * uy, -dx * uy + dy * ux

    def observe(self, t: float, lat: float, lon: float, alt: float, gs: float) -> None:
        """Take one sample at time ``t`` [s] (position, altitude [m], ground speed [m/s]);
        record the end of the climb and any waypoint crossed since."""
        self.last = [t, lat, lon, alt, gs]
        if not self.first:
            self.first = [t, lat, lon, alt, gs]
        if math.isnan(self.cruise_s):
            dy = math.radians(lat - self.lat[0]) * EARTH_RADIUS_M
            dx = math.radians(lon - self.lon[0]) * math.cos(math.radians(lat)) * EARTH_RADIUS_M
            self.climb_drift_m = max(self.climb_drift_m, math.hypot(dx, dy))
            if alt >= self.cruise_m - 0.01:
                self.cruise_s = t
            return
        while self.next < len(self.lat):
            along, cross = self._offsets(self.next, lat, lon)
            if along < 0.0:
                self.prev = (t, along, cross)
                return
            if self.prev is None:
                t_cross, x_cross = t, cross
            else:
                t0, a0, c0 = self.prev
                f = -a0 / (along - a0)
                t_cross = t0 + f * (t - t0)
                x_cross = c0 + f * (cross - c0)
            self.crossings.append([float(self.next), t_cross, abs(x_cross)])
            self.next += 1
            self.prev = None


def run(scenario: Path, manifest: dict[str, Any], workdir: Path, dt: float) -> dict[str, Any]:
    """Fly ``scenario`` and return the log (see the module docstring)."""
    import bluesky as bs
    from bluesky.core import simtime
    from bluesky.stack import stackbase

    workdir.mkdir(parents=True, exist_ok=True)
    bs.init(mode="sim", detached=True, workdir=str(workdir))
    errors: list[str] = []

    def echo(text: str = "", flags: int = 0, *args: Any, **kwargs: Any) -> None:
        low = str(text).lower()
        if "error" in low or "unknown" in low or "not found" in low or "usage" in low:
            errors.append(str(text).strip())

    bs.scr.echo = echo
    simtime.setdt(dt)
    bs.stack.stack(f"IC {scenario.resolve()}")
    from bluesky.tools.geo import qdrdist

    tracks = {
        a["callsign"]: _Track(a["waypoints"], float(a["legs"][0]["cruise_altitude_m"]))
        for a in manifest["aircraft"]
    }
    end_s = max((a["legs"][-1]["arrive_s"] for a in manifest["aircraft"]), default=0.0)
    horizon = end_s * 1.2 + 600.0
    los_open: dict[frozenset[str], dict[str, Any]] = {}
    los_done: list[dict[str, Any]] = []
    present: set[str] = set()
    steps = 0
    first_step_s = math.nan
    wall0 = time.perf_counter()
    bs.sim.step()  # process the IC command
    simtime.setdt(dt)  # IC resets the simulation, and with it the time step: set it again
    while True:
        t_before = float(bs.sim.simt)
        scentime, _ = stackbase.get_scendata()
        if bs.traf.ntraf == 0 and not scentime and t_before > 1.0:
            break
        if t_before > horizon:
            break
        if bs.traf.ntraf == 0 and scentime:
            gap = float(scentime[0]) - t_before
            jump = math.floor(gap / dt) * dt - dt
            if jump >= 10 * dt:
                simtime.setdt(jump)
                bs.sim.step()
                simtime.setdt(dt)
                continue
        bs.sim.step()
        steps += 1
        t = float(bs.sim.simt)
        if steps == 1:
            first_step_s = t - t_before
        ids = list(bs.traf.id)
        now = set(ids)
        for cs in now - present:
            if cs in tracks:
                tracks[cs].created_s = t_before
        for cs in present - now:
            if cs in tracks:
                tracks[cs].deleted_s = t_before
        present = now
        lat = bs.traf.lat
        lon = bs.traf.lon
        alt = bs.traf.alt
        gs = bs.traf.gs
        for i, cs in enumerate(ids):
            track = tracks.get(cs)
            if track is not None:
                track.observe(t, float(lat[i]), float(lon[i]), float(alt[i]), float(gs[i]))
        pairs = {frozenset(p) for p in bs.traf.cd.lospairs_unique}
        index = {cs: i for i, cs in enumerate(ids)}
        for pair in pairs:
            a, b = sorted(pair)
            if a not in index or b not in index:
                continue
            ia, ib = index[a], index[b]
            dy = math.radians(float(lat[ib] - lat[ia])) * EARTH_RADIUS_M
            dx = (
                math.radians(float(lon[ib] - lon[ia]))
                * math.cos(math.radians(float(lat[ia])))
                * EARTH_RADIUS_M
            )
            dist = math.hypot(dx, dy)
            event = los_open.get(pair)
            if event is None:
                los_open[pair] = {"a": a, "b": b, "start_s": t, "end_s": t, "min_dist_m": dist}
            else:
                event["end_s"] = t
                event["min_dist_m"] = min(event["min_dist_m"], dist)
        for pair in list(los_open):
            if pair not in pairs:
                los_done.append(los_open.pop(pair))
    los_done.extend(los_open.values())
    return {
        "bluesky_version": _version(),
        "dt_s": dt,
        "first_step_s": first_step_s,
        "steps": steps,
        "sim_end_s": float(bs.sim.simt),
        "wall_s": time.perf_counter() - wall0,
        "errors": errors,
        "aircraft": {
            cs: {
                "created_s": tr.created_s,
                "deleted_s": tr.deleted_s,
                "crossings": tr.crossings,
                "cruise_s": tr.cruise_s,
                "climb_drift_m": tr.climb_drift_m,
                "first": tr.first,
                "last": tr.last,
                "leg_dist_m": [
                    float(qdrdist(tr.lat[k - 1], tr.lon[k - 1], tr.lat[k], tr.lon[k])[1]) * 1852.0
                    for k in range(1, len(tr.lat))
                ],
            }
            for cs, tr in tracks.items()
        },
        "los": sorted(los_done, key=lambda e: (e["start_s"], e["a"], e["b"])),
    }


def _version() -> str:
    from importlib.metadata import version

    return version("bluesky-simulator")


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("manifest", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--workdir", type=Path, required=True)
    parser.add_argument("--dt", type=float, default=0.05)
    args = parser.parse_args(argv)
    manifest = json.loads(args.manifest.read_text())
    log = run(args.scenario, manifest, args.workdir, args.dt)
    args.out.write_text(json.dumps(log, allow_nan=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
