"""``skyroute energy``: fit and validate energy models on flight logs.

``skyroute.cli.main`` registers the group with ``main.add_command(energy)``. The packaged CMU
Matrice 100 flights are the directory ``data/flights/cmu_m100`` of the repository.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar, cast

import click

from skyroute.cli._errors import ErrorGroup
from skyroute.cli._options import ENERGY_MODEL_FILE, file_options, overwrite_option
from skyroute.cli._types import Finite
from skyroute.errors import ValidationError, show
from skyroute.flightdata.fit import MarginRule, fit_energy_model
from skyroute.flightdata.fitted_model import FittedEnergyModel, default_fitted_model
from skyroute.flightdata.log import FORMATS, FlightLog, LogFormat
from skyroute.flightdata.readers import read_flight_logs
from skyroute.flightdata.uncertainty import fit_with_uncertainty
from skyroute.flightdata.validate import ValidationReport, leave_one_flight_out, validate
from skyroute.io.files import atomic_write_text
from skyroute.io.outputs import check_output_file
from skyroute.model.bounds import EMPTY_MASS_KG
from skyroute.model.energy import EnergyModel, load_energy_model
from skyroute.model.uncertainty import MIN_FLIGHTS, EnergyUncertainty, Method

F = TypeVar("F", bound=Callable[..., Any])


def _read(logs: Sequence[str], fmt: str | None) -> list[FlightLog]:
    if not logs:
        raise ValidationError(
            "LOGS: got none, expected at least one file or directory "
            "(the packaged flights: data/flights/cmu_m100)"
        )
    return read_flight_logs(list(logs), cast(LogFormat | None, fmt))


def _model(spec: str, option: str = "--model") -> EnergyModel:
    if spec == "default":
        from skyroute.model.drones import get_drone

        return get_drone("m100").energy_model
    if spec == "fitted":
        return default_fitted_model()
    with file_options((option, spec, f"{ENERGY_MODEL_FILE}, 'default' or 'fitted'")):
        return load_energy_model(spec)


def uncertainty_line(u: EnergyUncertainty) -> str:
    """One line: the method, the flights it rests on, the 95 % factor and its coverage."""
    name = "t prediction interval" if u.method == "t" else "split conformal"
    try:
        factor = f"energy x{u.energy_factor(0.95):.3f} at success probability 0.95"
    except ValidationError:
        factor = f"success probability 0.95 out of reach with {u.n_flights} flights"
    text = (
        f"energy uncertainty ({name} on {u.n_flights} leave-one-flight-out errors, "
        f"log-ratio mean {u.mean:+.4f}, sd {u.std:.4f}): {factor}"
    )
    if u.coverage is not None:
        cell = u.coverage["levels"].get("0.95", {})
        if cell.get("of"):
            text += (
                f"; nested leave-one-flight-out covers {cell['covered']} of {cell['of']} "
                f"flights at 0.95 (each estimate on {u.coverage['flights_per_estimate']})"
            )
    return text


def _table(report: ValidationReport, baseline: ValidationReport | None) -> str:
    head = f"{'flight':>8} {'payload_kg':>10} {'measured_wh':>11} {'predicted_wh':>12} "
    head += f"{'error_pct':>9}"
    if baseline is not None:
        head += f" {'default_wh':>10} {'default_pct':>11}"
    lines = [head]
    base = {f.flight: f for f in baseline.flights} if baseline is not None else {}
    for f in report.flights:
        line = (
            f"{f.flight:>8} {f.payload_kg:>10.3f} {f.measured_wh:>11.3f} "
            f"{f.predicted_wh:>12.3f} {f.error_pct:>+9.2f}"
        )
        if f.flight in base:
            b = base[f.flight]
            line += f" {b.predicted_wh:>10.3f} {b.error_pct:>+11.2f}"
        lines.append(line)
    lines.append(_summary(report.method + " " + report.model, report))
    if baseline is not None:
        lines.append(_summary("default (built-in Liu, m100 catalogue)", baseline))
    return "\n".join(lines)


def _summary(label: str, r: ValidationReport) -> str:
    sign = (
        "conservative (over-predicts)"
        if r.mean_signed_error_pct >= 0
        else "optimistic (under-predicts)"
    )
    return (
        f"{label}: MAPE {r.mape_pct:.2f} %, median {r.median_ape_pct:.2f} %, "
        f"p90 {r.p90_ape_pct:.2f} %, mean signed error {r.mean_signed_error_pct:+.2f} % "
        f"[{sign}]"
    )


def _plot_paths(
    directory: str, logs: list[FlightLog], flight: str | None, overwrite: bool
) -> tuple[FlightLog, Path, Path]:
    """The flight drawn and the two picture files, checked before any work."""
    chosen = logs[0]
    if flight is not None:
        matches = [log for log in logs if log.flight == flight]
        if not matches:
            raise ValidationError(
                f"--flight: got {show(flight)}, expected one of "
                f"{show([log.flight for log in logs])}"
            )
        chosen = matches[0]
    out = Path(directory)
    if out.exists() and not out.is_dir():
        raise ValidationError(f"--plots: {directory} is a file, expected a folder")
    power = out / f"power-flight-{chosen.flight}.png"
    per_flight = out / "energy-per-flight.png"
    for path in (power, per_flight):
        check_output_file(path, option="--plots", overwrite=overwrite)
    return chosen, power, per_flight


def _plots(
    where: tuple[FlightLog, Path, Path],
    models: dict[str, EnergyModel],
    reports: dict[str, ValidationReport],
) -> list[Path]:
    from skyroute.flightdata.plots import plot_energy_per_flight, plot_power_over_time

    chosen, power, per_flight = where
    return [
        plot_power_over_time(chosen, models, power),
        plot_energy_per_flight(reports, per_flight),
    ]


@click.group(cls=ErrorGroup)
def energy() -> None:
    """Fit and validate energy models on real flight logs."""


@energy.command("fit")
@click.argument("logs", nargs=-1, type=click.Path(exists=True))
@click.option(
    "--out",
    "out",
    required=True,
    type=click.Path(dir_okay=False),
    help="Write the fitted model here (JSON).",
)
@click.option(
    "--leave-one-flight-out",
    "lofo",
    is_flag=True,
    help="Also validate by leave-one-flight-out, beside the built-in Liu baseline.",
)
@click.option(
    "--fit",
    "fit_params",
    default="c_h",
    show_default=True,
    help="Liu parameters to fit, comma-separated subset of c_h,c4,c5.",
)
@click.option(
    "--margin",
    default="none",
    show_default=True,
    help="Conservative margin: none, inner-lofo, or a fraction such as 0.03.",
)
@click.option(
    "--empty-mass-kg",
    default=3.71,
    show_default=True,
    type=Finite(*EMPTY_MASS_KG),
    help="Mass of the logged drone without payload [kg].",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(FORMATS),
    default=None,
    help="Force the log format (default: detect from the columns).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the LOFO report as JSON.")
@click.option(
    "--plots",
    "plots",
    type=click.Path(file_okay=False),
    default=None,
    help="With --leave-one-flight-out: write the two PNG pictures to this directory.",
)
@click.option("--name", default="liu-fitted", show_default=True, help="Label of the model.")
@overwrite_option
@click.option(
    "--uncertainty",
    type=click.Choice(["t", "conformal", "none"]),
    default="t",
    show_default=True,
    help="Spread of per-flight errors from leave-one-flight-out residuals, stored in the "
    "model (t prediction interval or split conformal; needs >= 3 flights).",
)
def fit_command(
    logs: tuple[str, ...],
    out: str,
    lofo: bool,
    fit_params: str,
    margin: str,
    empty_mass_kg: float,
    fmt: str | None,
    as_json: bool,
    plots: str | None,
    name: str,
    overwrite: bool,
    uncertainty: str,
) -> None:
    """Fit an energy model on LOGS and save it as JSON.

    \b
    LOGS are CSV files or directories; a directory holding takeoff.csv, cruise.csv and
    landing.csv, or those three files given together, is the phase-split CMU format (the
    packaged flights: data/flights/cmu_m100).
    Example: skyroute energy fit data/flights/cmu_m100 --out m100.json --leave-one-flight-out
    """
    if plots is not None and not lofo:
        raise click.UsageError(
            "--plots draws the leave-one-flight-out errors: add --leave-one-flight-out"
        )
    check_output_file(out, option="--out", overwrite=overwrite)
    margin_value: MarginRule | float
    if margin in ("none", "inner-lofo"):
        margin_value = cast(MarginRule, margin)
    else:
        try:
            margin_value = float(margin)
        except ValueError:
            margin_value = math.nan
        if not 0.0 <= margin_value < 1.0:
            raise ValidationError(
                f"--margin: got {show(margin)}, expected none, inner-lofo or a fraction in [0, 1)"
            ) from None
    flights = _read(logs, fmt)
    where = _plot_paths(plots, flights, None, overwrite) if plots is not None else None
    params = tuple(p.strip() for p in fit_params.split(",") if p.strip())
    if uncertainty == "none" or len(flights) < MIN_FLIGHTS:
        model = fit_energy_model(flights, empty_mass_kg, params, name=name, margin=margin_value)
    else:
        model = fit_with_uncertainty(
            flights, empty_mass_kg, params, name, margin_value, cast(Method, uncertainty)
        )
    text = json.dumps(model.to_dict(), indent=2) + "\n"
    atomic_write_text(Path(out), text, exclusive=not overwrite)
    click.echo(
        f"wrote {out}: {name} fitted on flights {', '.join(model.trained_on)} "
        f"(c_h={model.liu.c_h:.4f}, c4={model.liu.c4:.5f}, c5={model.liu.c5:.5f}, "
        f"margin={100 * model.margin:.2f} %)",
        err=as_json,
    )
    if model.uncertainty is not None:
        click.echo(uncertainty_line(model.uncertainty), err=as_json)
    elif uncertainty != "none":
        click.echo(
            f"warning: no energy uncertainty stored: it needs at least {MIN_FLIGHTS} flights, "
            f"got {len(flights)}",
            err=True,
        )
    if not lofo:
        return
    report = leave_one_flight_out(flights, empty_mass_kg, params, margin_value)
    baseline = validate(_model("default"), flights, method="default")
    if as_json:
        data = report.to_dict()
        data["baseline"] = baseline.to_dict()
        click.echo(json.dumps(data, indent=2))
    else:
        click.echo(_table(report, baseline))
    if where is not None:
        models = {
            "fitted (all flights)": cast(EnergyModel, model),
            "default Liu": _model("default"),
        }
        written = _plots(
            where, models, {"leave-one-flight-out": report, "default Liu": baseline}
        )
        click.echo("wrote " + ", ".join(str(p) for p in written), err=True)


@energy.command("validate")
@click.argument("logs", nargs=-1, type=click.Path(exists=True))
@click.option(
    "--model",
    "model_spec",
    required=True,
    help="MODEL.json, 'default' (built-in Liu parameters of the m100, the baseline) "
    "or 'fitted' (the packaged model fitted on the CMU flights).",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(FORMATS),
    default=None,
    help="Force the log format (default: detect from the columns).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
@click.option(
    "--plots",
    "plots",
    type=click.Path(file_okay=False),
    default=None,
    help="Write the two PNG pictures to this directory.",
)
@click.option("--flight", default=None, help="Flight of the power-over-time picture.")
@overwrite_option
def validate_command(
    logs: tuple[str, ...],
    model_spec: str,
    fmt: str | None,
    as_json: bool,
    plots: str | None,
    flight: str | None,
    overwrite: bool,
) -> None:
    """Per-flight energy error of a model on LOGS (flights it was not fitted on).

    \b
    LOGS are CSV files or directories; a directory holding takeoff.csv, cruise.csv and
    landing.csv, or those three files given together, is the phase-split CMU format (the
    packaged flights: data/flights/cmu_m100).
    JSON keys: flights (flight, payload_kg, measured_wh, predicted_wh, error_pct), mape_pct,
    median_ape_pct, p90_ape_pct, mean_signed_error_pct.
    """
    flights = _read(logs, fmt)
    where = _plot_paths(plots, flights, flight, overwrite) if plots is not None else None
    model = _model(model_spec)
    report = validate(model, flights)
    if isinstance(model, FittedEnergyModel):
        seen = sorted(set(model.trained_on) & {f.flight for f in flights})
        if seen:
            click.echo(
                f"warning: the model was fitted on flight(s) {', '.join(seen)}: their "
                "errors are in-sample, not held-out",
                err=True,
            )
    if as_json:
        click.echo(json.dumps(report.to_dict(), indent=2))
    else:
        click.echo(_table(report, None))
    if where is not None:
        written = _plots(where, {model_spec: model}, {model_spec: report})
        click.echo("wrote " + ", ".join(str(p) for p in written), err=True)


def main(argv: Sequence[str] | None = None) -> None:  # pragma: no cover - manual use
    """Run the group standalone (``python -m skyroute.cli.energy``)."""
    energy.main(args=list(argv) if argv is not None else sys.argv[1:], prog_name="energy")


if __name__ == "__main__":  # pragma: no cover
    main()
