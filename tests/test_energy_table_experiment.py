"""A crosswind-peaked energy table (data shaped like the seed's measurements) drives the
experiment: figure (b) peaks at +-90 deg and the report's wind claim is confirmed; with the
Liu model (headwind costliest at a commanded ground speed) it is not."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from skyroute.simulation.experiment import ExperimentConfig, ExperimentResult, run_experiment

BINS = np.arange(-180.0, 181.0, 45.0)


def crosswind_table(path: Path) -> Path:
    """Power 600 W (x1.5 at 1.45 kg) times 1 + 1.5 (w / 10) sin^2(alpha): least with the wind
    or against it, 2.5 times more in a 10 m/s crosswind, no wind effect in calm air."""
    rows = ["payload_kg,relative_wind_deg,wind_speed_mps,ground_speed_mps,power_w,hover_power_w"]
    for p, a, w, v in itertools.product((0.0, 1.45), range(-180, 180, 15), (0, 10), (10, 20)):
        hover = 600.0 * (1 + 0.5 * p)
        power = hover * (1 + (w / 10) * 1.5 * math.sin(math.radians(a)) ** 2)
        rows.append(f"{p},{a},{w},{v},{power:.6f},{hover}")
    path.write_text("\n".join(rows) + "\n")
    return path


def _experiment(energy_model: str | None) -> ExperimentResult:
    config = ExperimentConfig(
        distance_scale=10.0,
        requests=200,
        planners=("dijkstra",),
        wind_sweep=True,
        energy_model=energy_model,
    )
    return run_experiment(config)


def figure_b_means(result: ExperimentResult, lo_km: float, hi_km: float) -> list[float]:
    """Mean energy [% battery] per 45 deg bin of the path's mean relative wind (figure b)."""
    cap = result.drone.capacity_j
    values: list[list[float]] = [[] for _ in range(len(BINS) - 1)]
    for plans in result.plans.values():
        for p in plans:
            alpha = p.mean_relative_wind_deg
            if not (p.delivered and lo_km <= p.flown_m / 1000 < hi_km and math.isfinite(alpha)):
                continue
            i = min(int((alpha + 180.0) // 45.0), len(values) - 1)
            values[i].append(100.0 * p.energy_j / cap)
    return [float(np.mean(v)) if v else math.nan for v in values]


@pytest.fixture(scope="module")
def crosswind(tmp_path_factory: pytest.TempPathFactory) -> ExperimentResult:
    path = crosswind_table(tmp_path_factory.mktemp("cross") / "crosswind.csv")
    return _experiment(str(path))


def test_figure_b_peaks_at_crosswind(crosswind: ExperimentResult) -> None:
    assert crosswind.drone.energy_model.name == "crosswind"
    means = figure_b_means(crosswind, 0.0, 15.0)
    assert all(math.isfinite(m) for m in means)
    # bins: [-180,-135) [-135,-90) [-90,-45) [-45,0) [0,45) [45,90) [90,135) [135,180]
    peak = int(np.argmax(means))
    assert peak in (1, 2, 5, 6), means  # next to -90 or +90 deg
    across = max(means[1:3]), max(means[5:7])  # both sides of the circle peak
    along = (means[0], means[3], means[4], means[7])  # tail (around 0) and head (+-180)
    assert min(across) > max(along), means


def test_wind_claim_confirmed_with_the_table_not_with_liu(crosswind: ExperimentResult) -> None:
    from skyroute.simulation import claims

    cap = crosswind.drone.capacity_j
    claim = claims.claim_wind(claims.wind_sample(crosswind.plans, cap))
    assert claim.verdict == "confirmed", claim.evidence
    liu = _experiment(None)
    other = claims.claim_wind(claims.wind_sample(liu.plans, liu.drone.capacity_j))
    assert other.verdict == "contradicted", other.evidence


def test_report_states_the_wind_claim(crosswind: ExperimentResult, tmp_path: Path) -> None:
    from skyroute.simulation.outputs import write_outputs

    paths = write_outputs(crosswind, tmp_path / "out")
    report = (tmp_path / "out" / "report.md").read_text()
    assert any(p.name == "fig_b_energy_vs_relative_wind.png" for p in paths)
    assert "energy model crosswind" in report
    lines = [line for line in report.splitlines()
             if line.startswith("- `wind.crosswind_costliest` **")]
    assert len(lines) == 1, lines
    assert "**confirmed**" in lines[0], lines[0]
