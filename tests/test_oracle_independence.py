"""The oracle (tests/oracle) and the plan validator (tests/plan_check.py) stay independent.

They may take from skyroute only what they check or plain input data. The allow-list:

* ``skyroute.model.plan`` in ``tests/plan_check.py`` only: the Plan, Flight and Stop types
  are the object under test (the validator tells the legs apart by type).

Everything else they read - a planning context's stations, drone settings, wind rows and pad
reservations (``oracle/world.py``) - is read by attribute off objects handed to them, never
imported, and every value computed from it (geometry, wind angles, prices, charge times, pad
starts) is their own. A new import of skyroute there, direct, relative or dynamic, fails here.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

TESTS = Path(__file__).parent
CHECKED = [*sorted((TESTS / "oracle").glob("*.py")), TESTS / "plan_check.py"]
ALLOWED: dict[str, set[str]] = {
    "plan_check.py": {"skyroute.model.plan"},
    # The airspace brute force checks the search around booked flights, not the physics: it
    # takes each segment's time and energy from the context it is given (Context.segment),
    # the network's stations and segments, and the wind and charging kinds it supports.
    "airspace_bruteforce.py": {
        "skyroute.model.charging",
        "skyroute.model.evaluate",
        "skyroute.model.network",
        "skyroute.model.wind",
    },
}


def skyroute_imports(path: Path) -> set[str]:
    """Modules of skyroute a file imports (``import``, ``from ... import``, and any string
    naming skyroute handed to ``importlib.import_module`` or ``__import__``)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.split(".")[0] == "skyroute")
        elif isinstance(node, ast.ImportFrom) and node.module:
            if node.module.split(".")[0] == "skyroute":
                found.add(node.module)
        elif (isinstance(node, ast.Constant) and isinstance(node.value, str)
              and node.value.split(".")[0] == "skyroute" and not any(
                  c.isspace() for c in node.value)):
            found.add(node.value)
    return found


def imported_test_modules(path: Path) -> set[str]:
    """Test modules (``test_*``, ``conftest``) a file imports: they import skyroute."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                 else [node.module] if isinstance(node, ast.ImportFrom) and node.module else [])
        found.update(n for n in names if n.split(".")[0].startswith(("test_", "conftest")))
    return found


@pytest.mark.parametrize("path", CHECKED, ids=lambda p: p.name)
def test_imports_only_the_allow_list(path: Path) -> None:
    extra = skyroute_imports(path) - ALLOWED.get(path.name, set())
    assert not extra, f"{path.name} imports {sorted(extra)} from skyroute"
    assert not imported_test_modules(path), path.name


def test_the_check_sees_every_kind_of_import(tmp_path: Path) -> None:
    sample = tmp_path / "sample.py"
    sample.write_text("import skyroute.model.pricing\nfrom skyroute.model import wind\n"
                      "import importlib\nm = importlib.import_module('skyroute.model.pads')\n"
                      "import numpy\nfrom test_oracle_crosscheck import Instance\n")
    assert skyroute_imports(sample) == {"skyroute.model.pricing", "skyroute.model",
                                        "skyroute.model.pads"}
    assert imported_test_modules(sample) == {"test_oracle_crosscheck"}


def test_the_oracle_is_checked() -> None:
    names = {p.name for p in CHECKED}
    assert {"bruteforce.py", "physics.py", "network.py", "wind.py", "charging.py",
            "pads.py", "drones.py", "world.py", "plan_check.py"} <= names
