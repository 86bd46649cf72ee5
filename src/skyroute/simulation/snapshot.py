"""What an experiment computed, without its timings: for checking that two runs agree.

A snapshot holds every cell of ``results.csv`` except the planners' compute times, as
written (the CSV's six-decimal text), and every field of every scale-sensitivity outcome as
JSON (floats in their shortest exact form). Two runs of the same settings agree when their
rows are equal and their sensitivity outcomes equal to within ``SENSITIVITY_REL_TOL`` (the
outcomes are means taken by NumPy, whose summation order depends on the CPU's vector
instructions: the same plans give means that differ in the last bit or two on another
machine); :func:`differences` names where they do not. The benchmark of the main
job and the test of its parallel execution compare against snapshots written by earlier
versions (``bench/bench_experiment.py``, ``tests/data/``).
"""

from __future__ import annotations

import csv
import dataclasses
import gzip
import io
import json
import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from skyroute.simulation.experiment import ExperimentResult, results_csv

TIMING_COLUMNS = ("compute_ms",)
"""Columns of ``results.csv`` that measure the machine, not the plans (left out)."""

SENSITIVITY_REL_TOL = 1e-12
"""Relative tolerance on the floats of the sensitivity outcomes (means over requests): far
below the six decimals ``results.csv`` keeps, far above the ~1e-16 of a reordered sum."""


def snapshot(result: ExperimentResult) -> dict[str, Any]:
    """The run's results without timings: ``columns``, ``rows`` (CSV text), ``sensitivity``
    and, with a recharging regime, its rows as ``recharging_rows``."""
    header, rows = _rows(result)
    sensitivity = json.loads(json.dumps([dataclasses.asdict(o) for o in result.sensitivity]))
    out = {"columns": header, "rows": rows, "sensitivity": sensitivity}
    if result.recharging is not None:
        out["recharging_rows"] = _rows(result.recharging)[1]
    return out


def _rows(result: ExperimentResult) -> tuple[list[str], list[list[str]]]:
    reader = csv.reader(io.StringIO(results_csv(result)))
    header = next(reader)
    keep = [i for i, name in enumerate(header) if name not in TIMING_COLUMNS]
    return [header[i] for i in keep], [[row[i] for i in keep] for row in reader]


def differences(expected: dict[str, Any], got: dict[str, Any], limit: int = 5) -> list[str]:
    """Where ``got`` departs from ``expected``: at most ``limit`` lines (empty: they agree)."""
    out: list[str] = []
    if expected["columns"] != got["columns"]:
        return [f"columns differ: {expected['columns']} vs {got['columns']}"]
    cols = expected["columns"]
    if len(expected["rows"]) != len(got["rows"]):
        out.append(f"{len(expected['rows'])} rows expected, {len(got['rows'])} found")
    for n, (a, b) in enumerate(zip(expected["rows"], got["rows"], strict=False)):
        if a != b and len(out) < limit:
            cells = [f"{c}: {x!r} -> {y!r}" for c, x, y in zip(cols, a, b, strict=True) if x != y]
            out.append(f"row {n + 1} ({a[0]}, {a[cols.index('planner')]}): " + ", ".join(cells))
    if expected.get("recharging_rows") != got.get("recharging_rows") and len(out) < limit:
        out.append("the recharging regime's rows differ")
    sa, sb = _canonical(expected["sensitivity"]), _canonical(got["sensitivity"])
    if not _close(expected["sensitivity"], got["sensitivity"]) and len(out) < limit:
        out.append(f"sensitivity outcomes differ:\n  expected {sa}\n  got      {sb}")
    return out


def _close(a: Any, b: Any) -> bool:
    """Equal, but floats only to within :data:`SENSITIVITY_REL_TOL` (NaN equals NaN)."""
    if isinstance(a, float) and isinstance(b, float):
        both_nan = math.isnan(a) and math.isnan(b)
        return both_nan or math.isclose(a, b, rel_tol=SENSITIVITY_REL_TOL, abs_tol=0.0)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    return bool(type(a) is type(b) and a == b)


def _canonical(value: Sequence[Any]) -> str:
    return json.dumps(value, sort_keys=True)


def write_snapshots(path: str | Path, snapshots: dict[str, dict[str, Any]]) -> None:
    """Write named snapshots as gzipped JSON (to a temporary file, then renamed)."""
    path = Path(path)
    data = gzip.compress(json.dumps(snapshots, sort_keys=True).encode(), mtime=0)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def read_snapshots(path: str | Path) -> dict[str, dict[str, Any]]:
    """Named snapshots written by :func:`write_snapshots`."""
    loaded: dict[str, dict[str, Any]] = json.loads(gzip.decompress(Path(path).read_bytes()))
    return loaded
