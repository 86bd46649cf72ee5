"""Plans as JSON: the output of ``skyroute plan --json`` read back.

Each plan is an object in the shape of :meth:`skyroute.model.plan.Plan.to_dict`: planner,
request, status, route and the legs (flights and stops) with their times in seconds, and
the ``context`` it was planned in (:func:`plan_context`):

- ``network``: ``name``, ``source`` (the file's absolute path, or the embedded network's
  name) and ``sha256``, the SHA-256 of the file's bytes (its content hash: the same file
  elsewhere has the same hash, an edited one another);
- ``distance_scale``;
- ``wind``: ``{"speed_mps", "from_deg"}`` for a constant wind, or ``{"file", "sha256"}``
  for a wind series;
- ``drone``: the catalogue name; ``energy_model``: None (the drone's own) or
  ``{"file", "sha256"}``.

Readers of a plan file (BlueSky export and cross-check) take these from the file; an option
given that disagrees is refused (:func:`refuse`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from skyroute.errors import ValidationError
from skyroute.io._validate import finite_number
from skyroute.io.geojson import EMBEDDED

DEFAULT_NETWORK = "sydney-cbd"
"""The network used when none is given."""


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes, in hex.

    Raises
    ------
    ValidationError
        If the file cannot be read.
    """
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as exc:
        raise ValidationError(f"file {str(path)!r}: cannot read ({exc.strerror})") from None


def network_source(path: str | Path | None) -> tuple[str, str]:
    """``(source, sha256)`` of a network: an absolute file path, or an embedded name."""
    if path is None or str(path) in EMBEDDED:
        key = DEFAULT_NETWORK if path is None else str(path)
        data = resources.files("skyroute").joinpath(f"data/{key}.geojson").read_bytes()
        return key, hashlib.sha256(data).hexdigest()
    return str(Path(path).resolve()), file_sha256(path)


def plan_context(
    *,
    network_path: str | Path | None,
    network_name: str,
    distance_scale: float,
    wind_speed: float | None,
    wind_from: float | None,
    wind_file: str | Path | None,
    drone: str,
    energy_model: str | Path | None,
    levels: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """What a plan was planned on (module docstring); ``levels`` (the flight levels'
    ``{"count", "spacing_m"}``, :mod:`skyroute.model.levels`) is recorded when given."""
    source, digest = network_source(network_path)
    wind: dict[str, Any] = (
        {"file": str(Path(wind_file).resolve()), "sha256": file_sha256(wind_file)}
        if wind_file is not None
        else {"speed_mps": float(wind_speed or 0.0), "from_deg": float(wind_from or 0.0)}
    )
    return {
        "network": {"name": network_name, "source": source, "sha256": digest},
        "distance_scale": float(distance_scale),
        "wind": wind,
        "drone": drone,
        "energy_model": (
            None
            if energy_model is None
            else {"file": str(Path(energy_model).resolve()), "sha256": file_sha256(energy_model)}
        ),
    } | ({} if levels is None else {"levels": dict(levels)})


def read_context(plans: Sequence[Mapping[str, Any]], label: str) -> dict[str, Any] | None:
    """The one ``context`` of the plans of a file, or None when they carry none.

    Raises
    ------
    ValidationError
        If some plans carry one and others not, they differ, or one is malformed.
    """
    found = [p.get("context") for p in plans]
    if all(c is None for c in found):
        return None
    first = found[0]
    for i, c in enumerate(found):
        if c != first:
            raise ValidationError(
                f"{label} item {i} context: differs from item 0's; a plan file is flown in one "
                "context (network, distance scale, wind)"
            )
    if not isinstance(first, dict):
        raise ValidationError(f"{label} context: got {first!r}, expected an object")
    for key, kind in (("network", dict), ("distance_scale", float), ("wind", dict)):
        value = first.get(key)
        ok = isinstance(value, kind) or (kind is float and isinstance(value, int))
        if not ok or isinstance(value, bool):
            raise ValidationError(
                f"{label} context {key}: got {value!r}, expected "
                + ("an object" if kind is dict else "a number")
            )
    return first


def refuse(what: str, given: object, planned: object, label: str) -> ValidationError:
    """The one-line refusal of an option that disagrees with the plan file's context."""
    return ValidationError(
        f"{what}: got {given}, but {Path(label).name} was planned with {planned}; drop the "
        "option or give the same"
    )


def load_plans_json(path: str | Path) -> list[dict[str, Any]]:
    """Plans from a JSON file: ``skyroute plan --json`` output (a list) or one plan object.

    Raises
    ------
    ValidationError
        If the file is not JSON or holds no plan objects.
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        raise ValidationError(f"plan file: {str(p)!r} does not exist") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValidationError(f"plan file {str(p)!r}: not readable JSON ({exc})") from None
    items = data if isinstance(data, list) else [data]
    for i, item in enumerate(items):
        if not isinstance(item, dict) or "legs" not in item or "planner" not in item:
            raise ValidationError(
                f"plan file {str(p)!r} item {i}: expected a plan object with 'planner' and "
                "'legs' (the output of 'skyroute plan --json')"
            )
    return items


def plan_number(plan_label: str, leg: Mapping[str, Any], key: str) -> float:
    """``leg[key]`` as a finite float, or an error naming ``plan_label`` and ``key``."""
    value = leg.get(key)
    if not finite_number(value):
        raise ValidationError(f"{plan_label} {key}: got {value!r}, expected a finite number")
    return float(value)


def plan_runs(plan: Mapping[str, Any], label: str) -> list[list[Mapping[str, Any]]]:
    """Flights of a delivered plan grouped into airborne runs (split at stops)."""
    legs = plan.get("legs")
    if not isinstance(legs, list) or not legs:
        raise ValidationError(f"{label} legs: got {legs!r}, expected a non-empty list")
    runs: list[list[Mapping[str, Any]]] = [[]]
    for j, leg in enumerate(legs):
        kind = leg.get("kind") if isinstance(leg, Mapping) else None
        if kind == "flight":
            runs[-1].append(leg)
        elif kind == "stop":
            if runs[-1]:
                runs.append([])
        else:
            raise ValidationError(
                f"{label} leg {j} kind: got {kind!r}, expected 'flight' or 'stop'"
            )
    return [r for r in runs if r]
