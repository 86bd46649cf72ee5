"""Options shared by several commands (network, drone, wind) and small output helpers."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from skyroute.cli._types import Finite
from skyroute.errors import NetworkFileError, SkyrouteError, ValidationError
from skyroute.io.files import atomic_write_text
from skyroute.io.geojson import load_network
from skyroute.io.outputs import check_output_file
from skyroute.model.bounds import MAX_DISTANCE_SCALE, MAX_WIND_SPEED_MPS
from skyroute.model.network import Network
from skyroute.model.wind import Wind

if TYPE_CHECKING:
    from rich.progress import Progress


def network_option(f: Any) -> Any:
    """``--network FILE`` (default: the embedded sydney-cbd)."""
    return click.option(
        "--network",
        "network_path",
        default=None,
        metavar="FILE",
        help="GeoJSON network file, or an embedded name (default sydney-cbd).",
    )(f)


NETWORK_FILE = "a GeoJSON network file or an embedded name (sydney-cbd)"
"""What ``--network`` expects, in words."""
WIND_FILE = "a CSV wind series (columns time_s or time, speed_mps, from_deg)"
"""What ``--wind-file`` expects, in words."""
ENERGY_MODEL_FILE = "an energy model JSON or an energy table .csv"
"""What ``--energy-model`` expects, in words."""

FileOption = tuple[str, str | Path | None, str]
"""An option that names a file: ``(option, the value given, what it expects in words)``."""


def _after(message: str, shown: str) -> str | None:
    """What follows the file name ``shown`` in ``message`` (None if it is not named there)."""
    start = 0
    while (i := message.find(shown, start)) >= 0:
        rest = message[i + len(shown) :]
        if (i == 0 or message[i - 1] == " ") and (not rest or rest[0] in ": "):
            return rest
        start = i + 1
    return None


def with_file_option(exc: SkyrouteError, named: tuple[FileOption, ...]) -> SkyrouteError | None:
    """The error about a file, said of the option that named it, or None if it names none.

    Loaders name the file they could not use (``wind file w.csv: cannot read ...``); the
    command line names the option and what it expects: ``--wind-file w.csv: cannot read
    (No such file or directory); expected a CSV wind series (...)``. The expectation is added
    unless the message already says what was expected.
    """
    for option, value, expected in named:
        if value is None:
            continue
        names = (str(Path(value)), str(value))
        for shown in dict.fromkeys((*names, *(repr(name) for name in names))):
            if isinstance(exc, NetworkFileError):
                if exc.source != shown:
                    continue
                problems = list(exc.problems)
                if len(problems) == 1 and "expected" not in problems[0]:
                    problems[0] += f"; expected {expected}"
                return NetworkFileError(f"{option} {value}", problems)
            rest = _after(str(exc), shown)
            if rest is None:
                continue
            text = f"{option} {value}{rest}"
            return ValidationError(text if "expected" in rest else f"{text}; expected {expected}")
    return None


@contextmanager
def file_options(*named: FileOption) -> Iterator[None]:
    """Errors about the files of these options name the option, the value and the expectation.

    Parameters
    ----------
    named
        ``(option, value, expected)`` of each file option the block reads (a value of None:
        not given).
    """
    try:
        yield
    except SkyrouteError as exc:
        renamed = with_file_option(exc, named)
        if renamed is None:
            raise
        raise renamed from None


def _load(path: str | None, distance_scale: float = 1.0, option: str = "--network") -> Network:
    with file_options((option, path, NETWORK_FILE)):
        net = load_network(path)
    return net.scaled(distance_scale) if distance_scale != 1.0 else net


def _emit(text: str, out: str | None, overwrite: bool = False) -> None:
    if out:
        atomic_write_text(out, text, exclusive=not overwrite)
    else:
        click.echo(text, nl=False)


IMAGE_SUFFIXES = (".png",)
"""Name endings accepted for pictures (they are written as PNG)."""


def overwrite_option(f: Any) -> Any:
    """``--overwrite``: allow replacing the command's existing output."""
    return click.option(
        "--overwrite",
        is_flag=True,
        help="Replace an existing output file (or a previous skyroute result folder).",
    )(f)


def output_file(
    path: str | None, overwrite: bool, option: str = "--out", suffixes: tuple[str, ...] = ()
) -> None:
    """Check an output file before any work (None: nothing to write)."""
    if path is not None:
        check_output_file(path, option=option, overwrite=overwrite, suffixes=suffixes)


