"""``skyroute energy table``: sample an energy model into a table, or build one from logs.

Registered on the ``energy`` group by :mod:`skyroute.cli.energy`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import click
import numpy as np

from skyroute.cli._options import overwrite_option
from skyroute.cli._types import Finite
from skyroute.errors import ValidationError
from skyroute.flightdata.log import FORMATS
from skyroute.flightdata.table import TableEnergyModel
from skyroute.flightdata.table_build import LogCoverage, sample_model, table_from_logs
from skyroute.io.files import atomic_write_text
from skyroute.io.outputs import check_output_file
from skyroute.model.bounds import EMPTY_MASS_KG

DEFAULT_RELATIVE_WINDS = "-170:180:10"
DEFAULT_WINDS = "0:15:1"
DEFAULT_SPEEDS = "0:20:1"


MAX_RANGE_VALUES = 10_000
"""Most values one ``start:stop:step`` range may give."""


def parse_values(text: str, option: str) -> list[float]:
    """Numbers and inclusive ``start:stop:step`` ranges separated by commas (``0,0.5,1:3:1``).

    Raises
    ------
    ValidationError
        Naming the option and the item that is not a number or a valid range.
    """
    out: list[float] = []
    for item in (part.strip() for part in text.split(",")):
        try:
            if ":" in item:
                start, stop, step = (float(x) for x in item.split(":"))
                if not (np.isfinite([start, stop, step]).all() and step > 0 and stop >= start):
                    raise ValueError
                count = int(np.floor((stop - start) / step + 1e-9)) + 1
                if count > MAX_RANGE_VALUES:
                    raise ValidationError(
                        f"{option}: {item!r} gives {count} values, at most "
                        f"{MAX_RANGE_VALUES} per range"
                    )
                out += [round(start + i * step, 12) for i in range(count)]
            else:
                value = float(item)
                if not np.isfinite(value):
                    raise ValueError
                out.append(value)
        except ValidationError:
            raise
        except ValueError:
            raise ValidationError(
                f"{option}: got {item!r}, expected numbers or start:stop:step ranges "
                "(step > 0, stop >= start) separated by commas"
            ) from None
    return out


def check_payloads(
    payloads: Sequence[float], drone_name: str, max_payload_kg: float, given: bool
) -> None:
    """Refuse a payload grid that goes above the drone's maximum payload.

    A model sampled for a drone is only meaningful up to the payload the drone can carry.

    Parameters
    ----------
    payloads
        The payload grid [kg].
    drone_name
        The ``--drone`` the model is sampled for.
    max_payload_kg
        That drone's maximum payload [kg].
    given
        True if the grid is the user's ``--payloads``, False if it comes from the logs.

    Raises
    ------
    ValidationError
        Naming ``--payloads`` (or the logged payloads), the largest value and the maximum.
    """
    top = max(payloads, default=0.0)
    if top <= max_payload_kg:
        return
    where = f"--payloads: got {top:g} kg" if given else f"--payloads: the logs carry {top:g} kg"
    raise ValidationError(
        f"{where}, above the maximum payload of --drone {drone_name} ({max_payload_kg:g} kg); "
        f"expected payloads in [0, {max_payload_kg:g}] kg"
        + ("" if given else " (give --payloads, or the --drone that flew the logs)")
    )


def _coverage_lines(coverage: LogCoverage) -> list[str]:
    n = coverage.samples.size
    covered = int(coverage.covered.sum())
    lines = [
        f"{covered} of {n} cells covered by at least {coverage.min_samples} cruise samples "
        f"(flights {', '.join(coverage.flights)})"
    ]
    if covered < n:
        lines.append(f"{n - covered} empty cells:")
        lines += ["  " + line for line in coverage.describe_empty()]
    return lines


@click.command("table")
@click.option(
    "--model",
    "model_spec",
    default=None,
    help="Sample this model: MODEL.json, a table .csv, 'default' (the drone's own Liu "
    "parameters) or 'fitted' (the packaged model fitted on the CMU flights).",
)
@click.option(
    "--from-logs",
    "logs",
    multiple=True,
    type=click.Path(exists=True),
    help="Build the table from these flight logs (files or directories; repeatable).",
)
@click.option("--out", required=True, type=click.Path(dir_okay=False), help="CSV to write.")
@click.option(
    "--drone",
    default="m200v2",
    show_default=True,
    help="With --model: the airframe (empty mass, payload range) the model is sampled for.",
)
@click.option("--payloads", default=None, help="Payload grid [kg] (default: 6 values from 0 to "
              "the drone's maximum; from logs: the logged payloads).")
@click.option("--relative-winds", default=None,
              help=f"Relative wind grid [deg, 0 tailwind] (default {DEFAULT_RELATIVE_WINDS}; "
              "from logs: -180:135:45).")
@click.option("--winds", default=None,
              help=f"Wind speed grid [m/s] (default {DEFAULT_WINDS}; from logs: 0:8:2).")
@click.option("--speeds", default=None,
              help=f"Ground speed grid [m/s] (default {DEFAULT_SPEEDS} and the drone's "
              "speed; from logs: 0:12:2).")
@click.option("--min-samples", type=click.IntRange(min=1), default=10, show_default=True,
              help="From logs: samples a cell needs to count as covered.")
@click.option("--fill-from", "fill_spec", default=None,
              help="From logs: fill the empty cells by sampling this model (as --model).")
@click.option("--empty-mass-kg", type=Finite(*EMPTY_MASS_KG), default=3.71,
              show_default=True,
              help="From logs: mass of the logged drone without payload [kg].")
@click.option("--format", "fmt", type=click.Choice(FORMATS), default=None,
              help="From logs: force the log format.")
@click.option("--name", default=None, help="Label of the table (default: from the source).")
@overwrite_option
def table_command(
    model_spec: str | None,
    logs: tuple[str, ...],
    out: str,
    drone: str,
    payloads: str | None,
    relative_winds: str | None,
    winds: str | None,
    speeds: str | None,
    min_samples: int,
    fill_spec: str | None,
    empty_mass_kg: float,
    fmt: str | None,
    name: str | None,
    overwrite: bool,
) -> None:
    """Write an energy table (CSV) sampled from a model or built from flight logs.

    \b
    Examples:
      skyroute energy table --model fitted --drone m100 --out m100-table.csv
      skyroute energy table --from-logs data/flights/cmu_m100 --out cmu.csv \\
          --payloads 0,0.5 --winds 2,4 --speeds 4,10 --relative-winds -90,0,90,180
    The table plugs in wherever --energy-model is accepted (plan, segments, experiment).
    """
    if (model_spec is None) == (not logs):
        raise click.UsageError("give exactly one of --model and --from-logs")
    check_output_file(out, option="--out", overwrite=overwrite, suffixes=(".csv",))
    if model_spec is not None:
        if fill_spec is not None:
            raise click.UsageError("--fill-from goes with --from-logs")
        table = _sampled(model_spec, drone, payloads, relative_winds, winds, speeds, name)
        atomic_write_text(Path(out), table.to_csv())
        click.echo(
            f"wrote {out}: {table.n_points} grid points of {table.name} "
            f"({_grid_summary(table)})"
        )
        return
    _from_logs(logs, out, payloads, relative_winds, winds, speeds, min_samples, fill_spec,
               empty_mass_kg, fmt, name, drone)


def _grid_summary(table: TableEnergyModel) -> str:
    parts = []
    for label, axis in zip(
        ("payloads", "relative winds", "winds", "speeds"), table.axes, strict=True
    ):
        parts.append(f"{len(axis)} {label} {axis[0]:g}..{axis[-1]:g}")
    return ", ".join(parts)


def _sampled(
    spec: str,
    drone_name: str,
    payloads: str | None,
    relative_winds: str | None,
    winds: str | None,
    speeds: str | None,
    name: str | None,
    axes: Sequence[Sequence[float]] | None = None,
    payloads_given: bool = True,
    option: str = "--model",
) -> TableEnergyModel:
    from skyroute.cli.energy import _model
    from skyroute.flightdata.fitted_model import FittedEnergyModel
    from skyroute.model.drones import get_drone

    drone = get_drone(drone_name)
    model = drone.energy_model if spec == "default" else _model(spec, option)
    mass = model.empty_mass_kg if isinstance(model, FittedEnergyModel) else drone.empty_mass_kg
    if axes is not None:
        check_payloads(axes[0], drone_name, drone.max_payload_kg, payloads_given)
    else:
        speed_grid = (
            parse_values(speeds, "--speeds")
            if speeds is not None
            else [*parse_values(DEFAULT_SPEEDS, "--speeds"), drone.cruise_speed_mps]
        )
        axes = (
            parse_values(payloads, "--payloads")
            if payloads is not None
            else list(np.linspace(0.0, drone.max_payload_kg, 6)),
            parse_values(relative_winds or DEFAULT_RELATIVE_WINDS, "--relative-winds"),
            parse_values(winds or DEFAULT_WINDS, "--winds"),
            speed_grid,
        )
        check_payloads(axes[0], drone_name, drone.max_payload_kg, payloads is not None)
    return sample_model(model, mass, axes[0], axes[1], axes[2], axes[3], name=name)


def _from_logs(
    logs: tuple[str, ...],
    out: str,
    payloads: str | None,
    relative_winds: str | None,
    winds: str | None,
    speeds: str | None,
    min_samples: int,
    fill_spec: str | None,
    empty_mass_kg: float,
    fmt: str | None,
    name: str | None,
    drone: str,
) -> None:
    from skyroute.cli.energy import _read

    flights = _read(logs, fmt)
    grid = (
        parse_values(payloads, "--payloads")
        if payloads is not None
        else sorted({f.payload_kg for f in flights}),
        parse_values(relative_winds or "-180:135:45", "--relative-winds"),
        parse_values(winds or "0:8:2", "--winds"),
        parse_values(speeds or "0:12:2", "--speeds"),
    )
    if len(grid[0]) == 1:
        raise ValidationError(
            f"--payloads: the logs carry one payload ({grid[0][0]:g} kg), expected a grid "
            "of at least two payloads"
        )
    coverage = table_from_logs(flights, *grid, min_samples=min_samples)
    label = name or Path(out).stem
    for line in _coverage_lines(coverage):
        click.echo(line)
    if fill_spec is not None:
        model = _sampled(
            fill_spec,
            drone,
            None,
            None,
            None,
            None,
            None,
            axes=coverage.axes,
            payloads_given=payloads is not None,
            option="--fill-from",
        )
        table = coverage.filled(model, label)
        atomic_write_text(Path(out), table.to_csv())
        click.echo(
            f"wrote {out}: {int(coverage.covered.sum())} cells from the logs, "
            f"{int((~coverage.covered).sum())} from {model.name}"
        )
        return
    if bool(coverage.covered.all()):
        atomic_write_text(Path(out), coverage.table(label, empty_mass_kg).to_csv())
        click.echo(f"wrote {out}: every cell from the logs")
        return
    atomic_write_text(Path(out), coverage.to_csv())
    click.echo(
        f"wrote {out} with empty power_w in the empty cells: it cannot price segments until "
        "they are filled (choose fewer grid values, add flights, or --fill-from MODEL)",
        err=True,
    )
