"""The service's one settings object.

``skyroute serve`` builds :class:`ServiceSettings` from its options and checks them; its
workers are forked from it and inherit them (:mod:`skyroute.service.server`). An app started
by another ASGI server (``uvicorn --factory skyroute.service.app:app_from_env``) reads them
from one environment variable holding JSON (:data:`ENV_VAR`).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from skyroute.errors import ValidationError
from skyroute.model.airspace import DEFAULT_HEADWAY_S
from skyroute.model.levels import DEFAULT_LEVEL_SPACING_M, FlightLevels

ENV_VAR = "SKYROUTE_SERVICE_SETTINGS"
"""Environment variable carrying the settings (JSON) to server workers."""

DEFAULT_DB_URL = "sqlite:///skyroute.db"
"""Default database: an embedded SQLite file in the working directory."""


@dataclass(frozen=True, slots=True)
class ServiceSettings:
    """Everything a server worker needs to plan and book.

    Attributes
    ----------
    db_url
        SQLAlchemy database URL: ``sqlite:///FILE`` or ``postgresql://user@host/db``.
    network
        Network file or embedded network name (None: the embedded default).
    drone
        Catalogue drone flown by every booking.
    energy_model
        Energy model JSON file replacing the drone's (None: the drone's own).
    distance_scale
        Factor multiplying every segment length.
    wind_speed_mps, wind_from_deg
        Constant wind [m/s] and the direction it blows from [deg clockwise from north].
    wind_file
        Piecewise-constant wind series CSV (replaces the constant wind).
    background_utilisation
        Busy fraction of every pad taken by other operators' traffic, in [0, 1).
    seed
        Seed of the background traffic.
    max_attempts
        Plan-and-commit attempts of one booking before it is refused with 503.
    busy_timeout_s
        How long a SQLite writer waits for the lock [s].
    static_dir
        Directory served under ``/static`` (None: nothing is mounted).
    outlines
        GeoJSON file of outlines (buildings, coastline) the map draws under the network.
    max_body_bytes
        Largest request body accepted [bytes]; a larger one gets 413 before it is parsed.
    read_timeout_s
        How long a request's head or body may take to arrive [s] (then 408, or the
        connection is closed).
    idle_timeout_s
        How long an idle keep-alive connection is kept open [s].
    release_tolerance_s
        How far in the past a booking's release may be [s]; earlier releases get 422.
    lead_time_s
        The map's default release: this long after the page is opened [s].
    retry_after_s
        ``Retry-After`` of a 503 while the database is unreachable [s].
    pool_size
        Database connections each worker keeps open (as many again may be opened under a
        burst); at least ``threads``.
    threads
        Threads each worker runs its blocking work in (token checks, bookings, reads); more
        requests wait their turn on the event loop. A worker is one interpreter: threads
        beyond two only contend for its lock, which cost CPU and latency (docs/benchmarks.md).
    headway_s
        Headway between two booked drones [s] (docs/model.md, airspace).
    airspace
        True: bookings are planned around the booked flights and reserve their airspace;
        False: pads only (the service before airspace reservations, for comparison).
    levels, level_spacing_m
        Flight levels per heading sector and their spacing [m] (:mod:`skyroute.model.levels`;
        None: no levels).
    """

    db_url: str = DEFAULT_DB_URL
    network: str | None = None
    drone: str = "m200v2"
    energy_model: str | None = None
    distance_scale: float = 1.0
    wind_speed_mps: float = 0.0
    wind_from_deg: float = 0.0
    wind_file: str | None = None
    background_utilisation: float = 0.0
    seed: int = 0
    max_attempts: int = 8
    busy_timeout_s: float = 30.0
    static_dir: str | None = None
    outlines: str | None = None
    max_body_bytes: int = 1_048_576
    read_timeout_s: float = 30.0
    idle_timeout_s: float = 5.0
    release_tolerance_s: float = 60.0
    lead_time_s: float = 600.0
    retry_after_s: int = 5
    pool_size: int = 5
    threads: int = 2
    headway_s: float = DEFAULT_HEADWAY_S
    airspace: bool = True
    levels: int | None = None
    level_spacing_m: float = DEFAULT_LEVEL_SPACING_M

    def __post_init__(self) -> None:
        if self.levels is not None:
            FlightLevels(self.levels, self.level_spacing_m)  # validates both
        if not self.db_url.startswith(("sqlite:", "postgresql:", "postgresql+", "postgres:")):
            raise ValidationError(
                f"db: got {self.db_url!r}, expected sqlite:///FILE or postgresql://..."
            )
        for name in (
            "distance_scale",
            "busy_timeout_s",
            "read_timeout_s",
            "idle_timeout_s",
            "headway_s",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValidationError(f"{name}: got {value!r}, expected a finite number > 0")
        if not 0.0 <= self.background_utilisation < 1.0:
            raise ValidationError(
                f"background_utilisation: got {self.background_utilisation!r}, "
                "expected a value in [0, 1)"
            )
        for name in ("release_tolerance_s", "lead_time_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValidationError(f"{name}: got {value!r}, expected a finite number >= 0")
        for name in ("max_body_bytes", "retry_after_s", "pool_size", "threads"):
            if getattr(self, name) < 1:
                raise ValidationError(f"{name}: got {getattr(self, name)!r}, expected >= 1")
        if self.threads > self.pool_size:
            raise ValidationError(
                f"threads: got {self.threads!r}, expected at most pool_size ({self.pool_size})"
            )
        if self.max_attempts < 1:
            raise ValidationError(f"max_attempts: got {self.max_attempts!r}, expected >= 1")
        if self.static_dir is not None and not Path(self.static_dir).is_dir():
            raise ValidationError(f"static_dir: {self.static_dir!r} is not a directory")

    def to_json(self) -> str:
        """The settings as JSON (for :data:`ENV_VAR`)."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> ServiceSettings:
        """Settings from :meth:`to_json` output; unknown keys are an error."""
        try:
            data: Any = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValidationError(f"{ENV_VAR}: not valid JSON ({exc.msg})") from exc
        if not isinstance(data, dict):
            raise ValidationError(f"{ENV_VAR}: expected a JSON object")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValidationError(f"{ENV_VAR}: unknown keys {', '.join(unknown)}")
        return cls(**data)

    @classmethod
    def from_env(cls) -> ServiceSettings:
        """Settings from :data:`ENV_VAR`, or the defaults when it is not set."""
        text = os.environ.get(ENV_VAR)
        return cls() if text is None else cls.from_json(text)

    @property
    def dialect(self) -> str:
        """``"sqlite"`` or ``"postgresql"``."""
        return "sqlite" if self.db_url.startswith("sqlite") else "postgresql"
