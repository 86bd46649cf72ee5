"""Booked flights: their legs and the airspace intervals the database keeps apart.

``airspace_legs`` holds one row per flown leg of a booking (what ``GET /v1/airspace`` lists
and what planning reads back into an airspace calendar). ``airspace_intervals`` holds, per
leg, the time windows it occupies on each resource (docs/service.md, "Airspace in the
database"):

* ``kind = 'corridor'``: the undirected segment ``corridor:A-B`` (station indices ``A < B``),
  ``[entry, exit + w)`` tagged with the direction flown (+1 for A->B, -1 for B->A);
* ``kind = 'point'``: a station (``point:S``, ``S`` its index) or a crossing (``point:N+P``),
  ``[t, t + w)`` per pass;

with ``w`` the headway less a rounding margin. On PostgreSQL two partial exclusion constraints
(btree_gist) refuse two live rows of different bookings on one resource whose windows overlap
(for corridors: in opposite directions); on SQLite two triggers do the same, with the
constraint's name in the message.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-18
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None

_RANGE = "skyroute_floatrange(start_s, end_s, '[)')"

_CONSTRAINTS = {
    "airspace_corridor_no_conflict": (
        f"resource WITH =, booking_id WITH <>, direction WITH <>, {_RANGE} WITH &&",
        "kind = 'corridor'",
    ),
    "airspace_point_no_conflict": (
        f"resource WITH =, booking_id WITH <>, {_RANGE} WITH &&",
        "kind = 'point'",
    ),
}

_GUARD = """
CREATE TRIGGER airspace_no_conflict_{event}
BEFORE {what} ON airspace_intervals
WHEN NOT NEW.cancelled
BEGIN
    SELECT RAISE(ABORT, 'airspace_no_conflict: a booked flight is there at that time')
    WHERE EXISTS (
        SELECT 1 FROM airspace_intervals AS r
        WHERE r.resource = NEW.resource AND r.kind = NEW.kind AND NOT r.cancelled
          AND r.booking_id <> NEW.booking_id AND r.id IS NOT NEW.id
          AND (NEW.kind = 'point' OR r.direction <> NEW.direction)
          AND r.start_s < NEW.end_s AND NEW.start_s < r.end_s
    );
END
"""

_EVENTS = {
    "insert": "INSERT",
    "update": "UPDATE OF resource, kind, direction, start_s, end_s, cancelled",
}


def upgrade() -> None:
    """Create both tables and the guard of the dialect."""
    op.create_table(
        "airspace_legs",
        sa.Column("id", sa.Integer, primary_key=True),
        sa.Column("booking_id", sa.String(32), sa.ForeignKey("bookings.id"), nullable=False),
        sa.Column("origin", sa.String(200), nullable=False),
        sa.Column("target", sa.String(200), nullable=False),
        sa.Column("depart_s", sa.Double, nullable=False),
        sa.Column("arrive_s", sa.Double, nullable=False),
        sa.Column("cancelled", sa.Boolean, nullable=False),
        sa.CheckConstraint("arrive_s >= depart_s", name="ck_airspace_leg_times"),
    )
    op.create_index("ix_airspace_legs_booking_id", "airspace_legs", ["booking_id"])
    op.create_index("ix_airspace_legs_arrive_s", "airspace_legs", ["arrive_s"])
    op.create_table(
        "airspace_intervals",
        sa.Column("id", sa.Integer, primary_key=True),
        sa.Column("booking_id", sa.String(32), sa.ForeignKey("bookings.id"), nullable=False),
        sa.Column("kind", sa.String(16), nullable=False),
        sa.Column("resource", sa.String(64), nullable=False),
        sa.Column("direction", sa.SmallInteger, nullable=False),
        sa.Column("start_s", sa.Double, nullable=False),
        sa.Column("end_s", sa.Double, nullable=False),
        sa.Column("cancelled", sa.Boolean, nullable=False),
        sa.CheckConstraint("end_s > start_s", name="ck_airspace_interval"),
        sa.CheckConstraint("kind IN ('corridor', 'point')", name="ck_airspace_kind"),
    )
    op.create_index("ix_airspace_intervals_booking_id", "airspace_intervals", ["booking_id"])
    op.create_index("ix_airspace_intervals_resource", "airspace_intervals", ["resource", "start_s"])
    dialect = op.get_bind().dialect.name
    if dialect == "postgresql":
        op.execute("CREATE EXTENSION IF NOT EXISTS btree_gist")
        for name, (columns, kind) in _CONSTRAINTS.items():
            op.execute(
                f"ALTER TABLE airspace_intervals ADD CONSTRAINT {name} "
                f"EXCLUDE USING gist ({columns}) WHERE ({kind} AND NOT cancelled)"
            )
    elif dialect == "sqlite":
        for event, what in _EVENTS.items():
            op.execute(_GUARD.format(event=event, what=what))


def downgrade() -> None:
    """Drop both tables (and the SQLite triggers with them)."""
    if op.get_bind().dialect.name == "sqlite":
        for event in _EVENTS:
            op.execute(f"DROP TRIGGER IF EXISTS airspace_no_conflict_{event}")
    op.drop_table("airspace_intervals")
    op.drop_table("airspace_legs")
