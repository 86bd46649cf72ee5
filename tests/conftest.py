"""Shared fixtures: the embedded network, drones and small hand-made networks."""

from __future__ import annotations

import numpy as np
import pytest
from browser import browser  # noqa: F401  (the headless Chromium fixture)
from needs import unavailable

from skyroute.io.geojson import load_network
from skyroute.model.drones import DroneSpec, get_drone
from skyroute.model.geo import LocalProjection
from skyroute.model.network import Network


def pytest_terminal_summary(
    terminalreporter: pytest.TerminalReporter, config: pytest.Config
) -> None:
    """Name the seed of the shuffled test order at the end of the run, also under ``-q``.

    pytest-randomly prints it only in the header, which ``-q`` hides; a failure that depends
    on the order is replayed with this seed.
    """
    if not config.pluginmanager.hasplugin("randomly"):
        return
    seed = config.getoption("randomly_seed")
    if config.getoption("randomly_reorganize"):
        terminalreporter.write_line(
            f"test order: shuffled by pytest-randomly; replay it with --randomly-seed={seed}"
        )
    else:
        terminalreporter.write_line(f"test order: not shuffled (random seeds: {seed})")


@pytest.fixture(scope="session")
def bluesky_installed() -> None:
    """The BlueSky simulator can be run (else skip; under CI fail: ``tests/needs.py``)."""
    from skyroute.simulation.crosscheck import bluesky_available

    if not bluesky_available():
        unavailable("bluesky-simulator is not installed", "pip install 'skyroute[bluesky]'")


@pytest.fixture(scope="session")
def sydney() -> Network:
    return load_network()


@pytest.fixture(scope="session")
def m100() -> DroneSpec:
    return get_drone("m100")


@pytest.fixture(scope="session")
def m200() -> DroneSpec:
    return get_drone("m200v2")


def points_network(xy: list[tuple[float, float]], range_m: float, pads: int = 1) -> Network:
    """Stations A0, A1, ... at the given local x, y [m], linked within ``range_m``."""
    proj = LocalProjection(151.2, -33.87)
    x = np.array([p[0] for p in xy])
    y = np.array([p[1] for p in xy])
    lon, lat = proj.inverse(x, y)
    n = len(xy)
    return Network.build(
        projection=proj, name="hand", ids=[f"A{i}" for i in range(n)],
        names=[f"A{i}" for i in range(n)], lon=lon, lat=lat, altitude_m=np.zeros(n),
        pads=np.full(n, pads), los_range_m=range_m, clearance_m=5.0,
    )


def line_network(
    spacing_m: float,
    n: int = 4,
    pads: int = 1,
    range_factor: float = 1.5,
    altitudes: list[float] | None = None,
) -> Network:
    """Stations due north of each other, ``spacing_m`` apart (only neighbours connected)."""
    proj = LocalProjection(151.2, -33.87)
    lon, lat = proj.inverse(np.zeros(n), spacing_m * np.arange(n))
    return Network.build(
        projection=proj,
        name="line",
        ids=[f"L{i}" for i in range(n)],
        names=[f"L{i}" for i in range(n)],
        lon=lon,
        lat=lat,
        altitude_m=np.asarray(altitudes or [0.0] * n),
        pads=np.full(n, pads),
        los_range_m=spacing_m * range_factor,
        clearance_m=5.0,
    )
