"""The text of a BlueSky scenario: timed stack commands for every airborne run.

:func:`render` writes what :func:`skyroute.io.bluesky.build_scenario` decided; the flight
profile of each run (take-off, turns, landing) follows :mod:`skyroute.io.bluesky_profile`.
"""

from __future__ import annotations

import math

from skyroute.io.bluesky_checks import vertical_limits
from skyroute.io.bluesky_profile import (
    APPROACH_MARGIN_MPS,
    BLUESKY_ROTOR_ACCEL_MPS2,
    FOOT_M,
    FPM_MPS,
    KNOT_MPS,
    NM_M,
    decel_distance_m,
    hover,
    turn_airspeed_mps,
    turn_exit_m,
)
from skyroute.io.bluesky_types import Airborne, AirLeg
from skyroute.model.atmosphere import tas_to_cas
from skyroute.model.drones import TAKEOFF_LANDING_HOVER_S
from skyroute.model.network import Network
from skyroute.model.wind import ConstantWind, Wind, WindSeries

LOOKAHEAD_S = 10.0
"""Conflict-detection look-ahead given to BlueSky [s] (losses of separation do not depend on it)."""
WIND_FLOOR_M = 50.0 * FOOT_M
"""BlueSky applies the wind only above 50 ft [m]: a drone hovering lower needs no airspeed."""
SPEED_TRIGGER_KT = 0.05
"""Margin [kt] above the hover airspeed at which the stop is taken as reached (``ATSPD``)."""