def resolve_wind(
    speed_mps: float | None,
    from_deg: float | None,
    wind_file: str | None,
    release_s: float,
    release_field: str = "--release-s",
) -> Wind:
    """The wind of ``--wind-speed``/``--wind-from`` or of ``--wind-file`` (not both); a series
    must start by ``release_s``, which the user gave as ``release_field``."""
    from skyroute.model.wind import ConstantWind, WindSeries

    if wind_file is None:
        return ConstantWind(speed_mps or 0.0, from_deg or 0.0)
    pairs = (("--wind-speed", speed_mps), ("--wind-from", from_deg))
    given = [option for option, value in pairs if value is not None]
    if given:
        raise click.UsageError(
            f"{' and '.join(given)} and --wind-file exclude each other: choose one wind"
        )
    with file_options(("--wind-file", wind_file, WIND_FILE)):
        series = WindSeries.from_csv(wind_file)
    series.check_covers(release_s, release_field)
    return series


def wind_options(f: Any) -> Any:
    """``--wind-speed`` and ``--wind-from``."""
    f = click.option(
        "--wind-from",
        type=Finite(),
        default=None,
        help="Direction the wind blows FROM [deg clockwise from north; default 0].",
    )(f)
    return click.option(
        "--wind-speed",
        type=Finite(0.0, MAX_WIND_SPEED_MPS),
        default=None,
        help="Wind speed [m/s; default 0].",
    )(f)


def wind_file_option(f: Any) -> Any:
    """``--wind-file``: a piecewise-constant wind series instead of a constant wind."""
    return click.option(
        "--wind-file",
        default=None,
        metavar="FILE.csv",
        help="Piecewise-constant wind series (time_s or time, speed_mps, from_deg).",
    )(f)


def planner_tuning_options(f: Any) -> Any:
    """``--charging`` (optimal) and ``--k`` (exhaustive)."""
    from skyroute.model.bounds import MAX_TOP_K

    f = click.option(
        "--k",
        "top_k",
        type=click.IntRange(1, MAX_TOP_K),
        default=100,
        show_default=True,
        help="Paths examined by the exhaustive planner.",
    )(f)
    return click.option(
        "--charging",
        type=click.Choice(["full", "partial"]),
        default="full",
        show_default=True,
        help="Charging policy of the optimal planner.",
    )(f)


def planner_tuning(name: str, charging: str, top_k: int) -> dict[str, Any]:
    """The options of :func:`planner_tuning_options` that planner ``name`` takes."""
    if name == "exhaustive":
        return {"k": top_k}
    if name == "optimal":
        return {"charging": charging}
    return {}


def levels_options(f: Any, defaults: bool = True) -> Any:
    """``--levels N`` and ``--level-spacing-m M`` (:mod:`skyroute.model.levels`).

    With ``defaults`` False both default to None (a preset decides).
    """
    from skyroute.model.levels import DEFAULT_LEVEL_SPACING_M, MAX_LEVEL_SPACING_M, MAX_LEVELS

    f = click.option(
        "--level-spacing-m",
        type=Finite(0.0, MAX_LEVEL_SPACING_M, low_open=True),
        default=DEFAULT_LEVEL_SPACING_M if defaults else None,
        show_default=defaults,
        help=f"With --levels: vertical distance between adjacent levels [m] "
        f"[{DEFAULT_LEVEL_SPACING_M:g}].",
    )(f)
    return click.option(
        "--levels",
        type=click.IntRange(1, MAX_LEVELS),
        default=None,
        metavar="N",
        help=f"Fly each segment at the cruise level of its heading sector, N sectors of 360/N "
        f"deg (1 to {MAX_LEVELS}; 2 is the semicircular rule): level k at the network's cruise "
        "altitude (else the highest rooftop + 30 m) + k x --level-spacing-m; the climb is "
        "priced as energy. Default: no levels.",
    )(f)


def apply_levels(network: Network, levels: int | None, spacing_m: float) -> Network:
    """``network`` with ``levels`` flight levels (None: unchanged)."""
    from skyroute.model.levels import levelled

    return levelled(network, levels, spacing_m)


def drone_options(f: Any) -> Any:
    """``--drone``, ``--energy-model`` and ``--distance-scale``."""
    f = click.option(
        "--distance-scale",
        type=Finite(0.0, MAX_DISTANCE_SCALE, low_open=True),
        default=1.0,
        show_default=True,
        help="Multiply every segment length by this factor.",
    )(f)
    f = click.option(
        "--energy-model",
        default=None,
        metavar="FILE",
        help="Energy model JSON (e.g. fitted by 'skyroute energy fit').",
    )(f)
    return click.option(
        "--drone",
        default="m200v2",
        show_default=True,
        help="Drone from the catalogue (m100, m200v2, testbed).",
    )(f)


def make_drone(name: str, energy_model: str | None) -> Any:
    """A catalogue drone, with an energy model loaded from a file if given."""
    from skyroute.model.drones import load_drone

    with file_options(("--energy-model", energy_model, ENERGY_MODEL_FILE)):
        return load_drone(name, energy_model)


def planning_bar() -> Progress:
    """A transient bar of planned requests on stderr, drawn on a terminal only; it shows its
    task's description (the stage of the work)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(),
        transient=True,
        disable=not sys.stderr.isatty(),
    )
