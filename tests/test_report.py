"""The experiment report's sections (skyroute.simulation.report) on a hand-made result.

No experiment runs here: a three-station line, four requests and two planners' plans are
written out by hand, so every number the report prints is known in advance (the tests of a
whole experiment's report are in tests/test_experiment.py).

The line L0 - L1 - L2 runs north, 1000 m between neighbours (4 directed segments). Requests:
r0 L0->L2 (los flies through L1 in 200 s; dijkstra stops at L1, waits 50 s and charges
300 s: 550 s), r1 L0->L1 (los 60 s; dijkstra fails, "budget"), r2 L2->L0 (both fail: los
"no route", dijkstra "stranded"), r3 L1->L0 (los fails, "stranded"; dijkstra 60 s).
"""

from __future__ import annotations

import dataclasses
import math

import pytest
from conftest import line_network

from skyroute.model.drones import get_drone
from skyroute.model.network import Network
from skyroute.model.plan import Flight, Plan, Stop
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind
from skyroute.simulation.experiment import ExperimentConfig, ExperimentResult
from skyroute.simulation.report import (
    TABLE_HEADER,
    Summary,
    claim_lines,
    claims,
    markdown_table,
    recharging_lines,
    regime_lines,
    render_markdown,
    sensitivity_lines,
    summarise,
    table_rows,
    unproven_counts,
    verdict_lines,
)
from skyroute.simulation.sensitivity import ScaleOutcome

DRONE = get_drone("m100")
CAP = DRONE.capacity_j


def _fly(a: str, b: str, t0: float, t1: float, length: float = 1000.0) -> Flight:
    return Flight(a, b, t0, t1, length, 1000.0, 1.0, 0.9, 0.0)


def _ok(req: Request, planner: str, legs: list, energy_pct: float, ms: float,
        proven: bool | None = None) -> Plan:
    route = tuple([legs[0].origin] + [leg.target for leg in legs if isinstance(leg, Flight)])
    end = legs[-1].arrive_s
    return Plan(req, planner, "delivered", "", legs=tuple(legs), route=route,
                delivery_time_s=end - req.release_s, energy_j=energy_pct / 100.0 * CAP,
                compute_ms=ms, proven_optimal=proven)


def _fail(req: Request, planner: str, reason: str, ms: float) -> Plan:
    return Plan(req, planner, "unsuccessful", reason, compute_ms=ms)


REQS = [Request("r0", "L0", "L2", 0.0, 0.0), Request("r1", "L0", "L1", 100.0, 0.25),
        Request("r2", "L2", "L0", 200.0, 0.5), Request("r3", "L1", "L0", 300.0, 0.0)]


def _plans() -> dict[str, list[Plan]]:
    r0, r1, r2, r3 = REQS
    los = [
        _ok(r0, "los", [_fly("L0", "L1", 0.0, 100.0), _fly("L1", "L2", 100.0, 200.0)], 10.0, 1.0),
        _ok(r1, "los", [_fly("L0", "L1", 100.0, 160.0)], 5.0, 2.0),
        _fail(r2, "los", "no route: nothing flies", 3.0),
        _fail(r3, "los", "stranded: at L1", 10.0),
    ]
    stop = Stop("L1", 100.0, 50.0, 300.0, 450.0, 0, 0.5, 1.0)
    dij = [
        _ok(r0, "dijkstra", [_fly("L0", "L1", 0.0, 100.0), stop,
                             _fly("L1", "L2", 450.0, 550.0)], 30.0, 4.0),
        _fail(r1, "dijkstra", "budget: out of labels", 5.0),
        _fail(r2, "dijkstra", "stranded: at L1", 6.0),
        _ok(r3, "dijkstra", [_fly("L1", "L0", 300.0, 360.0)], 6.0, 7.0),
    ]
    return {"los": los, "dijkstra": dij}


def _network(scale: float = 1.0) -> Network:
    return line_network(1000.0, n=3).scaled(scale)


def _result(**config) -> ExperimentResult:
    cfg = ExperimentConfig(**{"requests": 4, "seed": 7, "planners": ("los", "dijkstra"),
                              "distance_scale": 1.0, **config})
    return ExperimentResult(
        config=cfg,
        network=_network(cfg.distance_scale),
        drone=DRONE,
        requests=list(REQS),
        winds={r.id: ConstantWind(0.0, 0.0) for r in REQS},
        plans=_plans(),
        intermediate_nodes={"r0": 1, "r1": 0, "r2": 1, "r3": 0},
        wall_s=1.25,
    )


