"""Reading a user's JSON or CSV file with one clear error for every way it can be unreadable."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

from skyroute.errors import ValidationError
from skyroute.model.bounds import MAX_INPUT_FILE_BYTES

_MAGIC = {
    b"\x1f\x8b": "gzip-compressed (decompress it first)",
    b"PK\x03\x04": "a zip archive (extract it first)",
    b"\x89PNG": "a PNG image",
    b"%PDF": "a PDF document",
}


def decode_text(data: bytes, what: str) -> str:
    """UTF-8 text of a file's bytes (a byte-order mark is allowed).

    Raises
    ------
    ValidationError
        Naming ``what`` (e.g. ``"network file x.geojson"``) and the first bad byte.
    """
    for magic, kind in _MAGIC.items():
        if data.startswith(magic):
            raise ValidationError(f"{what}: is {kind}, expected UTF-8 text")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValidationError(
            f"{what}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            "expected a UTF-8 text file"
        ) from None


def read_bytes(path: Path, what: str, limit: int = MAX_INPUT_FILE_BYTES) -> bytes:
    """A file's bytes, refusing folders, unreadable files and files above ``limit`` bytes."""
    try:
        if path.is_dir():
            raise ValidationError(f"{what}: is a folder, expected a file")
        size = path.stat().st_size
        if size > limit:
            raise ValidationError(
                f"{what}: {size} bytes, above the limit of {limit} bytes for this kind of file"
            )
        with path.open("rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise ValidationError(f"{what}: cannot read ({exc.strerror or exc})") from None
    if len(data) > limit:
        raise ValidationError(f"{what}: above the limit of {limit} bytes for this kind of file")
    return data


def parse_json(text: str, what: str) -> Any:
    """Parse JSON text; every failure becomes one ValidationError naming ``what``."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValidationError(
            f"{what}: not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"
        ) from None
    except RecursionError:
        raise ValidationError(f"{what}: JSON nested too deeply to be a valid file") from None
    except ValueError as exc:  # e.g. an integer literal of more than 4300 digits
        raise ValidationError(f"{what}: not valid JSON ({str(exc)[:100]})") from None


def read_json(path: str | Path, what: str) -> Any:
    """Read and parse a JSON file (see :func:`read_bytes`, :func:`decode_text`)."""
    p = Path(path)
    return parse_json(decode_text(read_bytes(p, what), what), what)


def read_csv_rows(
    path: Path, what: str, limit: int = MAX_INPUT_FILE_BYTES
) -> tuple[list[str], list[dict[str, str]]]:
    """The header and the rows (column -> text) of a UTF-8 CSV file.

    Raises
    ------
    ValidationError
        Naming ``what`` for a folder, an unreadable, oversized, binary or non-UTF-8 file, or
        text that is not CSV.
    """
    text = decode_text(read_bytes(path, what, limit), what)
    try:
        reader = csv.DictReader(io.StringIO(text, newline=""))
        fields = [f for f in (reader.fieldnames or []) if f is not None]
        rows = list(reader)
    except csv.Error as exc:
        raise ValidationError(f"{what}: not a CSV file ({exc})") from None
    return fields, rows
