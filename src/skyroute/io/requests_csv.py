"""Delivery requests from a CSV file, and plans back to one.

A requests file has a header and one row per package, with the columns ``id`` (optional;
``r<line>`` when absent or empty), ``source``, ``destination`` (station ids), ``release_s``
(optional, default 0) [s] and ``payload_kg`` [kg]. Every problem names the file, the line, the
column, the value and what was expected. The plans file written back has one row per plan (see
:data:`PLAN_COLUMNS`).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from skyroute.errors import ValidationError, show
from skyroute.model._files import read_csv_rows
from skyroute.model.bounds import MAX_REQUESTS, MAX_TIME_S
from skyroute.model.plan import Plan, Stop
from skyroute.model.request import Request

REQUIRED = ("source", "destination", "payload_kg")
"""Columns every requests file must have."""

PLAN_COLUMNS = (
    "id",
    "source",
    "destination",
    "release_s",
    "payload_kg",
    "planner",
    "status",
    "reason",
    "delivery_time_s",
    "energy_j",
    "stops",
    "stop_stations",
    "route",
    "proven_optimal",
    "compute_ms",
)
"""Columns of a plans file: the request, then the plan (``route`` and ``stop_stations`` are
station ids joined by spaces; ``delivery_time_s`` and ``energy_j`` are empty when the request
could not be served)."""


def _number(what: str, line: int, column: str, text: str | None, low: float, high: float) -> float:
    try:
        value = float(text or "")
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or not low <= value <= high:
        raise ValidationError(
            f"{what} line {line} column {column}: got {show(text)}, expected a number in "
            f"[{low:g}, {high:g}]"
        )
    return value


def read_requests(path: str | Path) -> list[Request]:
    """The requests of a CSV file (see the module docstring).

    Raises
    ------
    ValidationError
        For an unreadable file, a missing column, an empty station id, a release time or
        payload that is not a number in range, a repeated id, or no rows at all.
    """
    path = Path(path)
    what = f"requests file {path}"
    fields, rows = read_csv_rows(path, what)
    missing = [c for c in REQUIRED if c not in fields]
    if missing:
        raise ValidationError(
            f"{what}: missing column {', '.join(repr(c) for c in missing)}; found "
            f"{show(fields)}, expected {', '.join(REQUIRED)} (and optionally id, release_s)"
        )
    if not rows:
        raise ValidationError(f"{what}: no requests, expected at least one row under the header")
    if len(rows) > MAX_REQUESTS:
        raise ValidationError(f"{what}: {len(rows)} rows, expected at most {MAX_REQUESTS}")
    out: list[Request] = []
    seen: dict[str, int] = {}
    for line, row in enumerate(rows, start=2):
        rid = (row.get("id") or "").strip() or f"r{line}"
        if rid in seen:
            raise ValidationError(
                f"{what} line {line} column id: {show(rid)} repeats line {seen[rid]}, expected "
                "a unique id per request"
            )
        seen[rid] = line
        ends = []
        for column in ("source", "destination"):
            station = (row.get(column) or "").strip()
            if not station:
                raise ValidationError(
                    f"{what} line {line} column {column}: got {show(row.get(column))}, "
                    "expected a station id"
                )
            ends.append(station)
        release = row.get("release_s")
        release_s = 0.0
        if release is not None and release.strip():
            release_s = _number(what, line, "release_s", release, 0.0, MAX_TIME_S)
        payload = _number(what, line, "payload_kg", row.get("payload_kg"), 0.0, math.inf)
        out.append(Request(rid, ends[0], ends[1], release_s, payload))
    return out


def _cell(value: float) -> str:
    return repr(float(value)) if math.isfinite(value) else ""


def plans_csv(plans: Sequence[Plan]) -> str:
    """The plans as CSV text with the columns :data:`PLAN_COLUMNS`."""
    buffer = io.StringIO(newline="")
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(PLAN_COLUMNS)
    for p in plans:
        r = p.request
        stations = [leg.station for leg in p.legs if isinstance(leg, Stop)]
        writer.writerow(
            [
                r.id,
                r.source,
                r.destination,
                repr(float(r.release_s)),
                repr(float(r.payload_kg)),
                p.planner,
                p.status,
                p.reason,
                _cell(p.delivery_time_s),
                _cell(p.energy_j),
                len(stations),
                " ".join(stations),
                " ".join(p.route),
                "" if p.proven_optimal is None else str(p.proven_optimal).lower(),
                f"{p.compute_ms:.3f}",
            ]
        )
    return buffer.getvalue()
