"""Plans say whether they are proven optimal (JSON, the plan table, results.csv, the report)."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from conftest import line_network

from skyroute.cli.main import main
from skyroute.model.evaluate import Context
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.plan import Plan
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, WindSeries
from skyroute.planners import get_planner, planner_names
from skyroute.simulation.report import unproven_counts

REQ = Request("r", "L0", "L3", 0.0, 0.5)


def _net():
    return line_network(4500.0, n=4, pads=1)  # L0 -> L3 needs a stop at L1 and at L2


@pytest.mark.parametrize("engine", ["python", "numba"])
def test_constant_wind_landed_waits_are_proven(engine: str, m100) -> None:
    cal = MemoryPadCalendar.for_network(_net().pads)
    cal.reserve(1, 0, 0.0, 550.0)  # a wait at L1
    plan = get_planner("optimal", engine=engine).plan(Context(_net(), m100, calendar=cal), REQ)
    assert plan.delivered
    assert plan.wait_s > 0
    assert plan.proven_optimal is True
    assert plan.to_dict()["proven_optimal"] is True


def test_heuristics_claim_nothing(m100) -> None:
    ctx = Context(_net(), m100)
    for name in planner_names():
        plan = get_planner(name).plan(ctx, REQ)
        assert plan.to_dict()["proven_optimal"] is (True if name == "optimal" else None), name


def test_a_wind_series_is_proven_by_the_search_with_ground_waits(m100) -> None:
    series = WindSeries((0.0, 600.0), (2.0, 7.0), (0.0, 90.0))
    plan = get_planner("optimal").plan(Context(_net(), m100, series), REQ)
    assert plan.delivered
    assert plan.proven_optimal is True
    hover = Context(_net(), m100, series, hover_while_waiting=True)  # the reference search
    assert get_planner("optimal").plan(hover, REQ).proven_optimal is False
    steady = WindSeries((0.0, 600.0), (2.0, 2.0), (0.0, 0.0))  # two rows, one wind
    assert get_planner("optimal").plan(Context(_net(), m100, steady), REQ).proven_optimal is True
    assert get_planner("optimal").plan(
        Context(_net(), m100, ConstantWind(2.0, 0.0)), REQ).proven_optimal is True


def test_hovering_waits_that_slow_the_plan_are_not_proven(m100) -> None:
    cal = MemoryPadCalendar.for_network(_net().pads)
    cal.reserve(1, 0, 0.0, 550.0)  # the drone lands at L1 at 450 s and hovers 100 s
    hover = Context(_net(), m100, calendar=cal, hover_while_waiting=True)
    plan = get_planner("optimal").plan(hover, REQ)
    assert plan.delivered
    assert plan.stops[0].wait_energy_j > 0
    assert plan.arrival_s > plan.extra["label_arrival_s"]  # the search did not see the drain
    assert plan.proven_optimal is False
    free = Context(_net(), m100, hover_while_waiting=True)  # hovering, but no wait
    assert get_planner("optimal").plan(free, REQ).proven_optimal is True


def test_out_of_budget_is_not_proven(m100) -> None:
    plan = get_planner("optimal", max_expansions=1).plan(Context(_net(), m100), REQ)
    assert not plan.delivered
    assert plan.proven_optimal is False


def test_proven_infeasible_unless_hovering_in_a_changing_wind(m100) -> None:
    far = line_network(9000.0, n=3, pads=1)  # every leg beyond the battery
    req = Request("r", "L0", "L2", 0.0, 0.5)
    plan = get_planner("optimal").plan(Context(far, m100), req)
    assert not plan.delivered
    assert plan.proven_optimal is True
    series = WindSeries((0.0, 600.0), (2.0, 7.0), (0.0, 90.0))
    failed = get_planner("optimal").plan(Context(far, m100, series), req)
    assert failed.reason.startswith("no route")
    assert failed.proven_optimal is True
    hover = Context(far, m100, series, hover_while_waiting=True)
    assert get_planner("optimal").plan(hover, req).proven_optimal is False


def test_cli_json_and_table_show_the_flag(tmp_path: Path) -> None:
    wind = tmp_path / "w.csv"
    wind.write_text("time_s,speed_mps,from_deg\n0,2,90\n1200,9,270\n")
    base = ["plan", "--distance-scale", "50", "--source", "S05", "--destination", "S16",
            "--payload-kg", "1.0", "--planner"]
    out = CliRunner().invoke(main, [*base, "optimal", "--json", "--wind-file", str(wind)])
    assert out.exit_code == 0, out.output
    assert json.loads(out.output)[0]["proven_optimal"] is True  # the search waits on the ground
    out = CliRunner().invoke(main, [*base, "optimal", "--json"])
    assert json.loads(out.output)[0]["proven_optimal"] is True
    table = CliRunner().invoke(main, [*base, "optimal", "--wind-file", str(wind)])
    assert table.exit_code == 0, table.output
    header, row = _table_cells(table.output, "planner"), _table_cells(table.output, "optimal")
    assert row[header.index("proven optimal")] == "yes"
    table = CliRunner().invoke(main, [*base, "los"])
    assert _table_cells(table.output, "los")[header.index("proven optimal")] == "-"


def _table_cells(text: str, first: str) -> list[str]:
    """The cells of the table row whose first cell is ``first``."""
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().replace("┃", "│").strip("│").split("│")]
        if cells[0] == first:
            return cells
    raise AssertionError(f"no row starting with {first!r} in\n{text}")


def _p(i: int, planner: str, proven: bool | None) -> Plan:
    return Plan(Request(f"q{i}", "A", "B", 0.0, 0.0), planner, "delivered", "", route=("A", "B"),
                delivery_time_s=100.0, energy_j=1000.0, proven_optimal=proven)


def test_report_counts_unproven_plans() -> None:
    plans = {"los": [_p(i, "los", None) for i in range(4)],
             "optimal": [_p(0, "optimal", True), _p(1, "optimal", False),
                         _p(2, "optimal", False), _p(3, "optimal", True)]}
    assert unproven_counts(plans) == {"optimal": (2, 4)}


def test_results_csv_has_the_flag(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = CliRunner().invoke(main, ["experiment", "--requests", "4", "--seed", "3",
                                       "--planners", "los,optimal", "--out", str(out)])
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader(io.StringIO((out / "results.csv").read_text())))
    flags = {(r["planner"], r["proven_optimal"]) for r in rows}
    assert flags == {("los", ""), ("optimal", "1")}
    report = (out / "report.md").read_text()
    assert "Plans not proven optimal" in report
    assert "optimal 0 of 4" in report
