"""Figure rules: figure (c)'s pair, merged identical curves, labels that do not overlap."""

from __future__ import annotations

import numpy as np
import pytest

from skyroute.io.geojson import load_network
from skyroute.model.plan import Flight, Plan
from skyroute.model.request import Request
from skyroute.simulation.figures import group_identical, pick_alternatives
from skyroute.viz.labels import place_labels
from skyroute.viz.maps import new_figure


def _plan(rid: str, planner: str, route: tuple[str, ...], km: float, winds: list[float]) -> Plan:
    per = km * 1000.0 / len(winds)
    legs = tuple(
        Flight(route[min(i, len(route) - 2)], route[min(i + 1, len(route) - 1)], 0.0, 1.0, per,
               1.0, 1.0, 0.9, w)
        for i, w in enumerate(winds)
    )
    req = Request(rid, route[0], route[-1], 0.0, 0.5)
    return Plan(req, planner, "delivered", "", legs, route, 3600.0, 1000.0)


def test_pair_rule_near_equal_length_largest_wind_difference() -> None:
    a, b = ("S", "X", "D"), ("S", "Y", "D")
    plans = {
        "p": [
            _plan("q1", "p", a, 10.0, [0.0, 0.0]),      # huge wind gap but 20 % longer
            _plan("q2", "p", a, 10.0, [10.0, 20.0]),    # mean |wind| 15
            _plan("q3", "p", a, 10.0, [0.0, 10.0]),     # mean |wind| 5
            _plan("q4", "p", a, 10.0, [0.0, 0.0]),      # same route as the other planner
        ],
        "r": [
            _plan("q1", "r", b, 12.0, [180.0, 180.0]),
            _plan("q2", "r", b, 10.4, [-90.0, -100.0]),  # within 4 %: gap 95 - 15 = 80
            _plan("q3", "r", b, 9.6, [-170.0, 170.0]),   # within 4 %: gap 170 - 5 = 165
            _plan("q4", "r", a, 10.0, [180.0, 180.0]),
        ],
    }
    pa, pb = pick_alternatives(plans)
    assert (pa.request.id, pa.planner, pb.planner) == ("q3", "r", "p")  # facing the wind first
    # q3 no longer qualifies when its lengths differ by more than 5 %
    plans["r"][2] = _plan("q3", "r", b, 10.6, [-170.0, 170.0])
    pa, _ = pick_alternatives(plans)
    assert pa.request.id == "q2"
    # the signed circular mean would see no difference here: both routes' legs cancel out
    assert plans["p"][1].mean_abs_relative_wind_deg == pytest.approx(15.0)


def test_no_pair_without_different_routes() -> None:
    a = ("S", "X", "D")
    plans = {"p": [_plan("q1", "p", a, 10.0, [0.0])], "r": [_plan("q1", "r", a, 10.0, [90.0])]}
    assert pick_alternatives(plans) is None


def test_identical_curves_are_merged_and_named() -> None:
    nan = np.nan
    groups = group_identical({
        "dijkstra": np.array([1.0, nan, 3.0]),
        "los": np.array([1.0, 2.0, 3.0]),
        "floyd_warshall": np.array([1.0, nan, 3.0 + 1e-12]),
        "bellman_ford": np.array([1.0, nan, 3.1]),
    })
    assert [names for names, _ in groups] == [["dijkstra", "floyd_warshall"], ["los"],
                                              ["bellman_ford"]]


def _overlaps(boxes, markers) -> tuple[int, int]:
    between = sum(boxes[i].overlaps(boxes[j]) for i in range(len(boxes))
                  for j in range(i + 1, len(boxes)))
    on_markers = sum(b.overlaps(m) for i, b in enumerate(boxes)
                     for j, m in enumerate(markers) if i != j)
    return between, on_markers


def test_station_labels_avoid_each_other_and_the_stations() -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.transforms import Bbox

    net = load_network()
    x, y = list(net.x / 1000), list(net.y / 1000)
    fig, ax = new_figure(3.5, 3.5)  # crowded: the naive placement collides
    ax.scatter(x, y, s=20)
    ax.set_aspect("equal")
    ax.margins(0.06)
    anns = place_labels(ax, x, y, list(net.ids), fontsize=6)
    assert [a.get_text() for a in anns] == list(net.ids)
    renderer = FigureCanvasAgg(fig).get_renderer()
    pts = ax.transData.transform(np.column_stack([x, y]))
    markers = [Bbox.from_extents(px - 4, py - 4, px + 4, py + 4) for px, py in pts]
    assert _overlaps([a.get_window_extent(renderer) for a in anns], markers) == (0, 0)
    # the naive placement (every label up and to the right) does collide on this network
    naive = [ax.annotate(s, (u, v), xytext=(4, 3), textcoords="offset points", fontsize=6)
             for s, u, v in zip(net.ids, x, y, strict=True)]
    assert sum(_overlaps([a.get_window_extent(renderer) for a in naive], markers)) > 0