# ------------------------------------------------------------------ summary table
def test_summary_of_one_planner() -> None:
    s = summarise("dijkstra", _plans()["dijkstra"], CAP)
    assert (s.planner, s.requests, s.delivered) == ("dijkstra", 4, 2)
    assert s.success_pct == 50.0
    # deliveries of 550 s and 60 s
    assert s.mean_h == pytest.approx(305.0 / 3600.0)
    assert s.median_h == pytest.approx(305.0 / 3600.0)
    assert s.p95_h == pytest.approx((60.0 + 0.95 * 490.0) / 3600.0)  # linear interpolation
    assert s.energy_pct == pytest.approx(18.0)  # 30 % and 6 %
    assert s.stops == 0.5
    assert s.wait_h == pytest.approx(25.0 / 3600.0)
    assert s.compute_ms_mean == pytest.approx(5.5)  # over all four: 4, 5, 6, 7
    assert s.compute_ms_median == pytest.approx(5.5)


def test_summary_of_a_planner_that_delivered_nothing() -> None:
    failed = [p for p in _plans()["los"] if not p.delivered]
    s = summarise("los", failed, CAP)
    assert (s.requests, s.delivered, s.success_pct) == (2, 0, 0.0)
    for value in (s.mean_h, s.median_h, s.p95_h, s.energy_pct, s.stops, s.wait_h):
        assert math.isnan(value)
    assert s.compute_ms_mean == 6.5
    assert s.compute_ms_median == 6.5
    nothing = summarise("x", [], CAP)
    assert nothing.requests == 0
    assert math.isnan(nothing.success_pct)
    assert math.isnan(nothing.compute_ms_mean)


def test_table_rows_round_each_column() -> None:
    s = Summary("p", 3, 2, 1.234, 1.0, 2.5, 12.34, 0.5, 0.126, 4.5, 3.254)
    assert table_rows([s]) == [
        ["p", "66.7", "1.23", "1.00", "2.50", "12.3", "0.50", "0.13", "4.50", "3.25"]
    ]
    assert len(TABLE_HEADER) == 10
    assert TABLE_HEADER[1] == "success %"


def test_markdown_table() -> None:
    assert markdown_table(("a", "b"), [["1", "2"], ["3", "4"]]) == (
        "| a | b |\n|---|---|\n| 1 | 2 |\n| 3 | 4 |"
    )
    assert markdown_table(["only"], []) == "| only |\n|---|"


def test_unproven_counts_only_for_planners_that_claim_optimality() -> None:
    r = REQS[0]
    plans = {
        "optimal": [Plan(r, "optimal", "delivered", "", proven_optimal=True),
                    Plan(r, "optimal", "delivered", "", proven_optimal=False),
                    Plan(r, "optimal", "unsuccessful", "x", proven_optimal=None),
                    Plan(r, "optimal", "delivered", "", proven_optimal=False)],
        "los": [Plan(r, "los", "delivered", "")],
        "exact": [Plan(r, "exact", "delivered", "", proven_optimal=True)],
    }
    assert unproven_counts(plans) == {"optimal": (2, 4), "exact": (0, 1)}


# ------------------------------------------------------------------ regime section
def test_regime_section() -> None:
    lines = regime_lines(_result())
    assert lines[:2] == ["## Regime", ""]
    assert lines[-1] == ""
    text = "\n".join(lines)
    assert "| planner | delivered | flown-through nodes | per plan | plans with any |" in lines
    # los delivered r0 (through L1) and r1; dijkstra r0 (stops at L1) and r3
    assert "| los | 2 | 1 | 0.50 | 50.0 % |" in lines
    assert "| dijkstra | 2 | 0 | 0.00 | 0.0 % |" in lines
    # 1 km segments: the m100 flies every one at each payload level
    assert ("Segments one full battery flies from take-off to landing (above the reserve), "
            "per payload: 0 kg 100.0 %, 0.25 kg 100.0 %, 0.5 kg 100.0 %.") in lines
    assert "Requests no planner delivered: 1 of 4 (stranded (dijkstra): 1)." in lines
    assert ("LOS (Algorithm 1, no revisits) strands itself on 1 of 4 requests (25.0 %) that "
            "another planner delivered; 2 unsuccessful in all.") in lines
    assert ("Where the delivery time goes (mean hours over the 1 requests every planner "
            "delivered):") in lines
    # r0 only: los 200 s of flight; dijkstra 200 s flight, 300 s charge, 50 s wait
    assert "| los | 0.056 | 0.000 | 0.000 | 0.056 |" in lines
    assert "| dijkstra | 0.056 | 0.083 | 0.014 | 0.153 |" in lines
    assert text.index("| los | 2 |") < text.index("| dijkstra | 2 |")