def fmt_time(t_s: float) -> str:
    """``HH:MM:SS.ss`` of ``t_s`` [s] (negative times as 0)."""
    t = max(t_s, 0.0)
    hours = int(t // 3600)
    minutes = int((t - 3600 * hours) // 60)
    seconds = t - 3600 * hours - 60 * minutes
    return f"{hours:02d}:{minutes:02d}:{seconds:05.2f}"


def wind_changes(wind: Wind, start_s: float, end_s: float) -> list[tuple[float, float, float]]:
    """``(time relative to start, speed, from)`` of the wind at the start and each change."""
    if isinstance(wind, ConstantWind):
        return [(0.0, wind.speed_mps, wind.from_deg)]
    if isinstance(wind, WindSeries):
        out = [(0.0, *wind.at(start_s))]
        for t in wind.times_s:
            if start_s < t <= end_s:
                out.append((t - start_s, *wind.at(t)))
        return out
    speed, from_deg = wind.at(start_s)
    return [(0.0, speed, from_deg)]


def turn_deg(track_in_rad: float, track_out_rad: float) -> float:
    """Change of ground track at a station [deg], in [0, 180]."""
    return abs(math.degrees((track_out_rad - track_in_rad + math.pi) % (2 * math.pi) - math.pi))


def _ground(leg: AirLeg, airspeed_mps: float) -> float:
    """Ground speed [m/s] along ``leg`` at ``airspeed_mps``, as the leg's wind shifts it (the
    leg's airspeed less its ground speed: the headwind, less the crab's share)."""
    return max(airspeed_mps - (leg.tas_mps - leg.ground_mps), 0.5)


def _cas_kt(tas_mps: float, altitude_m: float) -> float:
    return tas_to_cas(tas_mps, altitude_m) / KNOT_MPS


def _ft(altitude_m: float) -> str:
    return f"{altitude_m / FOOT_M:.2f}"


def leg_speeds(a: Airborne, bank_deg: float) -> list[tuple[float, float]]:
    """Airspeed [m/s] at the start and the end of each leg of run ``a``: 0 after the take-off,
    the turn speed at a fly-through station (:func:`~skyroute.io.bluesky_profile.
    turn_airspeed_mps` in the wind at take-off), the approach speed before the landing."""
    turns = [
        turn_airspeed_mps(
            turn_deg(a.legs[k - 1].track_rad, a.legs[k].track_rad),
            bank_deg,
            min(a.legs[k - 1].tas_mps, a.legs[k].tas_mps),
            a.wind_mps,
        )
        for k in range(1, len(a.legs))
    ]
    approach = min(a.legs[-1].tas_mps, a.wind_mps + APPROACH_MARGIN_MPS)
    return list(zip([0.0, *turns], [*turns, approach], strict=True))


def run_commands(a: Airborne, actype: str, bank_deg: float) -> list[str]:
    """Stack commands of one airborne run, all issued at its take-off (see
    :mod:`skyroute.io.bluesky_profile`)."""
    cs = a.callsign
    wind_mps, wind_from_deg = a.wind_mps, a.wind_from_deg
    speeds = leg_speeds(a, bank_deg)
    up_limit, down_limit = vertical_limits(actype)
    first, last = a.legs[0], a.legs[-1]
    w0, wn = a.waypoints[0], a.waypoints[-1]
    start = hover(wind_mps, wind_from_deg, first.heading_deg)
    climb = first.cruise_altitude_m - w0.roof_m
    vs_up = min(climb / TAKEOFF_LANDING_HOVER_S, up_limit)
    out = [
        f"CRE {cs},{actype},{w0.lat:.7f},{w0.lon:.7f},{start.heading_deg:.3f},"
        f"{_ft(w0.roof_m)},{_cas_kt(start.airspeed_mps, w0.roof_m):.4f}",
        f"BANK {cs},{bank_deg:g}",
        f"ADDWPT {cs},FLYOVER",
        *(f"ADDWPT {cs},{w.lat:.7f},{w.lon:.7f}" for w in a.waypoints[1:]),
    ]
    # the climb, straight up: after the route's AT commands, which switch LNAV on again; then
    # direct to the first waypoint (LNAV ON would pick the route's nearest)
    climb_cmds = [
        f"LNAV {cs},OFF",
        f"HDG {cs},{start.heading_deg:.3f}",
        f"ALT {cs},{_ft(first.cruise_altitude_m)},{vs_up / FPM_MPS:.2f}",
        f"{cs} ATALT {_ft(first.cruise_altitude_m)} DIRECT {cs},{a.waypoint_name(1)}",
        f"{cs} ATALT {_ft(first.cruise_altitude_m)} SPD {cs},{first.cas_kt:.4f}",
    ]
    if start.airspeed_mps > 0.0 and w0.roof_m < WIND_FLOOR_M:  # no wind under 50 ft
        out[0] = out[0].rsplit(",", 1)[0] + ",0.0000"
        at_m = max(WIND_FLOOR_M - vs_up * start.airspeed_mps / (2 * BLUESKY_ROTOR_ACCEL_MPS2),
                   w0.roof_m + 0.1)
        climb_cmds.append(
            f"{cs} ATALT {_ft(at_m)} SPD {cs},{_cas_kt(start.airspeed_mps, at_m):.4f}"
        )
    for k in range(1, len(a.waypoints) - 1):
        inbound, outbound = a.legs[k - 1], a.legs[k]
        w = a.waypoints[k]
        v_turn = speeds[k][0]
        if v_turn < inbound.tas_mps - 0.05:  # slow down over the ground to the turn speed's
            d_nm = decel_distance_m(inbound.ground_mps, _ground(inbound, v_turn)) / NM_M
            out.append(
                f"{cs} ATDIST {w.lat:.7f},{w.lon:.7f},{d_nm:.6f} SPD {cs},"
                f"{_cas_kt(v_turn, inbound.cruise_altitude_m):.4f}"
            )
        if v_turn < inbound.tas_mps - 0.05:  # accelerate once the turn is flown
            exit_nm = turn_exit_m(v_turn, bank_deg) / NM_M
            out.append(
                f"{cs} AT {a.waypoint_name(k)} DO {cs} ATDIST {w.lat:.7f},{w.lon:.7f},"
                f"{exit_nm:.6f} SPD {cs},{outbound.cas_kt:.4f}"
            )
        else:
            out.append(f"{cs} AT {a.waypoint_name(k)} DO SPD {cs},{outbound.cas_kt:.4f}")
        if outbound.cruise_altitude_m != inbound.cruise_altitude_m:
            change = abs(outbound.cruise_altitude_m - inbound.cruise_altitude_m)
            vs = min(change / TAKEOFF_LANDING_HOVER_S, up_limit, down_limit)
            out.append(
                f"{cs} AT {a.waypoint_name(k)} DO ALT {cs},{_ft(outbound.cruise_altitude_m)},"
                f"{vs / FPM_MPS:.2f}"
            )
    # landing: slow down, stop over the station nose into the wind, descend, delete
    stop = hover(wind_mps, wind_from_deg, last.heading_deg)
    v_app = speeds[-1][1]
    n = len(a.waypoints) - 1
    if v_app < last.tas_mps - 0.05:
        d_nm = decel_distance_m(last.ground_mps, _ground(last, v_app)) / NM_M
        out.append(
            f"{cs} ATDIST {wn.lat:.7f},{wn.lon:.7f},{d_nm:.6f} SPD {cs},"
            f"{_cas_kt(v_app, last.cruise_altitude_m):.4f}"
        )
    descent = last.cruise_altitude_m - wn.roof_m
    vs_down = min(descent / TAKEOFF_LANDING_HOVER_S, down_limit)
    stopped = _cas_kt(stop.airspeed_mps, last.cruise_altitude_m) + SPEED_TRIGGER_KT
    out += [
        f"{cs} AT {a.waypoint_name(n)} DO HDG {cs},{stop.heading_deg:.3f}",
        f"{cs} AT {a.waypoint_name(n)} DO SPD {cs},"
        f"{_cas_kt(stop.airspeed_mps, last.cruise_altitude_m):.4f}",
        f"{cs} AT {a.waypoint_name(n)} DO {cs} ATSPD {stopped:.4f} ALT {cs},{_ft(wn.roof_m)},"
        f"{vs_down / FPM_MPS:.2f}",
        f"{cs} AT {a.waypoint_name(n)} DO {cs} ATSPD {stopped:.4f} {cs} ATALT {_ft(wn.roof_m)} "
        f"DEL {cs}",
    ]
    if stop.airspeed_mps > 0.0 and wn.roof_m < WIND_FLOOR_M:  # no wind under 50 ft: stop
        at_m = WIND_FLOOR_M + vs_down * stop.airspeed_mps / (2 * BLUESKY_ROTOR_ACCEL_MPS2)
        out.append(
            f"{cs} AT {a.waypoint_name(n)} DO {cs} ATSPD {stopped:.4f} {cs} ATALT "
            f"{_ft(at_m)} SPD {cs},0.0000"
        )
    return out + climb_cmds


def render(
    aircraft: tuple[Airborne, ...],
    start_s: float,
    end_s: float,
    cruise_altitude_m: float,
    aircraft_type: str,
    protection: tuple[float, float, float],
    network: Network,
    wind: Wind,
) -> str:
    """The scenario file's text: ``aircraft`` from ``start_s`` [s, skyroute time] to
    ``end_s`` [s, relative], ``protection`` = (horizontal and vertical separation [m], bank
    limit [deg])."""
    separation_m, vertical_m, bank = protection
    centre_lat = float(network.projection.lat0)
    centre_lon = float(network.projection.lon0)
    lines = [
        "# BlueSky scenario written by skyroute",
        f"# network {network.name}, distance scale {network.distance_scale:g}; "
        f"{len(aircraft)} airborne runs",
        f"# time 00:00:00 = skyroute t = {start_s:.3f} s; cruise altitude "
        f"{cruise_altitude_m:.1f} m; type {aircraft_type}",
        f"# protected zone {separation_m:g} m / {vertical_m:g} m; take-off and "
        f"landing {TAKEOFF_LANDING_HOVER_S:g} s each (vertical speed bounded by the type); "
        f"turns flown by the autopilot, bank limit {bank:g} deg",
    ]
    timed: list[tuple[float, int, str]] = []

    def at(t: float, text: str) -> None:
        timed.append((t, len(timed), text))

    at(0.0, "CASMACHTHR 0")
    at(0.0, "CDMETHOD STATEBASED")
    at(0.0, f"ZONER {separation_m / NM_M:.6f}")
    at(0.0, f"ZONEDH {vertical_m / FOOT_M:.3f}")
    at(0.0, f"DTLOOK {LOOKAHEAD_S:g}")
    for t, speed, from_deg in wind_changes(wind, start_s, start_s + end_s):
        if t > 0.0:
            at(t, "DEL WIND")
        if speed > 0.0:
            where = f"{centre_lat:.7f},{centre_lon:.7f}"
            at(t, f"WIND {where},{from_deg % 360.0:.3f},{speed / KNOT_MPS:.4f}")
    for a in aircraft:
        t0 = a.legs[0].depart_s
        route = " ".join(w.station for w in a.waypoints)
        at(t0, f"# {a.callsign}: {a.planner} request {a.request} run {a.run}: {route}")
        for text in run_commands(a, aircraft_type, bank):
            at(t0, text)
    timed.sort(key=lambda item: (item[0], item[1]))
    for t, _, text in timed:
        lines.append(text if text.startswith("#") else f"{fmt_time(t)}>{text}")
    return "\n".join(lines) + "\n"
