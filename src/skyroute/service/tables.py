"""The database tables (SQLAlchemy 2 typed ORM), distinct from the API's schemas.

Times are seconds since the Unix epoch (UTC) stored as double precision, the same numbers the
planners use. The schema itself is created by the Alembic migrations in ``migrations/``; these
classes mirror it for queries. On PostgreSQL the reservation table also carries the exclusion
constraint that makes an overlap on one pad impossible to commit (see the first migration).
"""

from __future__ import annotations

from sqlalchemy import (
    Boolean,
    Double,
    ForeignKey,
    Index,
    Integer,
    SmallInteger,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship


class Base(DeclarativeBase):
    """Declarative base of the service's tables."""


class Operator(Base):
    """A fleet operator: owns tokens and bookings."""

    __tablename__ = "operators"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(100), unique=True)
    created_s: Mapped[float] = mapped_column(Double)


class Token(Base):
    """A bearer token; only its SHA-256 hash is stored."""

    __tablename__ = "tokens"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    operator_id: Mapped[int] = mapped_column(ForeignKey("operators.id"), index=True)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    prefix: Mapped[str] = mapped_column(String(16))
    admin: Mapped[bool] = mapped_column(Boolean, default=False)
    created_s: Mapped[float] = mapped_column(Double)
    revoked_s: Mapped[float | None] = mapped_column(Double, nullable=True)

    operator: Mapped[Operator] = relationship()


class Booking(Base):
    """A booked delivery: the request, the plan (JSON) and its status."""

    __tablename__ = "bookings"
    __table_args__ = (UniqueConstraint("operator_id", "idempotency_key", name="uq_booking_idem"),)

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    operator_id: Mapped[int] = mapped_column(ForeignKey("operators.id"), index=True)
    idempotency_key: Mapped[str | None] = mapped_column(String(200), nullable=True)
    status: Mapped[str] = mapped_column(String(16))
    source: Mapped[str] = mapped_column(String(200))
    destination: Mapped[str] = mapped_column(String(200))
    payload_kg: Mapped[float] = mapped_column(Double)
    release_s: Mapped[float] = mapped_column(Double)
    planner: Mapped[str] = mapped_column(String(50))
    charging: Mapped[str] = mapped_column(String(16))
    plan_json: Mapped[str] = mapped_column(Text)
    created_s: Mapped[float] = mapped_column(Double)
    cancelled_s: Mapped[float | None] = mapped_column(Double, nullable=True)

    operator: Mapped[Operator] = relationship()
    reservations: Mapped[list[PadReservation]] = relationship(
        back_populates="booking", order_by="PadReservation.start_s"
    )


class PadReservation(Base):
    """One pad held over ``[start_s, end_s)``; ``cancelled`` rows no longer hold it.

    ``booking_id`` is NULL for other operators' background traffic.
    """

    __tablename__ = "reservations"
    __table_args__ = (Index("ix_reservations_pad_time", "station", "pad", "start_s"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    booking_id: Mapped[str | None] = mapped_column(
        ForeignKey("bookings.id"), nullable=True, index=True
    )
    station: Mapped[str] = mapped_column(String(200))
    pad: Mapped[int] = mapped_column(Integer)
    start_s: Mapped[float] = mapped_column(Double)
    end_s: Mapped[float] = mapped_column(Double)
    cancelled: Mapped[bool] = mapped_column(Boolean, default=False)

    booking: Mapped[Booking | None] = relationship(back_populates="reservations")


class AirspaceLeg(Base):
    """One leg of a booked flight, ``origin`` to ``target`` (station ids) over
    ``[depart_s, arrive_s]``; ``cancelled`` legs no longer hold the air."""

    __tablename__ = "airspace_legs"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    booking_id: Mapped[str] = mapped_column(ForeignKey("bookings.id"), index=True)
    origin: Mapped[str] = mapped_column(String(200))
    target: Mapped[str] = mapped_column(String(200))
    depart_s: Mapped[float] = mapped_column(Double)
    arrive_s: Mapped[float] = mapped_column(Double, index=True)
    cancelled: Mapped[bool] = mapped_column(Boolean, default=False)


class AirspaceInterval(Base):
    """A window ``[start_s, end_s)`` a booked leg holds on one resource (migration 0003).

    ``kind`` is ``"corridor"`` (``resource`` ``corridor:A-B``, ``direction`` +1 or -1) or
    ``"point"`` (``point:P``, ``direction`` 0). The database refuses two live rows of
    different bookings that overlap on one resource (corridors: in opposite directions).
    """

    __tablename__ = "airspace_intervals"
    __table_args__ = (Index("ix_airspace_intervals_resource", "resource", "start_s"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    booking_id: Mapped[str] = mapped_column(ForeignKey("bookings.id"), index=True)
    kind: Mapped[str] = mapped_column(String(16))
    resource: Mapped[str] = mapped_column(String(64))
    direction: Mapped[int] = mapped_column(SmallInteger)
    start_s: Mapped[float] = mapped_column(Double)
    end_s: Mapped[float] = mapped_column(Double)
    cancelled: Mapped[bool] = mapped_column(Boolean, default=False)


class Setting(Base):
    """Key-value facts about the database (e.g. which background days are filled)."""

    __tablename__ = "service_meta"

    key: Mapped[str] = mapped_column(String(200), primary_key=True)
    value: Mapped[str] = mapped_column(Text)