def test_regime_section_when_every_request_was_delivered_and_without_los() -> None:
    result = _result()
    plans = {"dijkstra": [p for p in result.plans["dijkstra"] if p.delivered]}
    only = dataclasses.replace(result, plans=plans, requests=[REQS[0], REQS[3]])
    lines = regime_lines(only)
    assert "Every request was delivered by at least one planner." in lines
    assert not any(line.startswith("LOS (Algorithm 1") for line in lines)
    assert "| dijkstra | 2 | 0 | 0.00 | 0.0 % |" in lines
    # the split is over both requests: flight 200 s and 60 s (mean 130 s), charge 150 s,
    # wait 25 s
    assert "| dijkstra | 0.036 | 0.042 | 0.007 | 0.085 |" in lines
    none = dataclasses.replace(result, plans={"dijkstra": []}, requests=[])
    assert "| dijkstra | 0 | 0 | nan | nan % |" in regime_lines(none)


# ------------------------------------------------------------------ settings and header
def test_settings_lines() -> None:
    text = render_markdown(_result(distance_scale=10.0, background_utilisation=0.25,
                                   requests_per_day=150.0, wind_speed_mps=6.5,
                                   wind_from_deg=45.0), [], None)
    lines = text.splitlines()
    start = lines.index("## Settings")
    settings = lines[start + 2:lines.index("## Summary")]
    assert settings[0] == "- preset: paper"
    # farthest pair L0-L2: 2 km geometric, 20 km at x10; longest segment 1 km, 10 km flown
    assert settings[1] == (
        "- network: line (3 stations, 0 no-fly zones, 4 segments), distance scale 10 "
        "(farthest station pair 20.0 km, longest segment 10.0 km flown)"
    )
    assert settings[2] == "- pads: 3 from the network file"
    assert settings[3] == (
        f"- drone: m100, 130.0 Wh, reserve 0 % (set), ground speed 10 m/s, full charge in "
        f"40 min, energy model {DRONE.energy_model.name}"
    )
    assert settings[4] == (
        "- requests: 4 (seed 7), Poisson arrivals over working days 08:00-18:00, 150 per day "
        "on average; payloads 0, 0.25, 0.5 kg"
    )
    assert settings[5] == "- wind: 6.5 m/s from 45 deg"
    assert settings[6] == "- background pad utilisation: 25 %"
    assert settings[7] == "- planners: los, dijkstra"
    assert settings[8] == "- simulation wall time: 1.2 s"


def test_settings_lines_with_overrides_and_a_wind_sweep() -> None:
    text = render_markdown(_result(pads_per_station=2, reserve_pct=None, wind_sweep=True,
                                   full_charge_s=1800.0, wind_speed_mps=4.0), [], None)
    assert "- pads: 2 per station (override)" in text
    assert "reserve 20 % (the catalogue drone's)" in text
    assert "full charge in 30 min" in text
    assert "- wind: each request one of the eight compass directions at 4 m/s" in text


def test_the_summary_table_and_the_reasons_of_failure() -> None:
    result = _result()
    summaries = [summarise(n, p, CAP) for n, p in result.plans.items()]
    text = render_markdown(result, summaries, None)
    assert text.startswith("# skyroute experiment report\n\n## The seed's claims in one regime "
                           "(x1)\n")
    assert markdown_table(TABLE_HEADER, table_rows(summaries)) in text
    assert ("Unsuccessful requests by planner and reason: dijkstra: budget 1; dijkstra: "
            "stranded 1; los: no route 1; los: stranded 1.") in text
    assert "Plans not proven optimal" not in text
    assert ("Figure (c): no request has two delivered routes of the same length and stops "
            "that differ enough in wind") in text
    for figure in ("fig_a_delivery_time_vs_nodes", "fig_b_energy_vs_relative_wind",
                   "fig_c_alternative_paths", "fig_d_energy_vs_nodes", "fig_e_summary_table"):
        assert f"]({figure}.png)" in text
    assert text.index("## Settings") < text.index("## Summary") < text.index("## Regime")
    assert text.index("## Regime") < text.index("## The seed's claims, as measured here")
    assert text.index("## The seed's claims, as measured here") < text.index("## Figures")


