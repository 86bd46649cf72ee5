"""BlueSky export and cross-check: scenario content, errors, and flights in the real simulator.

The BlueSky runs start the real ``bluesky-simulator`` headless in a child process; they are
skipped only when that package is not installed, and fail then under CI (``tests/needs.py``).
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pyproj import Geod

from skyroute.errors import ValidationError
from skyroute.io.bluesky import (
    KNOT_MPS,
    ExportSettings,
    build_scenario,
)
from skyroute.io.geojson import load_network
from skyroute.model.atmosphere import isa_pressure_density, tas_to_cas
from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context, evaluate
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind
from skyroute.planners import get_planner, planner_names
from skyroute.simulation.conflicts import segment_conflicts
from skyroute.simulation.crosscheck import (
    compare,
    crosscheck,
    error_stats,
    run_bluesky,
)

needs_bluesky = pytest.mark.usefixtures("bluesky_installed")  # skips, or fails under CI

GEOD = Geod(ellps="WGS84")


@pytest.fixture(scope="module")
def net():
    return load_network(None)


@pytest.fixture(scope="session")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("bluesky-work")


def _plans(net, wind, pairs, planners=None):
    """Every planner's plan for each (source, destination, release, payload)."""
    drone = get_drone("m200v2")
    ctx = Context(net, drone, wind)
    out = []
    for i, (src, dst, release, payload) in enumerate(pairs):
        req = Request(f"r{i}", src, dst, release, payload)
        for name in planners or planner_names():
            out.append(get_planner(name).plan(ctx, req).to_dict())
    return out


# ------------------------------------------------------------------ atmosphere


def test_isa_known_values():
    p, rho = isa_pressure_density(0.0)
    assert p == pytest.approx(101325.0)
    assert rho == pytest.approx(1.225, rel=1e-4)
    # ICAO standard atmosphere table: 1000 m -> 89874.6 Pa, 1.11164 kg/m^3
    p, rho = isa_pressure_density(1000.0)
    assert p == pytest.approx(89874.6, rel=1e-4)
    assert rho == pytest.approx(1.11164, rel=1e-4)


def test_cas_equals_tas_at_sea_level_and_follows_density_aloft():
    assert tas_to_cas(15.0, 0.0) == pytest.approx(15.0, rel=1e-9)
    _, rho = isa_pressure_density(300.0)
    # At low Mach, CAS ~ EAS = TAS sqrt(rho / rho0).
    assert tas_to_cas(20.0, 300.0) == pytest.approx(20.0 * math.sqrt(rho / 1.225), rel=1e-4)


