"""What one run of an experiment plans: its network, drone, requests, winds and background,
drawn from the run's settings, and the same as a task of :mod:`skyroute.simulation.jobs`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from skyroute.model.drones import DroneSpec
from skyroute.model.network import Network
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind
from skyroute.simulation.jobs import Simulation
from skyroute.simulation.simulator import Background
from skyroute.simulation.workload import generate_requests


class RunSettings(Protocol):
    """What a run reads of its settings (:class:`~skyroute.simulation.ExperimentConfig`)."""

    @property
    def seed(self) -> int: ...
    @property
    def requests(self) -> int: ...
    @property
    def requests_per_day(self) -> float: ...
    @property
    def wind_sweep(self) -> bool: ...
    @property
    def wind_speed_mps(self) -> float: ...
    @property
    def wind_from_deg(self) -> float: ...
    @property
    def distance_scale(self) -> float: ...
    @property
    def background_utilisation(self) -> float: ...
    @property
    def planners(self) -> Sequence[str]: ...
    @property
    def exhaustive_k(self) -> int: ...
    @property
    def exhaustive_literal(self) -> bool: ...
    @property
    def conflict_headway_s(self) -> float: ...
    @property
    def deconflict(self) -> bool: ...

    def flown_network(self) -> Network:
        """The network at the run's scale."""
        ...

    def drone_spec(self) -> DroneSpec:
        """The drone flown."""
        ...

SWEEP_DIRECTIONS_DEG = (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)
"""The compass winds of ``wind_sweep`` [deg, blowing from]."""

Inputs = tuple[Network, DroneSpec, list[Request], dict[str, ConstantWind], int]
"""A run's network, drone, request stream, wind per request and background seed."""


def run_inputs(config: RunSettings) -> Inputs:
    """A run's network, drone, request stream, wind per request and background seed."""
    network = config.flown_network()
    drone = config.drone_spec()
    # Independent random streams for the requests, the background traffic and the winds.
    req_seed, bg_seed, wind_seed = (
        int(s.generate_state(1)[0]) for s in np.random.SeedSequence(config.seed).spawn(3)
    )
    requests = generate_requests(
        network, drone, config.requests, req_seed, requests_per_day=config.requests_per_day
    )
    if config.wind_sweep:
        rng = np.random.default_rng(wind_seed)
        sweep = [ConstantWind(config.wind_speed_mps, d) for d in SWEEP_DIRECTIONS_DEG]
        pick = rng.integers(0, len(sweep), size=len(requests))
        winds = {r.id: sweep[int(pick[i])] for i, r in enumerate(requests)}
    else:
        one = ConstantWind(config.wind_speed_mps, config.wind_from_deg)
        winds = dict.fromkeys((r.id for r in requests), one)
    return network, drone, requests, winds, bg_seed


def simulation_of(config: RunSettings, inputs: Inputs, sensitivity: bool) -> Simulation:
    """The run of ``config`` as the jobs module's :class:`Simulation`."""
    network, drone, requests, winds, bg_seed = inputs
    return Simulation(
        f"x{config.distance_scale:g}",
        sensitivity,
        network,
        drone,
        requests,
        winds,
        Background(config.background_utilisation, bg_seed),
        tuple(config.planners),
        {"exhaustive": {"k": config.exhaustive_k, "literal": config.exhaustive_literal}},
        config.conflict_headway_s if config.deconflict else None,
    )
