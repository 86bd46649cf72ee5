"""``skyroute export bluesky``: plans as a BlueSky scenario file."""

from __future__ import annotations

from pathlib import Path

import click

from skyroute.cli._bluesky_input import load_input, plan_file_options, settings_from
from skyroute.cli._errors import ErrorGroup
from skyroute.cli._options import output_file, overwrite_option


@click.group("export", cls=ErrorGroup)
def export() -> None:
    """Write plans in other tools' formats."""


@export.command("bluesky")
@click.argument("plan_file", required=False, metavar="[PLAN.json]", type=click.Path(path_type=Path))
@click.option(
    "--experiment",
    "experiment_dir",
    default=None,
    metavar="DIR",
    type=click.Path(path_type=Path),
    help="An experiment's output folder: export its delivered plans.",
)
@click.option("--out", required=True, metavar="SCENARIO.scn", help="Scenario file to write.")
@plan_file_options
@overwrite_option
def export_bluesky(
    plan_file: Path | None,
    experiment_dir: Path | None,
    out: str,
    network_path: str | None,
    distance_scale: float | None,
    wind_speed: float | None,
    wind_from: float | None,
    wind_file: str | None,
    planner_name: str | None,
    cruise_altitude_m: float | None,
    separation_m: float,
    vertical_separation_m: float,
    bank_deg: float | None,
    overwrite: bool,
) -> None:
    """BlueSky scenario (CRE, ADDWPT, WIND, ...) flying every delivered plan.

    PLAN.json is the output of 'skyroute plan --json'; give the --network, --distance-scale
    and wind it was planned with (they are checked against its legs).
    """
    from skyroute.errors import ValidationError
    from skyroute.io.bluesky import build_scenario
    from skyroute.io.files import atomic_write_text

    if (plan_file is None) == (experiment_dir is None):
        raise click.UsageError("give either PLAN.json or --experiment DIR")
    output_file(out, overwrite, "--out", (".scn",))
    source = plan_file if plan_file is not None else experiment_dir
    assert source is not None
    plans, net, wind, drone = load_input(
        source,
        experiment_dir is not None,
        network_path,
        distance_scale,
        wind_speed,
        wind_from,
        wind_file,
        planner_name,
    )
    names = sorted({str(p.get("planner")) for p in plans})
    if len(names) > 1:
        raise ValidationError(
            f"planner: {source} holds plans of {len(names)} planners ({', '.join(names)}); "
            "choose one with --planner (each planner's plans are a separate fleet)"
        )
    settings = settings_from(
        cruise_altitude_m, separation_m, vertical_separation_m, bank_deg, drone
    )
    scenario = build_scenario(plans, net, wind, settings)
    atomic_write_text(out, scenario.text)
    click.echo(
        f"wrote {out}: {len(scenario.aircraft)} airborne runs of "
        f"{len({(a.planner, a.request) for a in scenario.aircraft})} deliveries ({names[0]}), "
        f"type {scenario.aircraft_type}, cruise altitude {scenario.cruise_altitude_m:.0f} m, "
        f"{scenario.end_s / 3600:.2f} h of scenario time"
    )