def test_report_names_the_figure_pair_and_the_unproven_plans() -> None:
    result = _result()
    plans = result.plans
    r0 = REQS[0]
    proven = [dataclasses.replace(p, planner="optimal", proven_optimal=k != 1)
              for k, p in enumerate(plans["dijkstra"])]
    withopt = dataclasses.replace(result, plans={**plans, "optimal": proven})
    pair = (plans["los"][0], plans["dijkstra"][0])
    assert pair[0].request is r0
    text = render_markdown(withopt, [], pair)
    assert ("Figure (c) shows request r0: los flies L0 L1 L2 and dijkstra flies L0 L1 L2 "
            "(the pair of `wind.pair`).") in text
    assert ("Plans not proven optimal (a wind series, hovering waits that slowed the plan, or "
            "the search budget): optimal 1 of 4.") in text


# ------------------------------------------------------------------ claims and regimes
def test_claims_of_a_run() -> None:
    keys = [c.key for c in claims(_result())]
    assert keys == [
        "time.exhaustive_fastest", "time.los_faster", "time.flagships_identical",
        "time.energy_bf_low_counts", "energy.flagships_below_los",
        "energy.energy_bf_below_flagships", "energy.exhaustive_lowest",
        "wind.crosswind_costliest", "beyond.optimal_fastest", "beyond.exhaustive_vs_optimal",
    ]
    verdict = {c.key: c.verdict for c in claims(_result())}
    # on r0, the one request both delivered: los 200 s, dijkstra 550 s; energy 10 % vs 30 %
    assert verdict["time.los_faster"] == "confirmed"
    assert verdict["energy.flagships_below_los"] == "contradicted"
    assert verdict["time.exhaustive_fastest"] == "not checked"


def _variant(result: ExperimentResult) -> ExperimentResult:
    r0, r1, r2, r3 = REQS
    literal = [
        _ok(r0, "los_literal", [_fly("L0", "L1", 0.0, 150.0), _fly("L1", "L2", 150.0, 360.0)],
            10.0, 1.0),
        _fail(r1, "los_literal", "cycle: L0 L1 L0", 1.0),
        _fail(r2, "los_literal", "cycle: L2", 1.0),
        _fail(r3, "los_literal", "cycle: L1", 1.0),
    ]
    return dataclasses.replace(result, plans={**result.plans, "los_literal": literal})


def test_claims_section_with_the_los_variants() -> None:
    lines = claim_lines(_variant(_result(distance_scale=10.0)))
    assert lines[:2] == ["## The seed's claims, as measured here", ""]
    assert "### Evidence at x10" in lines
    variants = [line for line in lines if line.startswith("LOS variants")]
    # r0 is the only request both delivered: 360 s (0.100 h) against 200 s (0.056 h)
    assert variants == [
        "LOS variants at x10 (los_literal: Algorithm 1 as printed, revisits allowed, stopped "
        "if it cycles; los_recharge_aware: not the seed's, its time to go also counts the "
        "recharging the remaining straight line needs): los_literal 0.100 h vs los 0.056 h on "
        "the 1 requests both delivered, unsuccessful 3 vs 2."
    ]
    assert lines[-1] == ""
    plain = claim_lines(_result(distance_scale=10.0))
    assert not any(line.startswith("LOS variants") for line in plain)
    no_los = _variant(_result())
    no_los = dataclasses.replace(no_los, plans={k: v for k, v in no_los.plans.items()
                                                if k != "los"})
    assert not any(line.startswith("LOS variants") for line in claim_lines(no_los))


def _heavy(result: ExperimentResult, scale: float) -> ExperimentResult:
    """The same run as a recharging regime at ``scale``: r0 by los 2.0 batteries, 40 km."""
    r0 = REQS[0]
    big = [_ok(r0, "los", [_fly("L0", "L1", 0.0, 100.0, 20_000.0),
                           _fly("L1", "L2", 100.0, 200.0, 20_000.0)], 200.0, 1.0),
           *result.plans["los"][1:]]
    cfg = dataclasses.replace(result.config, distance_scale=scale)
    return dataclasses.replace(result, config=cfg, network=_network(scale),
                               plans={**result.plans, "los": big})


