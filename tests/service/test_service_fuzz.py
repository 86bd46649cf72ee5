"""Schemathesis against the served ``/openapi.json``: no 500, and every answer as documented.

Runs the real ``schemathesis`` command against the real server, bounded (a fixed number of
examples per operation, a time budget) and seeded so a run is reproducible. Both an operator
token and an admin token are used, so the admin route is exercised too. Besides "no server
error", every answer's status code, content type, headers and body must be the ones the
document lists for that operation.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import Running
from .support import auth

pytestmark = pytest.mark.xdist_group("service-api")

SCHEMATHESIS = Path(sys.executable).parent / "schemathesis"
CHECKS = (
    "not_a_server_error",
    "status_code_conformance",
    "content_type_conformance",
    "response_headers_conformance",
    "response_schema_conformance",
)


@pytest.mark.parametrize("who", ["alpha", "admin"])
def test_no_generated_request_gets_a_server_error(
    running: Running, who: str, tmp_path: Path
) -> None:
    header = auth(running.tokens[who])["Authorization"]
    cmd = [
        str(SCHEMATHESIS),
        "run",
        f"{running.server.url}/openapi.json",
        "--checks",
        ",".join(CHECKS),
        "--max-examples",
        "25",
        "--seed",
        "7",
        "--request-timeout",  # schemathesis's default is 10 s; the test's own limit bounds it
        "900",
        "--workers",
        "1",
        "--header",
        f"Authorization: {header}",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, check=False)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-6000:]
    assert "passed" in out
    assert "Server error" not in out
