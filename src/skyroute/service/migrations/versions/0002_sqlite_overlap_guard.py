"""SQLite: triggers that refuse an overlapping live reservation of one pad.

PostgreSQL has had the exclusion constraint since revision 0001. SQLite has no exclusion
constraints, so two triggers (before INSERT, before UPDATE) abort a statement that would leave
two live reservations of one pad overlapping in time, with the constraint's name
``reservations_no_overlap`` in the message. The booking code serialises writers anyway (the
write lock of ``BEGIN IMMEDIATE``); the triggers make an overlap impossible to commit for any
writer, SQL typed by hand included.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-18
"""

from __future__ import annotations

from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None

_GUARD = """
CREATE TRIGGER reservations_no_overlap_{event}
BEFORE {what} ON reservations
WHEN NOT NEW.cancelled
BEGIN
    SELECT RAISE(ABORT, 'reservations_no_overlap: the pad is held at that time')
    WHERE EXISTS (
        SELECT 1 FROM reservations AS r
        WHERE r.station = NEW.station AND r.pad = NEW.pad AND NOT r.cancelled
          AND r.id IS NOT NEW.id AND r.start_s < NEW.end_s AND NEW.start_s < r.end_s
    );
END
"""

_EVENTS = {
    "insert": "INSERT",
    "update": "UPDATE OF station, pad, start_s, end_s, cancelled",
}


def upgrade() -> None:
    """Create the triggers (SQLite only)."""
    if op.get_bind().dialect.name != "sqlite":
        return
    for event, what in _EVENTS.items():
        op.execute(_GUARD.format(event=event, what=what))


def downgrade() -> None:
    """Drop the triggers (SQLite only)."""
    if op.get_bind().dialect.name != "sqlite":
        return
    for event in _EVENTS:
        op.execute(f"DROP TRIGGER IF EXISTS reservations_no_overlap_{event}")