def test_verdicts_in_both_regimes() -> None:
    base = _result(distance_scale=10.0)
    both = dataclasses.replace(base, recharging=_heavy(base, 50.0))
    lines = verdict_lines(both)
    assert lines[0] == "## The seed's claims in both regimes"
    intro = lines[2]
    assert intro.startswith("x10 is the one-battery regime (station distances span the seed's "
                            "0-30 km bands; one battery covers almost every trip); x50 is the "
                            "recharging regime,")
    # x10: 4 delivered plans, none above 1.9 batteries (the most is 30 %), all within 30 km;
    # x50: los's r0 uses 200 % of a battery over 40 km, so 1 of 4 above and 3 of 4 within
    assert ("x10: 0.0 % of delivered plans above 1.9 batteries, 100.0 % within 30 km flown; "
            "x50: 25.0 % of delivered plans above 1.9 batteries, 75.0 % within 30 km flown. "
            "Each claim is paraphrased, not quoted; its evidence is further down.") in intro
    header = lines[4]
    assert header == ("| claim (paraphrased, not quoted) | where in the seed | x10 | x50 | "
                      "what the data support |")
    one = verdict_lines(base)
    assert one[0] == "## The seed's claims in one regime (x10)"
    assert one[2].startswith("| claim (paraphrased, not quoted) | where in the seed | x10 |")
    assert one[-1] == ""


def test_recharging_section() -> None:
    base = _result(distance_scale=10.0)
    assert recharging_lines(base) == []
    heavy = _heavy(base, 50.0)
    lines = recharging_lines(dataclasses.replace(base, recharging=heavy))
    assert lines[:4] == ["## The recharging regime (x50)", "",
                         "Its rows are in `results_recharging.csv` (the columns of "
                         "`results.csv`).", ""]
    assert "- network: line (3 stations, 0 no-fly zones, 4 segments), distance scale 50 " \
           "(farthest station pair 100.0 km, longest segment 50.0 km flown)" in lines
    summaries = [summarise(n, p, CAP) for n, p in heavy.plans.items()]
    assert markdown_table(TABLE_HEADER, table_rows(summaries)) in lines
    assert "### Regime at x50" in lines
    assert "## Regime" not in lines


def test_sensitivity_section() -> None:
    assert sensitivity_lines(_result()) == []
    outcome = ScaleOutcome(scale=20.0, requests=40, common=30,
                           time_h={"los": 1.5, "dijkstra": 2.0},
                           energy_pct={"los": 50.0, "dijkstra": 40.0},
                           delivered={"los": 35, "dijkstra": 32},
                           flown_through={"los": 0.5, "dijkstra": 0.0},
                           verdicts={"time.los_faster": "confirmed"})
    lines = sensitivity_lines(dataclasses.replace(_result(), sensitivity=[outcome]))
    assert lines[0] == "## Scale sensitivity"
    assert lines[2].startswith("The same settings at other distance scales, 40 requests each "
                               "(drawn with the same seed;")
    table = lines[4]
    assert "| los | 1.50 / 50 |" in table
    assert "| requests (common) | 40 (30) |" in table
    assert "| `time.los_faster` | yes |" in table
    assert "| `energy.flagships_below_los` | - |" in table
    assert lines[-1] == ""


# ------------------------------------------------------------------ the report's fixed text
from conftest import points_network  # noqa: E402

from skyroute.simulation.conflicts import conflicts_section  # noqa: E402
from skyroute.simulation.deconfliction import (  # noqa: E402
    deconfliction_rows,
    deconfliction_section,
)


def _between(lines: list[str], first: str, last: str) -> list[str]:
    a = lines.index(first)
    return lines[a:lines.index(last, a) + 1]


