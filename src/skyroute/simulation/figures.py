"""The experiment's figures (a)-(e)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from skyroute.model.plan import Plan
from skyroute.simulation.experiment import ExperimentResult
from skyroute.simulation.pairs import (
    PAIR_DISTANCE_TOLERANCE,
    PAIR_MIN_WIND_GAP_DEG,
    isolated_pairs,
    pick_pair,
)
from skyroute.simulation.report import (
    DISTANCE_BANDS_KM,
    TABLE_HEADER,
    WIND_BINS_DEG,
    Summary,
    table_rows,
)
from skyroute.viz.maps import PLAN_COLOURS, new_figure, save_png


def common_requests(plans: Mapping[str, Sequence[Plan]]) -> list[int]:
    """Positions of the requests every planner delivered."""
    names = list(plans)
    if not names:
        return []
    return [i for i in range(len(plans[names[0]])) if all(plans[n][i].delivered for n in names)]


def group_identical(curves: Mapping[str, np.ndarray]) -> list[tuple[list[str], np.ndarray]]:
    """Curves that are equal (NaN where NaN, values within 1e-9 relative), merged.

    Returns (names, curve) in first-appearance order, so one line can stand for several
    planners and be labelled with every name.
    """
    groups: list[tuple[list[str], np.ndarray]] = []
    for name, y in curves.items():
        for names, ref in groups:
            if ref.shape == y.shape and bool(
                np.all((np.isnan(ref) & np.isnan(y)) | np.isclose(ref, y, rtol=1e-9, atol=0.0))
            ):
                names.append(name)
                break
        else:
            groups.append(([name], y))
    return groups


def node_curves(
    result: ExperimentResult, value: str
) -> tuple[list[int], list[int], dict[str, np.ndarray]]:
    """Bins of intermediate nodes, requests per bin and each planner's mean per bin.

    Over the requests every planner delivered; ``value`` is ``"time"`` [h] or ``"energy"``
    [% of a battery].
    """
    common = common_requests(result.plans)
    first = next(iter(result.plans.values()), [])
    nodes = [result.intermediate_nodes[first[i].request.id] for i in common]
    keys = sorted({k for k in nodes if k >= 0})
    counts = [nodes.count(k) for k in keys]
    cap = result.drone.capacity_j
    curves = {}
    for name, plans in result.plans.items():
        per: dict[int, list[float]] = {}
        for i, k in zip(common, nodes, strict=True):
            p = plans[i]
            v = p.delivery_time_s / 3600.0 if value == "time" else 100.0 * p.energy_j / cap
            per.setdefault(k, []).append(v)
        curves[name] = np.array([np.mean(per[k]) for k in keys], dtype=float)
    return keys, counts, curves


def _style(k: int) -> dict[str, Any]:
    markers = "osD^v<>p*"
    return {
        "color": PLAN_COLOURS[k % len(PLAN_COLOURS)],
        "marker": markers[k % len(markers)],
        "linestyle": "-" if k % 2 == 0 else "--",
    }


def _label(names: list[str]) -> str:
    return " = ".join(names)


def figure_by_nodes(result: ExperimentResult, value: str, path: Path) -> None:
    """(a) delivery time or (d) energy vs intermediate nodes, on the common requests."""
    keys, counts, curves = node_curves(result, value)
    fig, ax = new_figure(8.5, 4.8)
    for k, (names, y) in enumerate(group_identical(curves)):
        ax.plot(keys, y, label=_label(names), ms=5, lw=1.4, **_style(k))
    ax.set_xticks(keys)
    ax.set_xticklabels([f"{k}\nn={n}" for k, n in zip(keys, counts, strict=True)], fontsize=8)
    ax.set_xlabel("intermediate nodes on the shortest path by length (n: requests per bin)")
    ax.set_ylabel("mean delivery time [h]" if value == "time" else "mean energy [% of a battery]")
    ax.set_title(
        ("(a) delivery time" if value == "time" else "(d) energy")
        + f" vs intermediate nodes, over the {sum(counts)} requests every planner delivered",
        fontsize=10,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    save_png(fig, path)


ABS_WIND_BINS_DEG = (0.0, 22.5, 45.0, 67.5, 90.0, 112.5, 135.0, 157.5, 180.0)
"""Bins of the mean absolute relative wind in figure (b)'s per-km panel [deg]."""


