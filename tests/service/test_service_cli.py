"""``skyroute token`` and ``skyroute serve`` from the real command line."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from sqlalchemy import create_engine, text

from .support import create_token, run_cli

pytestmark = pytest.mark.xdist_group("service-store")


def test_token_create_prints_it_once_and_stores_only_its_hash(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'tokens.db'}"
    proc = run_cli("token", "create", "--db", url, "--operator", "acme", "--admin")
    token = proc.stdout.strip()
    assert proc.stdout.count("\n") == 1
    assert token.startswith("sky_")
    assert len(token) > 40
    engine = create_engine(url)
    with engine.connect() as conn:
        rows = conn.execute(text("SELECT * FROM tokens")).mappings().all()
    engine.dispose()
    assert len(rows) == 1
    assert rows[0]["token_hash"] == hashlib.sha256(token.encode()).hexdigest()
    assert rows[0]["admin"]
    assert not any(token in str(v) for v in rows[0].values())


def test_token_revoke_by_token_and_by_operator(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'tokens.db'}"
    a = create_token(url, "acme")
    create_token(url, "acme")
    assert run_cli("token", "revoke", "--db", url, a).stdout.strip() == "revoked 1 token(s)"
    again = run_cli("token", "revoke", "--db", url, a, check=False)
    assert again.returncode == 2
    assert again.stderr.startswith("error: token revoke: no active token")
    assert run_cli("token", "revoke", "--db", url, "--operator", "acme").stdout.startswith(
        "revoked 1"
    )


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["token", "create", "--db", "mysql://x/y", "--operator", "a"], "db:"),
        (
            [
                "token",
                "create",
                "--db",
                "postgresql://postgres@127.0.0.1:1/none",
                "--operator",
                "a",
            ],
            "db: cannot open",
        ),
        (["token", "create", "--db", "sqlite:///{tmp}/t.db", "--operator", " a"], "operator:"),
        (
            ["serve", "--db", "sqlite:///{tmp}/s.db", "--network", "{tmp}/missing.geojson"],
            "missing.geojson",
        ),
        (["serve", "--db", "sqlite:///{tmp}/s.db", "--drone", "zeppelin"], "drone:"),
        (
            ["serve", "--db", "sqlite:///{tmp}/s.db", "--background-utilisation", "1.5"],
            "background-utilisation",
        ),
        (
            ["serve", "--db", "sqlite:///{tmp}/s.db", "--wind-speed", "3", "--wind-file", "w.csv"],
            "wind:",
        ),
        (["serve", "--db", "sqlite:///{tmp}/s.db", "--distance-scale", "-1"], "--distance-scale"),
        (["serve", "--db", "sqlite:///{tmp}/s.db", "--headway-s", "0"], "--headway-s"),
    ],
)
def test_bad_options_print_one_line_and_exit_2(
    tmp_path: Path, args: list[str], needle: str
) -> None:
    proc = run_cli(*[a.format(tmp=tmp_path) for a in args], check=False)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("error: ")
    assert needle in proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1
    assert not (tmp_path / "s.db").exists()