def test_the_summary_note_and_the_blank_lines_between_sections() -> None:
    result = _result()
    summaries = [summarise(n, p, CAP) for n, p in result.plans.items()]
    lines = render_markdown(result, summaries, None).splitlines()
    assert lines[:3] == ["# skyroute experiment report", "",
                         "## The seed's claims in one regime (x1)"]
    i = lines.index("## Settings")
    assert lines[i - 1:i + 2] == ["", "## Settings", ""]
    j = lines.index("## Summary")
    assert lines[j - 1:j + 2] == ["", "## Summary", ""]
    assert lines[j + 2] == "| " + " | ".join(TABLE_HEADER) + " |"
    note = lines.index("Times, energies and stops are over each planner's delivered requests, "
                       "compute times over all its requests; the claims below compare planners "
                       "on the requests both delivered. Each planner runs on its own copy of "
                       "the pad calendars, so its earlier choices shape the waits its later "
                       "requests meet.")
    assert lines[note - 1] == ""
    assert lines[note + 1:note + 3] == ["", "## Regime"]


def test_the_figures_block() -> None:
    lines = render_markdown(_result(), [], None).splitlines()
    block = _between(lines, "## Figures", "![(e)](fig_e_summary_table.png)")
    assert block == [
        "## Figures", "",
        "![(a)](fig_a_delivery_time_vs_nodes.png)", "",
        "![(b)](fig_b_energy_vs_relative_wind.png)", "",
        "Figure (c): no request has two delivered routes of the same length and stops that "
        "differ enough in wind (`skyroute.simulation.pairs`), so none is drawn.", "",
        "![(c)](fig_c_alternative_paths.png)", "",
        "![(d)](fig_d_energy_vs_nodes.png)", "",
        "![(e)](fig_e_summary_table.png)",
    ]
    k = lines.index("![(e)](fig_e_summary_table.png)")
    assert lines[k + 1] == ""
    # before the figures: the reasons, then a blank line (and the sensitivity section, empty)
    f = lines.index("## Figures")
    assert lines[f - 1] == ""
    assert lines[f - 2].startswith("Unsuccessful requests by planner and reason: ")
    pair = (_plans()["los"][0], _plans()["dijkstra"][0])
    lines = render_markdown(_result(), [], pair).splitlines()
    c = lines.index("![(c)](fig_c_alternative_paths.png)")
    assert lines[c - 3:c] == ["", "Figure (c) shows request r0: los flies L0 L1 L2 and dijkstra "
                              "flies L0 L1 L2 (the pair of `wind.pair`).", ""]


def test_the_conflicts_and_deconfliction_sections_close_the_report() -> None:
    result = _result(deconflict=True, conflict_headway_s=45.0)
    text = render_markdown(result, [], None)
    section = conflicts_section(result.plans, 45.0, result.network, True)
    assert text.endswith("\n" + section)
    assert "## Deconfliction" not in text
    free = dataclasses.replace(result, undeconflicted=_plans())
    text = render_markdown(free, [], None)
    rows = deconfliction_rows(free.network, free.plans, _plans(), 45.0)
    tail = "\n" + section + "\n\n" + deconfliction_section(rows, 45.0)
    assert text.endswith(tail)
    assert text.startswith("# skyroute experiment report\n")


def test_reasons_are_counted_and_unproven_planners_listed() -> None:
    result = _result()
    r = REQS
    los = [*result.plans["los"][:3], _fail(r[3], "los", "no route: again", 1.0)]
    plans = {**result.plans, "los": los}
    plans["optimal"] = [dataclasses.replace(p, planner="optimal", proven_optimal=False)
                        for p in result.plans["dijkstra"]]
    plans["exact"] = [dataclasses.replace(p, planner="exact", proven_optimal=k > 0)
                      for k, p in enumerate(result.plans["dijkstra"])]
    text = render_markdown(dataclasses.replace(result, plans=plans), [], None)
    assert text.startswith("# skyroute experiment report\n")
    assert ("Unsuccessful requests by planner and reason: dijkstra: budget 1; dijkstra: "
            "stranded 1; exact: budget 1; exact: stranded 1; los: no route 2; optimal: budget 1; "
            "optimal: stranded 1.") in text
    assert "the search budget): optimal 4 of 4; exact 1 of 4." in text