def _wind_means(alpha: np.ndarray, values: np.ndarray, edges: Sequence[float]) -> np.ndarray:
    bins = np.asarray(edges)
    idx = np.clip(np.digitize(alpha, bins) - 1, 0, len(bins) - 2)
    return np.array(
        [
            float(values[idx == i].mean()) if (idx == i).any() else np.nan
            for i in range(len(bins) - 1)
        ]
    )


def figure_wind(result: ExperimentResult, path: Path) -> None:
    """(b) energy vs relative wind: two bands of flown distance, and energy per km.

    The two band panels bin plans by the circular mean of their relative wind, as the seed
    does (under one wind it is the relative wind of the straight line from source to
    destination); the third bins every delivered plan by the mean absolute relative wind of
    its legs and shows energy per flown km, so neither length nor route confound the wind.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(16, 4.8), dpi=110, layout="constrained")
    cap = result.drone.capacity_j
    ok = {
        n: [p for p in ps if p.delivered and math.isfinite(p.mean_relative_wind_deg)]
        for n, ps in result.plans.items()
    }
    total = sum(len(v) for v in ok.values())
    panels = [*DISTANCE_BANDS_KM, None]
    for b, band in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), b + 1)
        edges = ABS_WIND_BINS_DEG if band is None else WIND_BINS_DEG
        centres = (np.asarray(edges[:-1]) + np.asarray(edges[1:])) / 2
        curves = {}
        used = 0
        for name, plans in ok.items():
            if band is None:
                sel = [p for p in plans if p.flown_m > 0]
                vals = np.array([100.0 * p.energy_j / cap / (p.flown_m / 1000.0) for p in sel])
                alpha = np.array([p.mean_abs_relative_wind_deg for p in sel])
            else:
                lo, hi = band
                sel = [p for p in plans if lo <= p.flown_m / 1000.0 < hi]
                vals = np.array([100.0 * p.energy_j / cap for p in sel])
                alpha = np.array([p.mean_relative_wind_deg for p in sel])
            used += len(sel)
            curves[name] = _wind_means(alpha, vals, edges)
        for k, (names, y) in enumerate(group_identical(curves)):
            ax.plot(centres, y, label=_label(names), ms=4, lw=1.2, **_style(k))
        share = 100.0 * used / total if total else math.nan
        if band is None:
            ax.set_xticks(edges[::2])
            ax.set_xlabel("mean |relative wind| of the legs [deg] (0 tail, 90 cross, 180 head)")
            ax.set_ylabel("mean energy per flown km [% of a battery / km]")
            title = f"(b) every delivered plan, per km ({share:.0f} % of them)"
        else:
            ax.set_xticks(edges)
            ax.set_xticklabels([f"{v:.0f}" if abs(v) != 180 else "±180" for v in edges])
            ax.set_xlabel("mean relative wind [deg] (0 tailwind, ±180 headwind)")
            ax.set_ylabel("mean energy [% of a battery]")
            title = (
                f"(b) flown {band[0]:.0f}-{band[1]:.0f} km ({share:.0f} % of the delivered plans)"
            )
        ax.tick_params(labelsize=8)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
        if b == len(panels) - 1:
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    save_png(fig, path)


def pick_alternatives(plans: Mapping[str, Sequence[Plan]]) -> tuple[Plan, Plan] | None:
    """Figure (c)'s pair: two routes of one request alike in length and stops, different in
    wind (:func:`skyroute.simulation.pairs.pick_pair`), the one facing the wind more first."""
    best = pick_pair(isolated_pairs(plans))
    return None if best is None else (best.head, best.tail)


def figure_map(result: ExperimentResult, path: Path) -> tuple[Plan, Plan] | None:
    """(c) one request with two alternative routes of nearly equal length in different wind."""
    from matplotlib.patches import Patch

    from skyroute.viz.labels import place_labels
    from skyroute.viz.maps import draw_network, draw_plan

    net = result.network
    pair = pick_alternatives(result.plans)
    fig, ax = new_figure(9.5, 8.0)
    draw_network(ax, net, labels=False, zone_labels=False)
    cap = result.drone.capacity_j
    km = 1e-3
    if pair is not None:
        for k, p in enumerate(pair):
            draw_plan(
                ax,
                net,
                p,
                PLAN_COLOURS[k % len(PLAN_COLOURS)],
                f"{p.planner}: {p.flown_m / 1000:.1f} km, {100 * p.energy_j / cap:.0f} % of a "
                f"battery, {p.delivery_time_s / 3600:.2f} h, {p.n_stops} stops, mean "
                f"|relative wind| {p.mean_abs_relative_wind_deg:.0f} deg",
            )
        src, dst = net.index(pair[0].request.source), net.index(pair[0].request.destination)
        ax.scatter(
            [net.x[src] * km],
            [net.y[src] * km],
            marker="^",
            s=140,
            c="black",
            zorder=9,
            label="source",
        )
        ax.scatter(
            [net.x[dst] * km],
            [net.y[dst] * km],
            marker="*",
            s=200,
            c="gold",
            edgecolors="black",
            zorder=9,
            label="destination",
        )
        req = pair[0].request
        title = (
            f"(c) request {req.id}: {req.source} -> {req.destination}, {req.payload_kg:g} kg; "
            f"two routes within {100 * PAIR_DISTANCE_TOLERANCE:.0f} % in length, same stops, "
            "most different in wind"
        )
    else:
        title = (
            "(c) no request with two delivered routes of nearly equal length and stops that "
            f"differ by {PAIR_MIN_WIND_GAP_DEG:g} deg or more in wind"
        )
    ax.autoscale_view()
    ax.margins(0.06)
    place_labels(ax, list(net.x * km), list(net.y * km), list(net.ids), fontsize=6, zorder=6)
    tags = [f"Z{i + 1}" for i in range(len(net.zones))]
    cx = [z.polygon_m.centroid.x * km for z in net.zones]
    cy = [z.polygon_m.centroid.y * km for z in net.zones]
    place_labels(
        ax,
        cx,
        cy,
        tags,
        first=(0.0, 0.0, "center", "center"),
        fontsize=7,
        color="#7a1010",
        fontweight="bold",
        zorder=5,
    )
    handles, labels = ax.get_legend_handles_labels()
    for tag, zone in zip(tags, net.zones, strict=True):
        handles.append(Patch(facecolor="#f4a3a3", edgecolor="#b22222"))
        labels.append(f"{tag}: {zone.name} (no-fly)")
    ax.legend(
        handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0
    )
    ax.set_title(title, fontsize=9)
    save_png(fig, path)
    return pair


def figure_table(summaries: list[Summary], path: Path) -> None:
    """(e) the summary table as a picture, cropped to the table and its title."""
    from matplotlib.transforms import Bbox

    fig, ax = new_figure(11, 0.28 * (len(summaries) + 1))
    ax.axis("off")
    table = ax.table(
        cellText=table_rows(summaries),
        colLabels=list(TABLE_HEADER),
        cellLoc="center",
        bbox=Bbox.from_bounds(0.0, 0.0, 1.0, 1.0),
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    table.auto_set_column_width(col=list(range(len(TABLE_HEADER))))
    ax.set_title(
        "(e) summary: times, energy and stops over delivered requests, compute time "
        "over all requests",
        fontsize=10,
    )
    save_png(fig, path)
