"""The main job's extra runs per regime: the seed's k claim and the wind claim on flight logs.

Two of the seed's claims need runs of their own beside each regime's main run:

- **k.** The seed kept the 100 shortest paths because fewer left some compositions
  unsuccessful (paraphrased from "Experiments and Results", *Average Delivery Time*). The
  ``exhaustive`` planner is run alone at each value of ``k_check`` twice: pruned (Yen over the
  segments one battery can fly, this project's default) and literal (Yen over every segment,
  a path that cannot be flown counting as an unsuccessful composition).
- **Wind with measured energies.** With a Liu-type model the wind claim cannot hold (see
  :func:`liu_wind_power`), so it is measured again with an energy table built from the
  five CMU flight logs (:data:`CMU_TABLE`), flown by the M100 those logs come from.

Every run goes through the experiment's own simulation (passed in as ``simulate``) with
``k_check_requests`` requests, the regime's settings otherwise.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib.resources import files
from typing import Any

import numpy as np

from skyroute.model.drones import DroneSpec
from skyroute.model.pricing import price_segments
from skyroute.simulation.claims import WindSample, wind_sample

ExperimentConfig = Any
"""An :class:`~skyroute.simulation.experiment.ExperimentConfig` (not imported: the experiment
module imports this one)."""

ExperimentResult = Any
"""An :class:`~skyroute.simulation.experiment.ExperimentResult` (likewise)."""

CMU_TABLE = "cmu-m100-cruise.csv"
"""Package data file: the energy table built from the five packaged CMU M100 flights with
``skyroute energy table --from-logs data/flights/cmu_m100 --out cmu-m100-cruise.csv
--payloads 0,0.5 --relative-winds -90,0,90,180 --winds 2,5 --speeds 4,10 --min-samples 3
--name cmu-m100-cruise`` (every cell holds at least 3 level-cruise samples)."""

WIND_CHECK_DRONE = "m100"
"""Drone of the wind check: the airframe the CMU logs were flown with."""

WIND_CHECK_SPEED_MPS = 10.0
"""Ground speed of the wind check [m/s] (on the table's speed axis, the M100's own)."""

WIND_CHECK_WIND_MPS = 4.0
"""Wind speed of the wind check [m/s] (inside the table's wind axis, 2-5 m/s)."""

WIND_CHECK_PLANNERS = ("los", "dijkstra", "energy_bellman_ford", "optimal")
"""Planners of the wind check: their routes differ, so the plans spread over the wind bins."""


def cmu_table_path() -> str:
    """Path of the packaged CMU energy table (:data:`CMU_TABLE`)."""
    return str(files("skyroute") / "data" / CMU_TABLE)


@dataclass(frozen=True, slots=True)
class KOutcome:
    """The ``exhaustive`` planner at one k, pruned or literal.

    Attributes
    ----------
    k
        Paths examined.
    literal
        True: Yen over every segment; False: over the segments one battery flies.
    requests
        Requests planned.
    delivered
        Requests delivered.
    mean_h
        Mean delivery time over the delivered requests [h].
    """

    k: int
    literal: bool
    requests: int
    delivered: int
    mean_h: float


@dataclass(frozen=True, slots=True)
class WindCheck:
    """The wind claim measured with another energy model.

    Attributes
    ----------
    model
        Name of the energy model.
    drone
        Drone flown.
    speed_mps, wind_mps
        Ground speed and wind speed [m/s].
    requests
        Requests planned per planner.
    sample
        The delivered plans' wind and energy per km.
    """

    model: str
    drone: str
    speed_mps: float
    wind_mps: float
    requests: int
    sample: WindSample


def _sub(config: ExperimentConfig, **changes: object) -> ExperimentConfig:
    return dataclasses.replace(
        config,
        requests=min(config.k_check_requests, config.requests),
        sensitivity_scales=(),
        recharging=False,
        k_check=(),
        wind_check_model=None,
        **changes,
    )


def run_checks(
    result: ExperimentResult,
    simulate: Callable[[ExperimentConfig], ExperimentResult],
    log: Callable[[str], None] | None = None,
) -> None:
    """Fill ``result.k_check`` and ``result.wind_check`` from the runs its settings ask for."""
    config = result.config
    for k in config.k_check:
        for literal in (False, True):
            sub = _sub(config, planners=("exhaustive",), exhaustive_k=k, exhaustive_literal=literal)
            plans = simulate(sub).plans["exhaustive"]
            ok = [p.delivery_time_s / 3600.0 for p in plans if p.delivered]
            result.k_check.append(
                KOutcome(k, literal, len(plans), len(ok), float(np.mean(ok)) if ok else math.nan)
            )
            if log is not None:
                kind = "literal" if literal else "pruned"
                log(f"k check x{config.distance_scale:g}: k={k} {kind}, {len(ok)}/{len(plans)}")
    if config.wind_check_model is not None:
        sub = _sub(
            config,
            drone=WIND_CHECK_DRONE,
            speed_mps=WIND_CHECK_SPEED_MPS,
            wind_speed_mps=WIND_CHECK_WIND_MPS,
            energy_model=config.wind_check_model,
            payloads_kg=None,
            planners=tuple(p for p in WIND_CHECK_PLANNERS if p in config.planners)
            or config.planners,
        )
        run = simulate(sub)
        result.wind_check = WindCheck(
            run.drone.energy_model.name,
            WIND_CHECK_DRONE,
            WIND_CHECK_SPEED_MPS,
            WIND_CHECK_WIND_MPS,
            sub.requests,
            wind_sample(run.plans, run.drone.capacity_j),
        )


def liu_wind_power(
    drone: DroneSpec, wind_mps: float, payload_kg: float, angles_deg: tuple[float, ...]
) -> list[float]:
    """Energy per km of a level segment at each relative wind, by the drone's own model [J/km].

    The relative wind is taken as the seed's ``alpha = theta - beta`` (0 tailwind, 180
    headwind); the segment heads east and the wind is turned to give each angle. At a
    commanded ground speed the airspeed of the wind triangle grows from tailwind to headwind,
    and so, for a Liu-type model in cruise, does the power: this curve is what decides the
    wind claim with that model.
    """
    out = []
    for alpha in angles_deg:
        # heading east (math angle 0); the wind blows TOWARDS alpha, i.e. FROM alpha + 180
        # in math degrees, which is compass 90 - (alpha + 180).
        from_compass = (90.0 - (alpha + 180.0)) % 360.0
        price = price_segments(
            drone,
            np.array([1000.0]),
            np.array([0.0]),
            np.array([0.0]),
            payload_kg,
            wind_mps,
            from_compass,
        )
        out.append(float(price.energy_j[0]) if bool(price.feasible[0]) else math.nan)
    return out