def test_settings_of_a_network_without_segments_and_of_a_far_one() -> None:
    lonely = points_network([(0.0, 0.0), (5000.0, 0.0)], 100.0)
    text = render_markdown(dataclasses.replace(_result(), network=lonely, plans={},
                                               requests=[]), [], None)
    assert ("- network: hand (2 stations, 0 no-fly zones, 0 segments), distance scale 1 "
            "(farthest station pair 5.0 km, longest segment nan km flown)") in text
    # stations east of each other: the farthest pair is 2 km apart, x100 200 km
    east = points_network([(0.0, 0.0), (1000.0, 0.0), (2000.0, 0.0)], 1100.0).scaled(100.0)
    text = render_markdown(dataclasses.replace(_result(background_utilisation=0.9),
                                               network=east, plans={}, requests=[]),
                           [], None)
    assert "(farthest station pair 200.0 km, longest segment 100.0 km flown)" in text
    assert "- background pad utilisation: 90 %" in text


def test_shares_above_the_battery_and_within_30_km_at_their_edges() -> None:
    base = _result(distance_scale=10.0)
    r0, r1 = REQS[:2]
    edge = [_ok(r0, "los", [_fly("L0", "L1", 0.0, 100.0, 15_000.0),
                            _fly("L1", "L2", 100.0, 200.0, 15_000.0)], 190.0, 1.0),
            _ok(r1, "los", [_fly("L0", "L1", 100.0, 160.0, 30_000.5)], 190.5, 1.0),
            *base.plans["los"][2:]]
    run = dataclasses.replace(base, config=dataclasses.replace(base.config, distance_scale=20.0),
                              plans={"los": edge})
    intro = verdict_lines(dataclasses.replace(base, recharging=run))[2]
    # r0: 1.9 batteries exactly (not above) and 30 km exactly (within); r1: above, beyond
    assert ("x20: 50.0 % of delivered plans above 1.9 batteries, 50.0 % within 30 km "
            "flown.") in intro
    nothing = dataclasses.replace(run, plans={"los": [_fail(r, "los", "no route: x", 1.0)
                                                      for r in REQS]})
    intro = verdict_lines(dataclasses.replace(base, recharging=nothing))[2]
    assert ("x20: nan % of delivered plans above 1.9 batteries, nan % within 30 km "
            "flown.") in intro


def test_verdict_intro_in_full() -> None:
    base = _result(distance_scale=10.0)
    lines = verdict_lines(dataclasses.replace(base, recharging=_heavy(base, 50.0)))
    assert lines[1] == ""
    assert lines[2] == (
        "x10 is the one-battery regime (station distances span the seed's 0-30 km bands; one "
        "battery covers almost every trip); x50 is the recharging regime, the smallest whole "
        "scale at which more than 10 % of station pairs need more than 1.9 batteries on their "
        "shortest path, some pair lies beyond 30 km, and most still within it (the seed's "
        "Figure 3(c) paths use 190 % and 273.5 % of a battery, and it kept only the first two "
        "15 km groups; `skyroute.simulation.regime.recharging_scale`). x10: 0.0 % of delivered "
        "plans above 1.9 batteries, 100.0 % within 30 km flown; x50: 25.0 % of delivered plans "
        "above 1.9 batteries, 75.0 % within 30 km flown. Each claim is paraphrased, not quoted; "
        "its evidence is further down.")
    assert lines[3] == ""
    assert lines[-1] == ""
    one = verdict_lines(base)
    assert one[1] == ""


def test_claims_intro_and_both_los_variants() -> None:
    result = _variant(_result(distance_scale=10.0))
    r0, r1, r2, r3 = REQS
    aware = [_ok(r0, "los_recharge_aware", [_fly("L0", "L2", 0.0, 180.0)], 9.0, 1.0),
             _ok(r1, "los_recharge_aware", [_fly("L0", "L1", 100.0, 172.0)], 9.0, 1.0),
             _fail(r2, "los_recharge_aware", "no route: x", 1.0),
             _fail(r3, "los_recharge_aware", "no route: x", 1.0)]
    result = dataclasses.replace(result, plans={**result.plans, "los_recharge_aware": aware})
    lines = claim_lines(result)
    assert lines[:4] == [
        "## The seed's claims, as measured here", "",
        "Each claim is checked on the requests every planner it names delivered; the verdicts "
        "are in the first table.", "",
    ]
    (variants,) = [line for line in lines if line.startswith("LOS variants")]
    # los_recharge_aware against los on r0 and r1: (180 + 72) / 2 s against (200 + 60) / 2 s
    assert variants.endswith(
        "needs): los_literal 0.100 h vs los 0.056 h on the 1 requests both delivered, "
        "unsuccessful 3 vs 2; los_recharge_aware 0.035 h vs los 0.036 h on the 2 requests both "
        "delivered, unsuccessful 2 vs 2.")


