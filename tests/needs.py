"""What a test does when something it needs outside Python's own packages is missing.

Locally a missing PostgreSQL, Chromium, BlueSky or atheris skips the tests that need it, with
the reason. Under CI (``CI=true``; ``.ci/run`` sets it and installs all four) it fails them
instead, so a broken installation cannot pass as a green run with fewer tests.
"""

from __future__ import annotations

import importlib.util
import os
from typing import NoReturn

import pytest


def in_ci() -> bool:
    """True when the suite runs under CI (``CI=true``)."""
    return os.environ.get("CI") == "true"


def unavailable(what: str, remedy: str) -> NoReturn:
    """Skip the test, or under CI fail it, because ``what`` is missing.

    Parameters
    ----------
    what
        What is missing and why, e.g. ``"PostgreSQL is not running on 127.0.0.1:5432"``.
    remedy
        How to provide it, e.g. ``"start it as .ci/run does"``.
    """
    message = f"{what}: {remedy}"
    if in_ci():
        pytest.fail(f"CI=true and {message}", pytrace=False)
    pytest.skip(message)


def require_module(name: str, remedy: str) -> None:
    """Skip (or under CI fail) unless the Python package ``name`` can be imported."""
    if importlib.util.find_spec(name) is None:
        unavailable(f"{name} is not installed", remedy)