@needs_bluesky
def test_cas_matches_bluesky_aero():
    """Our ISA conversion against BlueSky's own (an independent implementation)."""
    code = (
        "from bluesky.tools.aero import vtas2cas\n"
        "for alt in (0.0, 120.0, 260.0, 900.0):\n"
        "    for v in (5.0, 15.0, 21.0, 40.0):\n"
        "        print(alt, v, float(vtas2cas(v, alt)))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    rows = [line.split() for line in out.strip().splitlines() if len(line.split()) == 3]
    assert len(rows) == 16
    for alt, v, cas in rows:
        assert tas_to_cas(float(v), float(alt)) == pytest.approx(float(cas), rel=2e-4)


# ------------------------------------------------------------------ scenario content


def test_scenario_commands_positions_wind_and_times(net):
    wind = ConstantWind(5.0, 180.0)
    plans = _plans(net, wind, [("S01", "S20", 1000.0, 0.5)], planners=["dijkstra"])
    plan = plans[0]
    assert plan["status"] == "delivered"
    sc = build_scenario(plans, net, wind)
    text = sc.text
    flights = [leg for leg in plan["legs"] if leg["kind"] == "flight"]
    stops = [leg for leg in plan["legs"] if leg["kind"] == "stop"]
    cre = [line for line in text.splitlines() if ">CRE " in line]
    assert len(cre) == len(stops) + 1  # one aircraft per airborne run
    # The first take-off is the scenario's zero; the next run takes off at the stop's departure.
    assert cre[0].startswith("00:00:00.00>CRE ")
    dep = stops[0]["depart_s"] - flights[0]["depart_s"]
    h, m, s = cre[1].split(">")[0].split(":")
    assert int(h) * 3600 + int(m) * 60 + float(s) == pytest.approx(dep, abs=0.01)
    # Waypoints at the stations' own coordinates (distance scale 1).
    addwpt = [line for line in text.splitlines() if re.search(r">ADDWPT SR\d+,-", line)]
    assert len(addwpt) == len(flights)
    for line, leg in zip(addwpt, flights, strict=True):
        lat_s, lon_s = line.split(",")[1:3]
        i = net.index(leg["to"])
        assert float(lat_s) == pytest.approx(net.lat[i], abs=1e-6)
        assert float(lon_s) == pytest.approx(net.lon[i], abs=1e-6)
    # Wind: direction it blows from, speed in knots (5 m/s = 9.7192 kt).
    (wind_line,) = [line for line in text.splitlines() if ">WIND " in line]
    assert wind_line.split(",")[-2:] == ["180.000", "9.7192"]
    # Created on the source's rooftop; climbs to the highest rooftop + 30 m, in feet.
    assert float(cre[0].split(",")[5]) == pytest.approx(
        net.altitude_m[net.index("S01")] / 0.3048, abs=0.01
    )
    alt_ft = (float(np.max(net.altitude_m)) + 30.0) / 0.3048
    climbs = [line for line in text.splitlines() if re.search(r">ALT SR\d+,", line)]
    assert len(climbs) == len(cre)
    assert float(climbs[0].split(",")[1]) == pytest.approx(alt_ft, abs=0.01)
    # Deleted on the last station's rooftop, once landed; a protected zone of 50 m (in NM).
    assert len(re.findall(r" ATALT [0-9.]+ DEL SR\d+$", text, flags=re.MULTILINE)) == len(cre)
    assert "ZONER 0.026998" in text


def test_speed_gives_planned_ground_speed_in_the_wind(net):
    """Headwind legs need more airspeed than tailwind legs (wind sign convention)."""
    wind = ConstantWind(6.0, 0.0)  # from the north: southbound is a tailwind
    plans = _plans(net, wind, [("S01", "S20", 0.0, 0.0), ("S20", "S01", 0.0, 0.0)], ["optimal"])
    sc = build_scenario(plans[:1], net, wind, ExportSettings())
    south = sc.aircraft[0].legs[0]
    sc2 = build_scenario(plans[1:], net, wind, ExportSettings())
    north = sc2.aircraft[0].legs[0]
    assert net.lat[net.index(south.target)] < net.lat[net.index(south.origin)]
    assert south.tas_mps < 15.0 < north.tas_mps
    # Along a straight N-S leg the airspeed is Vg -/+ the wind.
    assert south.tas_mps == pytest.approx(15.0 - 6.0, abs=1.5)
    assert north.tas_mps == pytest.approx(15.0 + 6.0, abs=1.5)
    assert sc2.aircraft_type == "AMZN"  # 21 m/s is above the M600's 18 m/s


def test_positions_at_distance_scale(net):
    net10 = net.scaled(10.0)
    plans = _plans(net10, ConstantWind(), [("S01", "S05", 0.0, 0.0)], ["dijkstra"])
    sc = build_scenario(plans, net10, ConstantWind())
    a, b = sc.aircraft[0].waypoints[:2]
    i, j = net.index(a.station), net.index(b.station)
    _, _, d_map = GEOD.inv(net.lon[i], net.lat[i], net.lon[j], net.lat[j])
    _, _, d_flown = GEOD.inv(a.lon, a.lat, b.lon, b.lat)
    assert d_flown == pytest.approx(10.0 * d_map, rel=1e-3)
    assert d_flown == pytest.approx(sc.aircraft[0].legs[0].length_m, rel=1e-3)


def test_plan_that_does_not_match_the_network_or_wind_is_refused(net):
    wind = ConstantWind(5.0, 180.0)
    plans = _plans(net, wind, [("S01", "S20", 0.0, 0.5)], ["los"])
    with pytest.raises(ValidationError, match=r"length_m.*distance scale 10"):
        build_scenario(plans, net.scaled(10.0), wind)
    with pytest.raises(ValidationError, match="relative_wind_deg"):
        build_scenario(plans, net, ConstantWind(5.0, 90.0))
    failed = [dict(plans[0], status="unsuccessful")]
    with pytest.raises(ValidationError, match="none is delivered"):
        build_scenario(failed, net, wind)


# ------------------------------------------------------------------ flown in BlueSky


@needs_bluesky
def test_default_network_legs_agree_within_two_percent(net, workdir):
    wind = ConstantWind(5.0, 180.0)
    pairs = [("S01", "S20", 0.0, 0.5), ("S30", "S02", 30.0, 1.0), ("S12", "S33", 60.0, 0.0)]
    plans = _plans(net, wind, pairs, ["los", "dijkstra", "optimal"])
    checks = crosscheck(plans, net, wind, workdir=workdir)
    assert {c.planner for c in checks} == {"los", "dijkstra", "optimal"}
    worst = 0.0
    for c in checks:
        stats = error_stats(c.legs)
        assert stats["flown"] == stats["legs"] >= 3, c.planner  # every leg completed
        # BlueSky accelerates at 3.5 m/s^2 from the take-off, into and out of every turn and
        # into the landing, which skyroute's times leave out: within 2 % once that and the
        # geodesy are taken out, except after a take-off in a wind, where BlueSky also yaws the
        # drone from facing the wind onto the leg (at its bank-limited turn rate)
        for leg in c.legs:
            assert abs(leg.residual_error) < (0.10 if leg.takes_off else 0.02), (c.planner, leg)
            if leg.takes_off:  # accelerating from standstill costs time
                assert leg.relative_error > leg.geodesy + 0.5 * leg.speed_change_s / leg.planned_s
        worst = max(worst, stats["max_abs"])
        assert all(leg.cross_track_m < 6.0 for leg in c.legs)  # turns within 5 m of a track
        # landed by its pad: in this 5 m/s wind it overshoots while turning into the wind
        assert all(r.landing_offset_m < 30.0 for r in c.runs)
        assert all(abs(r.landed_altitude_m - r.roof_m) < 0.5 for r in c.runs)
        assert c.log["errors"] == []
    assert worst > 0.0  # BlueSky is not an echo of the plan


@needs_bluesky
def test_a_wrong_speed_is_caught(net, workdir):
    """If the scenario's speeds were 5 % off, the cross-check must show it."""
    wind = ConstantWind(5.0, 180.0)
    plans = _plans(net, wind, [("S01", "S20", 0.0, 0.5)], ["optimal"])
    sc = build_scenario(plans, net, wind)
    bad_text = sc.text
    for a in sc.aircraft:  # every leg's commanded speed, not the turn and hover speeds
        for leg in a.legs:
            bad_text = bad_text.replace(
                f"SPD {a.callsign},{leg.cas_kt:.4f}\n",
                f"SPD {a.callsign},{leg.cas_kt * 1.05:.4f}\n",
            )
    assert bad_text != sc.text
    bad = type(sc)(bad_text, sc.aircraft, sc.start_s, sc.cruise_altitude_m, sc.aircraft_type)
    legs, _ = compare(bad, run_bluesky(bad, workdir))
    errors = [leg.residual_error for leg in legs]  # less geodesy and speed changes
    assert all(e < -0.03 for e in errors), errors


def _direct(net, rid, src, dst, release):
    ctx = Context(net, get_drone("m200v2"), ConstantWind())
    u, v = net.index(src), net.index(dst)
    return evaluate(ctx, Request(rid, src, dst, release, 0.0), [u, v], planner="pair")


@needs_bluesky
def test_constructed_pair_is_a_conflict_in_bluesky_and_in_skyroute(net, workdir):
    follower_gap = 2.0  # 30 m behind at 15 m/s: inside 50 m
    plans = [
        _direct(net, "lead", "S01", "S05", 0.0),
        _direct(net, "follow", "S01", "S05", follower_gap),
        _direct(net, "later", "S01", "S05", 300.0),  # the same segment, far behind
    ]
    assert all(p.delivered for p in plans)
    ours = segment_conflicts(plans)
    assert [(c.request_a, c.request_b, c.kind) for c in ours] == [
        ("lead", "follow", "same-direction")
    ]
    assert ours[0].gap_s == pytest.approx(follower_gap)
    (check,) = crosscheck([p.to_dict() for p in plans], net, ConstantWind(), workdir=workdir)
    pairs = {frozenset((x.request_a, x.request_b)) for x in check.losses}
    assert pairs == {frozenset(("lead", "follow"))}
    (los,) = check.losses
    # the follower takes off 2 s after the leader from the same roof, still climbing below it
    assert los.min_distance_m < 5.0
    assert all(abs(leg.residual_error) < 0.02 for leg in check.legs)


def _fleet_losses(net, workdir, plans):
    checks = crosscheck([p.to_dict() for p in plans], net, ConstantWind(), workdir=workdir)
    return {
        c.planner: sorted(tuple(sorted((x.request_a, x.request_b))) for x in c.losses)
        for c in checks
    }


@needs_bluesky
def test_plans_of_different_planners_are_separate_fleets(net, workdir):
    """Two planners' plans for one request fly on top of each other: no loss between them.

    ``plan --json`` writes one plan per planner for the same request; they are alternatives.
    Planner ``a`` also has a follower 2 s (30 m) behind its own plan: that loss must remain.
    """
    a = [_direct(net, "r", "S01", "S05", 0.0), _direct(net, "follow", "S01", "S05", 2.0)]
    b = [_direct(net, "r", "S01", "S05", 0.0)]
    plans = [replace(p, planner=name) for name, ps in (("a", a), ("b", b)) for p in ps]
    assert _fleet_losses(net, workdir, plans) == {"a": [("follow", "r")], "b": []}


@needs_bluesky
def test_plan_json_of_every_planner_has_no_loss_of_separation(net, workdir):
    """The default ``plan --json`` output (every planner, one request) is many fleets of one."""
    wind = ConstantWind(5.0, 180.0)
    plans = _plans(net, wind, [("S01", "S20", 0.0, 0.5)], ["los", "dijkstra", "optimal"])
    checks = crosscheck(plans, net, wind, workdir=workdir)
    assert [c.planner for c in checks] == ["los", "dijkstra", "optimal"]
    assert [len(c.losses) for c in checks] == [0, 0, 0]


def test_cli_export_errors_leave_no_file(tmp_path, net):
    import json

    wind = ConstantWind(5.0, 180.0)
    plans = _plans(net, wind, [("S01", "S20", 0.0, 0.5)])
    src = tmp_path / "plans.json"
    src.write_text(json.dumps(plans))
    out = tmp_path / "x.scn"
    base = [sys.executable, "-m", "skyroute.cli", "export", "bluesky", str(src), "--out", str(out)]
    r = subprocess.run(
        [*base, "--wind-speed", "5", "--wind-from", "180"], capture_output=True, text=True
    )
    assert r.returncode == 2
    assert r.stderr.startswith("error: --planner:")
    assert "--planner" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    r = subprocess.run(
        [*base, "--planner", "los", "--wind-speed", "5", "--wind-from", "90"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert "relative_wind_deg" in r.stderr
    assert not out.exists()
    r = subprocess.run(
        [*base, "--planner", "los", "--wind-speed", "5", "--wind-from", "180"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert out.read_text().count(">CRE ") == 1
    assert Path(out).read_text().startswith("# BlueSky scenario")
    assert float(re.search(r"WIND [^,]+,[^,]+,[^,]+,([0-9.]+)", out.read_text())[1]) == (
        pytest.approx(5.0 / KNOT_MPS, abs=1e-3)
    )


def test_cruise_altitude_must_clear_the_highest_rooftop(net):
    plans = _plans(net, ConstantWind(0.0, 0.0), [("S01", "S20", 0.0, 0.5)], ["los"])
    roof = float(np.max(net.altitude_m))  # the network file's tallest station
    for altitude in (-5.0, 0.0, 3.0, roof, roof + 9.9, 11_000.5, math.nan):
        with pytest.raises(ValidationError, match=r"cruise_altitude_m: got .* m, expected \[") \
                as info:
            build_scenario(plans, net, ConstantWind(0.0, 0.0),
                           ExportSettings(cruise_altitude_m=altitude))
        assert f"[{roof + 10.0:g}, 11000] m" in str(info.value)
        assert f"highest rooftop ({roof:g} m) by at least 10 m" in str(info.value)
    for altitude in (roof + 10.0, roof + 30.0, 11_000.0):
        sc = build_scenario(plans, net, ConstantWind(0.0, 0.0),
                            ExportSettings(cruise_altitude_m=altitude))
        assert sc.cruise_altitude_m == altitude


def test_cli_export_refuses_a_cruise_altitude_below_the_roofs(tmp_path, net):
    import json

    src = tmp_path / "plans.json"
    src.write_text(json.dumps(_plans(net, ConstantWind(0.0, 0.0), [("S01", "S20", 0.0, 0.5)],
                                     ["los"])))
    out = tmp_path / "x.scn"
    roof = float(np.max(net.altitude_m))
    r = subprocess.run([sys.executable, "-m", "skyroute.cli", "export", "bluesky", str(src),
                        "--out", str(out), "--cruise-altitude-m", "0"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.startswith(f"error: --cruise-altitude-m: got 0 m, expected "
                               f"[{roof + 10.0:g}, 11000] m")
    assert "Traceback" not in r.stderr
    assert not out.exists()


@needs_bluesky
def test_cli_experiment_folder_export_and_crosscheck(tmp_path, workdir):
    import json

    from skyroute.simulation import ExperimentConfig, run_experiment, write_outputs

    cfg = ExperimentConfig(requests=6, seed=5, planners=("optimal",), distance_scale=5.0)
    write_outputs(run_experiment(cfg), tmp_path / "exp")
    scn = tmp_path / "exp.scn"
    cli = [sys.executable, "-m", "skyroute.cli"]
    r = subprocess.run(
        [*cli, "export", "bluesky", "--experiment", str(tmp_path / "exp"), "--out", str(scn)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    text = scn.read_text()
    assert "distance scale 5;" in text
    assert ">WIND " in text
    (wind_line,) = [line for line in text.splitlines() if ">WIND " in line]
    assert ",0.000," in wind_line  # the preset's wind from the north (0 deg)
    out_json = tmp_path / "check.json"
    r = subprocess.run(
        [
            *cli,
            "crosscheck",
            "bluesky",
            str(tmp_path / "exp"),
            "--max-deliveries",
            "1",
            "--dt",
            "0.1",
            "--workdir",
            str(workdir),
            "--legs",
            "--json",
            str(out_json),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "losses of separation" in r.stdout
    (entry,) = json.loads(out_json.read_text())
    assert entry["deliveries"] == 1
    assert entry["errors"]["flown"] == entry["errors"]["legs"] >= 1
    assert entry["causes"]["first"]["residual_max_abs"] < 0.02
    assert entry["vertical"]["landed"] == entry["vertical"]["runs"]


def test_cli_export_never_replaces_a_file_unasked(tmp_path, net):
    import json

    wind = ConstantWind()
    plans = _plans(net, wind, [("S01", "S05", 0.0, 0.0)], ["dijkstra"])
    src = tmp_path / "plan.json"
    src.write_text(json.dumps(plans))
    out = tmp_path / "mine.scn"
    out.write_text("keep me")
    cmd = [sys.executable, "-m", "skyroute.cli", "export", "bluesky", str(src), "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.startswith("error: --out")
    assert out.read_text() == "keep me"
    r = subprocess.run([*cmd, "--overwrite"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert ">CRE " in out.read_text()


# ------------------------------------------------------------ plan files carry their context
def _cli(*args: str):
    from click.testing import CliRunner

    from skyroute.cli.main import main

    return CliRunner().invoke(main, list(args))


@pytest.fixture
def planned(tmp_path):
    """A Sydney network file at scale 20 planned on in a 4 m/s wind from 90 deg."""
    import json
    import shutil
    from importlib import resources

    network = tmp_path / "net.geojson"
    with resources.as_file(resources.files("skyroute").joinpath("data/sydney-cbd.geojson")) as f:
        shutil.copyfile(f, network)
    r = _cli("plan", "--network", str(network), "--source", "S01", "--destination", "S20",
             "--payload-kg", "0.5", "--distance-scale", "20", "--wind-speed", "4",
             "--wind-from", "90", "--planner", "los", "--json")
    assert r.exit_code == 0, r.stderr
    plan_file = tmp_path / "plan.json"
    plan_file.write_text(r.stdout)
    return network, plan_file, json.loads(r.stdout)


def test_plan_json_records_its_context(planned):
    import hashlib

    network, _, plans = planned
    ctx = plans[0]["context"]
    assert ctx["network"] == {
        "name": "sydney-cbd",
        "source": str(network.resolve()),
        "sha256": hashlib.sha256(network.read_bytes()).hexdigest(),
    }
    assert ctx["distance_scale"] == 20.0
    assert ctx["wind"] == {"speed_mps": 4.0, "from_deg": 90.0}
    assert (ctx["drone"], ctx["energy_model"]) == ("m200v2", None)


def test_export_takes_network_scale_and_wind_from_the_file(planned, tmp_path):
    _, plan_file, _ = planned
    out = tmp_path / "a.scn"
    r = _cli("export", "bluesky", str(plan_file), "--out", str(out))
    assert r.exit_code == 0, r.stderr
    text = out.read_text()
    # the file's wind (4 m/s from 90 deg) is flown, not the default calm
    assert float(re.search(r"WIND [^,]+,[^,]+,[^,]+,([0-9.]+)", text)[1]) == pytest.approx(
        4.0 / KNOT_MPS, abs=1e-3
    )
    # the same options as the file's are accepted
    r = _cli("export", "bluesky", str(plan_file), "--out", str(tmp_path / "b.scn"),
             "--distance-scale", "20", "--wind-speed", "4", "--wind-from", "90")
    assert r.exit_code == 0, r.stderr
    # the same content elsewhere (here the embedded copy) is the same network
    r = _cli("export", "bluesky", str(plan_file), "--out", str(tmp_path / "c.scn"),
             "--network", "sydney-cbd")
    assert r.exit_code == 0, r.stderr


@pytest.mark.parametrize(
    ("option", "given", "planned_text"),
    [
        (["--distance-scale", "10"], "got 10", "distance scale 20"),
        (["--wind-speed", "5"], "got 5 m/s", "4 m/s"),
        (["--wind-from", "180"], "got 180 deg", "90 deg"),
        (["--network", "OTHER"], "got other.geojson (sha256", "network 'sydney-cbd' (net.geojson"),
    ],
)
def test_options_that_disagree_with_the_file_are_refused(planned, tmp_path, option, given,
                                                         planned_text):
    network, plan_file, _ = planned
    if option[1] == "OTHER":  # the same network with one station's name changed
        other = tmp_path / "other.geojson"
        other.write_text(network.read_text().replace('"name": "', '"name": "x', 1))
        option = [option[0], str(other)]
    for command in (["export", "bluesky", str(plan_file), "--out", str(tmp_path / "x.scn")],
                    ["crosscheck", "bluesky", str(plan_file)]):
        r = _cli(*command, *option)
        assert r.exit_code == 2, r.stdout
        (line,) = r.stderr.strip().splitlines()
        assert line.startswith(f"error: {option[0]}: {given}")
        assert planned_text in line
    assert not (tmp_path / "x.scn").exists()


def test_a_changed_or_moved_network_is_refused(planned, tmp_path):
    network, plan_file, _ = planned
    network.write_text(network.read_text().replace('"S20"', '"S20"', 1) + "\n")
    r = _cli("export", "bluesky", str(plan_file), "--out", str(tmp_path / "x.scn"))
    assert r.exit_code == 2
    assert "has changed since; give that network with --network" in r.stderr
    network.unlink()
    r = _cli("export", "bluesky", str(plan_file), "--out", str(tmp_path / "x.scn"))
    assert r.exit_code == 2
    assert "is no longer there" in r.stderr


def test_a_wind_file_is_recorded_by_its_hash(tmp_path):
    import json

    wind = tmp_path / "wind.csv"
    wind.write_text("time_s,speed_mps,from_deg\n0,3,45\n")
    r = _cli("plan", "--source", "S01", "--destination", "S20", "--payload-kg", "0.5",
             "--wind-file", str(wind), "--planner", "los", "--json")
    assert r.exit_code == 0, r.stderr
    plan_file = tmp_path / "plan.json"
    plan_file.write_text(r.stdout)
    assert json.loads(r.stdout)[0]["context"]["wind"]["file"] == str(wind.resolve())
    other = tmp_path / "other.csv"
    other.write_text("time_s,speed_mps,from_deg\n0,9,45\n")
    r = _cli("export", "bluesky", str(plan_file), "--out", str(tmp_path / "x.scn"),
             "--wind-file", str(other))
    assert r.exit_code == 2
    assert r.stderr.startswith("error: --wind-file: got ")
    assert "other.csv (sha256" in r.stderr
    assert "the wind file wind.csv (sha256" in r.stderr
    r = _cli("export", "bluesky", str(plan_file), "--out", str(tmp_path / "x.scn"))
    assert r.exit_code == 0, r.stderr


# ------------------------------------------------------------ the network's altitudes, the type
def test_drone_types_are_bluesky_own():
    import json
    from importlib import util

    from skyroute.io.bluesky_checks import DRONE_TYPES

    spec = util.find_spec("bluesky")
    if spec is None or spec.origin is None:
        pytest.skip("bluesky-simulator is not installed")
    data = Path(spec.origin).parent / "resources/performance/OpenAP/rotor/aircraft.json"
    table = json.loads(data.read_text())
    for drone, (code, vmax) in DRONE_TYPES.items():
        assert table[code]["envelop"]["v_max"] == vmax, drone
    assert table["M200"]["name"] == "DJI Matrice 200"
    assert table["M100"]["name"] == "DJI Matrice 100"


def test_the_plans_drone_is_flown_as_its_own_type(planned, tmp_path):
    _, plan_file, _ = planned  # planned with the m200v2
    out = tmp_path / "a.scn"
    r = _cli("export", "bluesky", str(plan_file), "--out", str(out))
    assert r.exit_code == 0, r.stderr
    assert "type M200" in r.stdout
    assert re.search(r">CRE SR000001,M200,", out.read_text())
    from skyroute.io.bluesky_checks import pick_type

    with pytest.raises(ValidationError, match="above the M100's 22 m/s"):
        pick_type(None, "m100", 22.5)
    assert pick_type(None, None, 20.0) == "AMZN"  # no drone known: the first fast enough


def _under_a_zone(cruise_altitude_m=None):
    """Two rooftops 10 m and 12 m high, 600 m apart, under a zone closed from 40 to 100 m."""
    import shapely

    from skyroute.model.network import Network
    from skyroute.model.vertical_limits import VerticalLimits

    lat0, lon0 = -33.87, 151.2
    dlon = 1.0 / (111_320.0 * math.cos(math.radians(lat0)))
    zone = shapely.box(lon0 + 250 * dlon, lat0 - 0.001, lon0 + 350 * dlon, lat0 + 0.001)
    return Network.build(
        name="under", ids=["A", "B"], names=["A", "B"],
        lon=np.array([lon0, lon0 + 600 * dlon]), lat=np.array([lat0, lat0]),
        altitude_m=np.array([10.0, 12.0]), pads=np.array([1, 1]),
        zones_lonlat=[("arch", zone, "")],
        zone_limits=[VerticalLimits(40.0, "AGL", 100.0, "AGL")],
        clearance_m=20.0, cruise_altitude_m=cruise_altitude_m,
    )


def test_a_zone_band_is_never_entered():
    net = _under_a_zone()
    assert net.n_segments == 2  # rooftop to rooftop, under the zone's floor
    plans = _plans(net, ConstantWind(0.0, 0.0), [("A", "B", 0.0, 0.5)], ["los"])
    # highest rooftop + 30 m = 42 m: inside the zone's band, refused
    with pytest.raises(ValidationError, match=r"42 m lies in the band of zone 'arch' \(40 m AGL"):
        build_scenario(plans, net, ConstantWind(0.0, 0.0))
    ok = build_scenario(plans, net, ConstantWind(0.0, 0.0), ExportSettings(cruise_altitude_m=30.0))
    assert ok.cruise_altitude_m == 30.0
    with pytest.raises(ValidationError, match="A->B crosses"):
        build_scenario(plans, net, ConstantWind(0.0, 0.0), ExportSettings(cruise_altitude_m=100.0))


def test_the_networks_cruise_altitude_is_flown():
    net = _under_a_zone(cruise_altitude_m=35.0)
    plans = _plans(net, ConstantWind(0.0, 0.0), [("A", "B", 0.0, 0.5)], ["los"])
    sc = build_scenario(plans, net, ConstantWind(0.0, 0.0))
    assert sc.cruise_altitude_m == 35.0
    climb = next(line for line in sc.text.splitlines() if re.search(r">ALT SR\d+,", line))
    assert float(climb.split(",")[1]) == pytest.approx(35.0 / 0.3048, abs=0.01)  # feet
    assert {leg.cruise_altitude_m for a in sc.aircraft for leg in a.legs} == {35.0}


@needs_bluesky
def test_dt_is_honoured_from_the_first_step(net, workdir):
    wind = ConstantWind(0.0, 0.0)
    plans = _plans(net, wind, [("S01", "S02", 0.0, 0.5)], ["los"])
    (check,) = crosscheck(plans, net, wind, workdir=workdir, dt_s=0.5)
    assert check.log["first_step_s"] == pytest.approx(0.5)
    assert check.log["dt_s"] == 0.5


# ------------------------------------------------------------ flown like a drone
def _corner(cruise_altitude_m=60.0, leg_m=1500.0, turn_deg=90.0):
    """A -> B east, then B -> C turning left by ``turn_deg``: rooftops 20, 25 and 30 m."""
    from skyroute.model.network import Network

    lat0, lon0 = 60.17, 24.94
    m_lat = 1.0 / 111_320.0
    m_lon = m_lat / math.cos(math.radians(lat0))
    heading = math.radians(turn_deg)  # counter-clockwise from east
    x = [0.0, leg_m, leg_m + leg_m * math.cos(heading)]
    y = [0.0, 0.0, leg_m * math.sin(heading)]
    return Network.build(
        name="corner", ids=["A", "B", "C"], names=["A", "B", "C"],
        lon=np.array([lon0 + xi * m_lon for xi in x]),
        lat=np.array([lat0 + yi * m_lat for yi in y]),
        altitude_m=np.array([20.0, 25.0, 30.0]), pads=np.array([1, 1, 1]),
        explicit_pairs=np.array([[0, 1], [1, 2]]), cruise_altitude_m=cruise_altitude_m,
    )


def _through(net, wind, route=("A", "B", "C"), rid="r"):
    ctx = Context(net, get_drone("m200v2"), wind)
    req = Request(rid, route[0], route[-1], 0.0, 0.5)
    plan = evaluate(ctx, req, [net.index(s) for s in route], planner="corner")
    assert plan.delivered, plan.reason
    return plan.to_dict()


@pytest.fixture(scope="module")
def corner_flown(bluesky_installed, workdir):
    """One drone A -> B -> C flown through B (a 90 deg turn) in calm, at BlueSky's default step."""
    net = _corner()
    wind = ConstantWind(0.0, 0.0)
    plans = [_through(net, wind)]
    (check,) = crosscheck(plans, net, wind, workdir=workdir)
    return net, check


@needs_bluesky
def test_a_take_off_starts_on_the_rooftop_at_speed_0_and_reaches_cruise(corner_flown):
    _, check = corner_flown
    text = check.scenario.text
    cre = next(line for line in text.splitlines() if ">CRE " in line)
    assert float(cre.split(",")[5]) == pytest.approx(20.0 / 0.3048, abs=0.01)  # rooftop, feet
    assert float(cre.split(",")[6]) == 0.0  # standing still (calm)
    (run,) = check.runs
    # the drone model's take-off: 20 s from the 20 m roof to 60 m, 2 m/s (BlueSky ramps its
    # vertical speed at about 1.5 m/s^2, so a little longer)
    assert run.takeoff_model_s == pytest.approx(20.0)
    assert 20.0 <= run.takeoff_s <= 22.5
    assert run.climb_drift_m < 0.5  # straight up
    assert run.first_altitude_m == pytest.approx(20.0, abs=0.5)  # first step on the roof
    assert run.first_ground_mps < 0.5  # not moving over the ground


@needs_bluesky
def test_a_landing_ends_on_the_rooftop(corner_flown):
    _, check = corner_flown
    (run,) = check.runs
    assert run.roof_m == 30.0
    assert run.landed_altitude_m == pytest.approx(30.0, abs=0.5)  # deleted on C's roof
    assert run.landing_offset_m < 3.0  # over its pad
    # stop from the approach speed, then 30 m down at the drone model's 20 s (1.5 m/s)
    assert run.landing_model_s == pytest.approx(20.0)
    assert 20.0 <= run.landing_s <= 25.0


@needs_bluesky
def test_a_turn_station_is_flown_by_the_autopilot(corner_flown):
    _, check = corner_flown
    text = check.scenario.text
    assert "MOVE" not in text
    b = check.scenario.aircraft[0].waypoints[1]
    assert f"ATDIST {b.lat:.7f},{b.lon:.7f}," in text  # slows down before B
    first, second = check.legs
    assert second.after_turn
    assert second.turn_deg == pytest.approx(90.0, abs=0.05)
    assert first.cross_track_m < 1.0  # flies over B
    assert second.cross_track_m < 6.0  # and reaches C's line after a turn within 5 m
    # the turn costs time: both legs longer than planned, by about the speed changes
    assert first.flown_s > first.planned_s
    assert second.flown_s > second.planned_s
    # what is left: the step, and after B the turn's own path (about 0.5 s)
    assert abs(first.residual_error) < 0.005, first
    assert abs(second.residual_error) < 0.01, second


@needs_bluesky
def test_times_on_a_hand_made_network_are_within_tolerance(corner_flown):
    _, check = corner_flown
    for leg in check.legs:
        # at 60 deg N BlueSky's sphere is 0.3-0.5 % shorter than the ellipsoid; accelerating
        # from the take-off or the turn and slowing for the turn or the landing (3 s on these
        # 100 s legs) is what skyroute leaves out: within 2 % without it
        assert -0.006 < leg.geodesy < -0.002
        assert abs(leg.relative_error - leg.speed_change_s / leg.planned_s) < 0.02, leg
        assert 0.02 < leg.speed_change_s / leg.planned_s < 0.05


def test_each_leg_takes_its_altitude_from_one_function(monkeypatch):
    """Flight levels can be plugged in at ``leg_cruise_altitude_m``: the scenario follows it."""
    import skyroute.io.bluesky as export

    net = _corner()
    plans = [_through(net, ConstantWind(0.0, 0.0))]
    flat = build_scenario(plans, net, ConstantWind(0.0, 0.0))
    assert {leg.cruise_altitude_m for leg in flat.aircraft[0].legs} == {60.0}
    assert " DO ALT " not in flat.text  # one altitude: no climb at B
    levels = {("A", "B"): 60.0, ("B", "C"): 75.0}

    def by_leg(network, segment, fleet_altitude_m):
        u, v = network.segments.src[segment], network.segments.dst[segment]
        return levels[(network.ids[u], network.ids[v])]

    monkeypatch.setattr(export, "leg_cruise_altitude_m", by_leg)
    sc = build_scenario(plans, net, ConstantWind(0.0, 0.0))
    first, second = sc.aircraft[0].legs
    assert (first.cruise_altitude_m, second.cruise_altitude_m) == (60.0, 75.0)
    # climbs to 75 m as it passes B, and lands from 75 m on C's roof
    assert re.search(r"AT SR000001001 DO ALT SR000001,246\.06,", sc.text)
    assert second.cas_kt < first.cas_kt  # same airspeed, less CAS higher up
    assert tas_to_cas(second.tas_mps, 75.0) / KNOT_MPS == pytest.approx(second.cas_kt)


def test_vertical_speed_limits_are_bluesky_own():
    import json
    from importlib import util

    from skyroute.io.bluesky_checks import VERTICAL_SPEEDS

    spec = util.find_spec("bluesky")
    if spec is None or spec.origin is None:
        pytest.skip("bluesky-simulator is not installed")
    data = Path(spec.origin).parent / "resources/performance/OpenAP/rotor/aircraft.json"
    table = {k.upper(): v for k, v in json.loads(data.read_text()).items()}
    for code, (up, down) in VERTICAL_SPEEDS.items():
        assert (table[code]["envelop"]["vs_max"], -table[code]["envelop"]["vs_min"]) == (up, down)


def test_a_levelled_network_is_flown_at_each_legs_level():
    """With 2 flight levels, A->B (east, 90 deg) flies level 0 at the cruise altitude and
    B->C (north-west, 315 deg) level 1, 30 m higher (docs/model.md, "Flight levels")."""
    from skyroute.model.levels import levelled

    net = levelled(_corner(turn_deg=135.0), 2, 30.0)
    plans = [_through(net, ConstantWind(0.0, 0.0))]
    sc = build_scenario(plans, net, ConstantWind(0.0, 0.0))
    first, second = sc.aircraft[0].legs
    assert (first.cruise_altitude_m, second.cruise_altitude_m) == (60.0, 90.0)
    with pytest.raises(ValidationError, match=r"cruise_altitude_m: got 100 m.*2 flight levels"):
        build_scenario(plans, net, ConstantWind(0.0, 0.0), ExportSettings(cruise_altitude_m=100.0))


def test_export_flies_the_levels_a_plan_file_records(tmp_path):
    """``plan --levels 2 --json`` records the levels; the export takes them from the file."""
    import json

    plan = tmp_path / "plan.json"
    r = _cli("plan", "--source", "S01", "--destination", "S20", "--payload-kg", "0.5",
             "--planner", "optimal", "--levels", "2", "--json")
    assert r.exit_code == 0, r.output
    plan.write_text(r.output)
    (record,) = json.loads(r.output)
    assert record["context"]["levels"] == {"count": 2, "spacing_m": 30.0}
    out = tmp_path / "plan.scn"
    r = _cli("export", "bluesky", str(plan), "--out", str(out))
    assert r.exit_code == 0, r.output
    from skyroute.cli._bluesky_input import load_input

    plans, flown_net, wind, _ = load_input(plan, False, None, None, None, None, None, None)
    sc = build_scenario(plans, flown_net, wind)
    net = load_network()
    roof = float(np.max(net.altitude_m))  # no cruise altitude: level 0 is the roofs + 30 m
    expected = []
    for leg in (g for g in record["legs"] if g["kind"] == "flight"):
        u, v = net.index(leg["from"]), net.index(leg["to"])
        east, north = net.x[v] - net.x[u], net.y[v] - net.y[u]
        level = int((math.degrees(math.atan2(east, north)) % 360.0) // 180.0)
        expected.append(roof + 30.0 + 30.0 * level)
    flown = [leg.cruise_altitude_m for a in sc.aircraft for leg in a.legs]
    assert flown == pytest.approx(expected)
    assert max(expected) > roof + 30.0  # a leg above level 0: the levels were applied


def test_bad_levels_in_a_plan_file_are_named(tmp_path):
    import json

    r = _cli("plan", "--source", "S01", "--destination", "S20", "--payload-kg", "0.5",
             "--planner", "optimal", "--levels", "2", "--json")
    assert r.exit_code == 0, r.output
    for field, value, name in (("spacing_m", "abc", "level_spacing_m"), ("count", 0, "levels")):
        records = json.loads(r.output)
        records[0]["context"]["levels"][field] = value
        plan = tmp_path / f"plan-{field}.json"
        plan.write_text(json.dumps(records))
        out = tmp_path / "plan.scn"
        bad = _cli("export", "bluesky", str(plan), "--out", str(out))
        assert bad.exit_code != 0
        assert f"{name}: got {value!r}" in bad.output
        assert "Traceback" not in bad.output
        assert not out.exists()
