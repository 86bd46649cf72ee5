"""Sweep grids: which experiment settings a sweep runs, read from a TOML file.

A grid file names experiment options (the fields of
:class:`~skyroute.simulation.experiment.ExperimentConfig`) in two tables and the seeds::

    seeds = 10                 # seeds 0..9 (or a list: seeds = [0, 4, 7])

    preset = "paper"           # settings every cell starts from (optional; default paper)

    [fixed]                    # the same in every cell (optional)
    requests = 300
    planners = ["los", "dijkstra", "exhaustive", "optimal"]

    [grid]                     # every combination of these lists is one setting
    distance_scale = [10, 20, 50]
    wind_speed_mps = [0, 6]

One *cell* is one experiment run: one setting (a point of the grid) with one seed. Option
names may be written with ``-`` or ``_``, and the CLI's short names are accepted
(``background`` for ``background_utilisation``, ``wind_speed``/``wind_from`` for the
``_mps``/``_deg`` fields, ``payloads`` for ``payloads_kg``). Every cell's settings are
validated when the grid is read, before any experiment runs. A cell starts from its preset
(:func:`~skyroute.simulation.experiment.preset_config`; ``preset`` may also be swept) without
the preset's scale-sensitivity runs: in a sweep, the grid is the sensitivity analysis.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from skyroute.errors import ValidationError
from skyroute.simulation.experiment import ExperimentConfig, preset_config, preset_names

ALIASES = {
    "background": "background_utilisation",
    "wind_speed": "wind_speed_mps",
    "wind_from": "wind_from_deg",
    "payloads": "payloads_kg",
    "full_charge_min": "full_charge_s",
    "k": "exhaustive_k",
}
"""Short option names accepted in grid files, and the settings they stand for."""

MAX_CELLS = 100_000
"""Largest number of cells a grid may have (settings times seeds)."""

TUPLE_FIELDS = ("planners", "payloads_kg")
"""Settings whose value is itself a list (a grid gives a list of lists for them)."""


NOT_SWEPT = ("seed", "sensitivity_scales", "sensitivity_requests")
"""Fields of ``ExperimentConfig`` a grid does not set (seeds come from ``seeds``; a sweep's
grid replaces the preset's sensitivity runs)."""


def option_names() -> list[str]:
    """Every setting a grid may name: ``preset`` and the fields of ``ExperimentConfig``."""
    return [f.name for f in dataclasses.fields(ExperimentConfig) if f.name not in NOT_SWEPT]


def _canonical(key: str, where: str) -> str:
    name = key.replace("-", "_")
    name = ALIASES.get(name, name)
    if name == "seed":
        raise ValidationError(f"{where}: 'seed' is set by the top-level 'seeds', not per option")
    if name in NOT_SWEPT:
        raise ValidationError(f"{where}: {key!r} cannot be set in a sweep (the grid replaces it)")
    if name not in option_names():
        raise ValidationError(
            f"{where}: unknown option {key!r}; valid options: {', '.join(option_names())}"
        )
    return name


def _convert(name: str, value: Any, where: str) -> Any:
    """A TOML value as the setting's type (minutes to seconds for ``full_charge_min``)."""
    if name in TUPLE_FIELDS:
        if not isinstance(value, list):
            raise ValidationError(f"{where}: {name} must be a list, got {value!r}")
        return tuple(value)
    if isinstance(value, (list, dict)):
        raise ValidationError(f"{where}: {name} must be a single value, got {value!r}")
    return value


@dataclass(frozen=True, slots=True)
class Cell:
    """One experiment run of a sweep.

    Attributes
    ----------
    setting
        Options that differ from the defaults (name -> value), the same for every seed.
    seed
        Seed of the run.
    """

    setting: tuple[tuple[str, Any], ...]
    seed: int

    @property
    def setting_id(self) -> str:
        """Stable short name of the setting (a hash of its options)."""
        text = json.dumps([[k, v] for k, v in self.setting], sort_keys=True, default=list)
        return hashlib.sha1(text.encode()).hexdigest()[:10]

    @property
    def cell_id(self) -> str:
        """Stable name of the cell: setting and seed (its folder in the results dataset)."""
        return f"{self.setting_id}-s{self.seed}"

    def config(self) -> ExperimentConfig:
        """The experiment settings of this cell."""
        options = dict(self.setting)
        preset = str(options.pop("preset", "paper"))
        if preset not in preset_names():
            raise ValidationError(f"preset: got {preset!r}, expected one of {preset_names()}")
        # one regime per cell, without the main job's extra runs (a grid may set them)
        base = dataclasses.replace(
            preset_config(preset),
            sensitivity_scales=(),
            recharging=False,
            k_check=(),
            wind_check_model=None,
        )
        return dataclasses.replace(base, seed=self.seed, **options)


@dataclass(frozen=True, slots=True)
class Grid:
    """A sweep: the swept options, the fixed ones and the seeds.

    Attributes
    ----------
    swept
        Option name -> the values it takes (in file order).
    fixed
        Option name -> value for every cell.
    seeds
        Seeds run for every setting.
    """

    swept: tuple[tuple[str, tuple[Any, ...]], ...]
    fixed: tuple[tuple[str, Any], ...]
    seeds: tuple[int, ...]

    def settings(self) -> list[tuple[tuple[str, Any], ...]]:
        """Every combination of the swept values, with the fixed options (grid order)."""
        names = [n for n, _ in self.swept]
        out = []
        for combo in itertools.product(*(values for _, values in self.swept)):
            setting = dict(self.fixed)
            setting.update(zip(names, combo, strict=True))
            out.append(tuple(sorted(setting.items())))
        return out

    def cells(self) -> list[Cell]:
        """Every cell: each setting with each seed."""
        return [Cell(s, seed) for s in self.settings() for seed in self.seeds]

    @property
    def swept_names(self) -> list[str]:
        """Names of the options with more than one value."""
        return [n for n, values in self.swept if len(values) > 1]


def _seeds(value: Any) -> tuple[int, ...]:
    if isinstance(value, bool) or not isinstance(value, (int, list)):
        raise ValidationError(f"seeds: got {value!r}, expected a count >= 1 or a list of seeds")
    if isinstance(value, int):
        if not 1 <= value <= MAX_CELLS:
            raise ValidationError(f"seeds: got {value}, expected a count from 1 to {MAX_CELLS}")
        return tuple(range(value))
    if not value or not all(isinstance(s, int) and not isinstance(s, bool) for s in value):
        raise ValidationError(f"seeds: got {value!r}, expected a non-empty list of integers")
    if any(s < 0 for s in value) or len(set(value)) != len(value):
        raise ValidationError(f"seeds: got {value!r}, expected distinct integers >= 0")
    return tuple(value)


def grid_from_dict(data: dict[str, Any], source: str = "grid") -> Grid:
    """Build and validate a grid from its TOML tables (see the module docstring)."""
    unknown = set(data) - {"seeds", "preset", "fixed", "grid"}
    if unknown:
        raise ValidationError(
            f"{source}: unknown top-level key(s) {sorted(unknown)}; expected seeds, preset, "
            "[fixed], [grid]"
        )
    seeds = _seeds(data.get("seeds", 1))
    fixed_raw = data.get("fixed", {})
    grid_raw = data.get("grid", {})
    for name, table in (("fixed", fixed_raw), ("grid", grid_raw)):
        if not isinstance(table, dict):
            raise ValidationError(f"{source}: [{name}] must be a table, got {table!r}")
    fixed: dict[str, Any] = {}
    if "preset" in data:
        fixed["preset"] = data["preset"]
    for key, value in fixed_raw.items():
        name = _canonical(key, f"{source} [fixed]")
        fixed[name] = _scale_units(key, _convert(name, value, f"{source} [fixed] {key}"))
    swept: list[tuple[str, tuple[Any, ...]]] = []
    for key, values in grid_raw.items():
        name = _canonical(key, f"{source} [grid]")
        if name in fixed:
            raise ValidationError(f"{source}: {key} is both fixed and swept")
        if not isinstance(values, list) or not values:
            raise ValidationError(f"{source} [grid] {key}: expected a non-empty list of values")
        converted = tuple(
            _scale_units(key, _convert(name, v, f"{source} [grid] {key}")) for v in values
        )
        if len(set(map(repr, converted))) != len(converted):
            raise ValidationError(f"{source} [grid] {key}: repeated values in {values!r}")
        swept.append((name, converted))
    grid = Grid(tuple(swept), tuple(sorted(fixed.items())), seeds)
    n = math.prod(len(v) for _, v in swept) * len(seeds)
    if n > MAX_CELLS:
        raise ValidationError(f"{source}: {n} cells, at most {MAX_CELLS} allowed")
    for setting in grid.settings():  # every setting must be a valid experiment
        try:
            Cell(setting, seeds[0]).config().drone_spec()
        except (ValidationError, TypeError) as exc:
            shown = ", ".join(f"{k}={v!r}" for k, v in setting if k in dict(swept))
            raise ValidationError(f"{source}: setting {shown or '(fixed)'}: {exc}") from exc
    return grid


def _scale_units(key: str, value: Any) -> Any:
    """``full_charge_min`` is given in minutes; the setting is in seconds."""
    if key.replace("-", "_") == "full_charge_min" and isinstance(value, (int, float)):
        return float(value) * 60.0
    return value


def load_grid(path: str | Path) -> Grid:
    """Read a grid file (TOML), validating every cell's settings."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise ValidationError(f"grid file {path}: cannot read ({exc.strerror})") from exc
    except UnicodeDecodeError as exc:
        raise ValidationError(f"grid file {path}: not UTF-8 text") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ValidationError(f"grid file {path}: not valid TOML ({exc})") from exc
    return grid_from_dict(data, source=f"grid file {path}")
