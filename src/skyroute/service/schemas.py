"""Request and response bodies of the HTTP API (pydantic), distinct from the tables.

Times are seconds since the Unix epoch (UTC) as floats. A request may give ``release_time``
(RFC 3339 with an offset, e.g. ``2026-12-15T09:30:00Z``) instead of ``release_s``. The
schemas check only the JSON shapes, strictly (a number is a JSON number, never a boolean or a
numeric string); the values are checked by the model's own request
validation (:func:`skyroute.model.request.validate_request`), whose message names the field.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import AwareDatetime, BaseModel, ConfigDict, Field, model_validator

from skyroute.model.request import Request
from skyroute.service.planning import Order


class DeliveryBody(BaseModel):
    """A delivery to plan or book."""

    model_config = ConfigDict(extra="forbid")

    source: str = Field(
        min_length=1, max_length=200, strict=True, description="Source station id."
    )
    destination: str = Field(
        min_length=1, max_length=200, strict=True, description="Destination station id."
    )
    payload_kg: float = Field(
        description="Package mass [kg] (a JSON number: no booleans, no strings).",
        allow_inf_nan=False,
        strict=True,
    )
    release_s: float | None = Field(
        default=None,
        description="Time the package is ready [s since the Unix epoch, UTC; a JSON number].",
        allow_inf_nan=False,
        strict=True,
    )
    release_time: AwareDatetime | None = Field(
        default=None, description="The release time in RFC 3339 (instead of release_s)."
    )
    planner: str = Field(
        default="optimal", max_length=50, strict=True, description="Planner name."
    )
    charging: Literal["full", "partial"] = Field(
        default="full", description="Charging policy (partial: optimal planner only)."
    )

    @model_validator(mode="after")
    def _one_release(self) -> DeliveryBody:
        if (self.release_s is None) == (self.release_time is None):
            raise ValueError("give exactly one of release_s and release_time")
        return self

    def order(self, request_id: str = "api") -> Order:
        """The order this body asks for."""
        if self.release_s is not None:
            release = float(self.release_s)
        else:
            assert self.release_time is not None
            release = self.release_time.timestamp()
        request = Request(request_id, self.source, self.destination, release, self.payload_kg)
        return Order(request, self.planner, self.charging)


class ReservationOut(BaseModel):
    """One pad held by a booking over ``[start_s, end_s)``."""

    station: str
    pad: int
    start_s: float
    end_s: float


class BookingOut(BaseModel):
    """A booking, its plan (as ``skyroute plan --json`` prints one) and its pads."""

    id: str
    operator: str
    status: Literal["booked", "cancelled"]
    created_s: float
    cancelled_s: float | None = None
    plan: dict[str, Any]
    reservations: list[ReservationOut]


class ReservationView(BaseModel):
    """A live reservation as seen by an operator; ``booking_id`` only on the caller's own
    (admins see every booking id)."""

    station: str
    pad: int
    start_s: float
    end_s: float
    mine: bool
    booking_id: str | None = None


class AirspaceLegView(BaseModel):
    """A booked leg, ``origin`` to ``target`` (station ids) over ``[depart_s, arrive_s]``
    [s since epoch]; ``booking_id`` only on the caller's own (admins see every one)."""

    origin: str
    target: str
    depart_s: float
    arrive_s: float
    mine: bool
    booking_id: str | None = None


class HealthOut(BaseModel):
    """Liveness and the kind of database."""

    status: Literal["ok"]
    database: Literal["sqlite", "postgresql"]


class HealthDown(BaseModel):
    """The service is up but a dependency it needs is not."""

    status: Literal["unavailable"]
    database: Literal["sqlite", "postgresql"]
    down: list[Literal["database"]] = Field(description="The dependencies that do not answer.")
    detail: str


class ErrorOut(BaseModel):
    """An error with a message (401, 403, 404, 408, 413)."""

    detail: str


class DatabaseDownOut(BaseModel):
    """503: the database does not answer; retry after ``Retry-After`` seconds."""

    detail: str
    dependency: Literal["database"]


class StationOut(BaseModel):
    """A station of the network."""

    id: str
    name: str
    lon: float
    lat: float
    altitude_m: float
    pads: int


class DroneOut(BaseModel):
    """The drone every booking flies."""

    name: str
    max_payload_kg: float
    capacity_j: float


class NetworkOut(BaseModel):
    """Everything a map of the network needs."""

    name: str
    stations: list[StationOut]
    no_fly_zones: dict[str, Any] = Field(description="GeoJSON FeatureCollection of polygons.")
    segment_count: int
    segments: list[tuple[str, str]] = Field(description="Directed segments (from, to).")
    drone: DroneOut
    distance_scale: float
    planners: list[str]


class OperatorOut(BaseModel):
    """An operator and the number of its bookings (admin view)."""

    name: str
    bookings: int
    active_tokens: int
