"""Writing an experiment's outputs: ``results.csv`` (and ``results_recharging.csv`` for the
recharging regime), ``plans.json.gz`` (every plan with its legs), the figures and
``report.md``."""

from __future__ import annotations

from pathlib import Path

from skyroute.io.files import atomic_write_bytes, atomic_write_text
from skyroute.io.outputs import write_result_dir
from skyroute.simulation.experiment import ExperimentResult, results_csv
from skyroute.simulation.figures import (
    figure_by_nodes,
    figure_map,
    figure_table,
    figure_wind,
)
from skyroute.simulation.plans_file import PLANS_FILE, plans_bytes
from skyroute.simulation.report import render_markdown, summarise

RECHARGING_CSV = "results_recharging.csv"
"""The recharging regime's ``results.csv`` (written when that regime ran)."""


def write_report(result: ExperimentResult, out: Path) -> list[Path]:
    """Write the figures and ``report.md``; returns the paths written."""
    summaries = [summarise(n, p, result.drone.capacity_j) for n, p in result.plans.items()]
    paths = {
        "a": out / "fig_a_delivery_time_vs_nodes.png",
        "b": out / "fig_b_energy_vs_relative_wind.png",
        "c": out / "fig_c_alternative_paths.png",
        "d": out / "fig_d_energy_vs_nodes.png",
        "e": out / "fig_e_summary_table.png",
    }
    figure_by_nodes(result, "time", paths["a"])
    figure_wind(result, paths["b"])
    pair = figure_map(result, paths["c"])
    figure_by_nodes(result, "energy", paths["d"])
    figure_table(summaries, paths["e"])
    report = out / "report.md"
    atomic_write_text(report, render_markdown(result, summaries, pair))
    return [*paths.values(), report]


def write_outputs(
    result: ExperimentResult, out_dir: str | Path, *, overwrite: bool = False
) -> list[Path]:
    """Write ``results.csv``, ``plans.json.gz``, the figures and ``report.md`` into ``out_dir``.

    The folder is written whole under a hidden name and renamed into place, with a marker
    file (:data:`skyroute.io.outputs.MARKER`) listing its files; an interruption or a failure
    leaves ``out_dir`` as it was. An existing ``out_dir`` is replaced only when it is empty or
    holds nothing but a previous result and ``overwrite`` is true
    (:func:`skyroute.io.outputs.check_result_dir`).

    Raises
    ------
    OutputPathError
        When ``out_dir`` is a file, a foreign or non-empty folder, or a previous result
        without ``overwrite``.
    """

    def build(folder: Path) -> list[Path]:
        atomic_write_text(folder / "results.csv", results_csv(result))
        atomic_write_bytes(folder / PLANS_FILE, plans_bytes(result))
        extra = []
        if result.recharging is not None:  # the recharging regime's rows, same columns
            extra.append(folder / RECHARGING_CSV)
            atomic_write_text(extra[0], results_csv(result.recharging))
        return [folder / "results.csv", *extra, folder / PLANS_FILE, *write_report(result, folder)]

    return write_result_dir(out_dir, build, overwrite=overwrite)