def test_sensitivity_intro_in_full() -> None:
    outcome = ScaleOutcome(scale=20.0, requests=40, common=30, time_h={"los": 1.5},
                           energy_pct={"los": 50.0}, delivered={"los": 35},
                           flown_through={"los": 0.5}, verdicts={})
    lines = sensitivity_lines(dataclasses.replace(_result(), sensitivity=[outcome]))
    assert lines[1] == ""
    assert lines[2] == (
        "The same settings at other distance scales, 40 requests each (drawn with the same "
        "seed; fewer than the main run to keep the job short). Mean delivery time [h] / energy "
        "[% of a battery] on the requests every planner delivered at that scale, then each core "
        "claim's verdict (yes: confirmed, no: contradicted, -: not checked; the claims are "
        "paraphrased in the first table).")
    assert lines[3] == ""
    assert lines[5] == ""
    assert len(lines) == 6


def test_recharging_section_blank_lines() -> None:
    base = _result(distance_scale=10.0)
    lines = recharging_lines(dataclasses.replace(base, recharging=_heavy(base, 50.0)))
    table = next(i for i, line in enumerate(lines) if line.startswith("| planner | success %"))
    assert lines[table - 1] == ""
    assert lines[table - 2].startswith("- simulation wall time: ")
    regime = lines.index("### Regime at x50")
    assert lines[regime - 1] == ""
    assert lines[regime - 2].splitlines()[-1].startswith("| dijkstra | ")  # the table


def test_regime_section_in_full_when_los_strands_itself() -> None:
    result = _result()
    _, r1, r2, r3 = REQS
    los = [_fail(r, "los", "stranded: at L1", 1.0) for r in REQS]
    dij = [*result.plans["dijkstra"][:1],
           _ok(r1, "dijkstra", [_fly("L0", "L1", 100.0, 160.0)], 5.0, 1.0),
           _fail(r2, "dijkstra", "budget: out of labels", 1.0),
           _fail(r3, "dijkstra", "stranded: at L1", 1.0)]
    lines = regime_lines(dataclasses.replace(result, plans={"los": los, "dijkstra": dij}))
    assert lines == [
        "## Regime", "",
        "Nodes flown through without stopping (the mechanism the seed credits for LOS), per "
        "delivered plan:", "",
        "| planner | delivered | flown-through nodes | per plan | plans with any |",
        "|---|---|---|---|---|",
        "| los | 0 | 0 | nan | nan % |",
        "| dijkstra | 2 | 0 | 0.00 | 0.0 % |",
        "",
        "Segments one full battery flies from take-off to landing (above the reserve), per "
        "payload: 0 kg 100.0 %, 0.25 kg 100.0 %, 0.5 kg 100.0 %.",
        "",
        "Requests no planner delivered: 2 of 4 (budget (dijkstra): 1; stranded (dijkstra): 1).",
        "",
        "LOS (Algorithm 1, no revisits) strands itself on 2 of 4 requests (50.0 %) that another "
        "planner delivered; 4 unsuccessful in all.",
        "",
        "Where the delivery time goes (mean hours over the 0 requests every planner delivered):",
        "",
        "| planner | flight h | charge h | wait h | total h |",
        "|---|---|---|---|---|",
        "| los | nan | nan | nan | nan |",
        "| dijkstra | nan | nan | nan | nan |",
        "",
    ]


def test_blank_lines_around_the_failure_notes_and_the_variants() -> None:
    result = _result()
    plans = {**result.plans, "optimal": [dataclasses.replace(p, planner="optimal",
                                                             proven_optimal=False)
                                         for p in result.plans["dijkstra"]]}
    lines = render_markdown(dataclasses.replace(result, plans=plans), [], None).splitlines()
    unproven = next(i for i, s in enumerate(lines) if s.startswith("Plans not proven optimal"))
    reasons = next(i for i, s in enumerate(lines) if s.startswith("Unsuccessful requests by"))
    assert lines[unproven - 1] == ""
    assert lines[reasons - 1] == ""
    claims_part = claim_lines(_variant(_result(distance_scale=10.0)))
    v = next(i for i, s in enumerate(claims_part) if s.startswith("LOS variants"))
    assert claims_part[v + 1:] == ["", ""]
