"""The seed's experiment: a fleet of requests planned by every planner, tabulated.

:func:`run_experiment` simulates the request stream for each planner (see
:mod:`skyroute.simulation.simulator`); :func:`skyroute.simulation.outputs.write_outputs` writes
``results.csv``, the figures and ``report.md``. The presets are described in
``docs/model.md`` ("The experiment's presets").
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.sparse.csgraph import dijkstra

from skyroute.errors import ValidationError
from skyroute.io.geojson import load_network
from skyroute.model.bounds import MAX_REQUESTS, check_seed
from skyroute.model.charging import LinearCharging
from skyroute.model.drones import DroneSpec, load_drone
from skyroute.model.levels import DEFAULT_LEVEL_SPACING_M, levelled
from skyroute.model.network import Network
from skyroute.model.plan import Plan
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind
from skyroute.planners import planner_names, warm_up
from skyroute.simulation.checks import KOutcome, WindCheck, cmu_table_path, run_checks
from skyroute.simulation.conflicts import DEFAULT_HEADWAY_S
from skyroute.simulation.jobs import JobProgress, run_simulations
from skyroute.simulation.regime import recharging_scale
from skyroute.simulation.run_inputs import run_inputs, simulation_of
from skyroute.simulation.sensitivity import ScaleOutcome, scale_outcome

CSV_COLUMNS = (
    "request",
    "source",
    "destination",
    "release_s",
    "payload_kg",
    "wind_speed_mps",
    "wind_from_deg",
    "planner",
    "status",
    "reason",
    "delivery_time_s",
    "energy_j",
    "energy_pct_battery",
    "stops",
    "wait_s",
    "charge_s",
    "flown_m",
    "flown_through",
    "flight_s",
    "mean_relative_wind_deg",
    "mean_abs_relative_wind_deg",
    "dijkstra_intermediate_nodes",
    "compute_ms",
    "proven_optimal",
)

PAPER_DISTANCE_BAND_KM = 30.0
"""Upper edge of the seed's figure (b) distance bands [km]: the ``paper`` preset scales the
network until its farthest station pair is about this far apart."""

SENSITIVITY_SCALES = (10.0, 15.0, 20.0, 30.0, 50.0)
"""Distance scales of the main job's scale-sensitivity table."""

K_CHECK_VALUES = (1, 10, 100)
"""Values of k at which the ``paper`` preset checks the seed's k claim."""


def paper_distance_scale(network: Network, band_km: float = PAPER_DISTANCE_BAND_KM) -> float:
    """The ``paper`` preset's criterion: the largest whole scale keeping every station pair
    within ``band_km`` as the crow flies.

    The seed flew a miniature model scaled by 50 and binned its results in 0-15 and 15-30 km
    of flown distance; on real coordinates the same spread of distances needs a smaller
    factor. The embedded Sydney CBD network (farthest pair 2.88 km) gives 10.

    Parameters
    ----------
    network
        Network at its file's scale (``distance_scale`` is ignored).
    band_km
        Largest station-to-station distance wanted after scaling [km].
    """
    if network.n_stations < 2:
        raise ValidationError("network: fewer than two stations, no distance to scale")
    dx = network.x[:, None] - network.x[None, :]
    dy = network.y[:, None] - network.y[None, :]
    farthest_km = float(np.sqrt(dx * dx + dy * dy).max()) / 1000.0
    if farthest_km <= 0:
        raise ValidationError("network: every station at one position, no distance to scale")
    return float(max(1, math.floor(band_km / farthest_km)))


@dataclass(frozen=True, slots=True)
class ExperimentConfig:
    """Settings of one experiment (the defaults are the ``paper`` preset without its
    scale-sensitivity runs; :func:`preset_config` gives the presets whole).

    Attributes
    ----------
    network
        Network file or embedded name (None: ``sydney-cbd``).
    distance_scale
        Factor on every segment length. The ``paper`` preset's 10 makes the embedded
        network's station-to-station distances span the seed's 0-30 km figure bands (see
        :func:`paper_distance_scale`); ``paper-x50`` keeps the seed's literal factor 50.
    drone
        Catalogue drone.
    speed_mps
        Commanded ground speed [m/s] (the seed's 0.3 m/s at model scale x 50).
    full_charge_s
        Time to charge from empty to full [s].
    reserve_pct
        State of charge that must remain on arrival at every node [% of the battery]; 0 is
        the seed's failure rule (a composition fails when the battery runs out before the
        next node).
        ``None``: the catalogue drone's own reserve.
    pads_per_station
        Replace every station's pad count by this number (stations without pads keep none);
        ``None``: the network file's pads.
    requests
        Number of requests.
    seed
        Seed of the request stream and the background traffic.
    planners
        Planner names.
    wind_speed_mps, wind_from_deg
        Global wind. The presets' 0 deg (from the north): the seed finds energy least with
        or against the wind and on segments running north or south, so its wind blows
        along the north-south axis.
    wind_sweep
        Give each request one of the eight compass winds at ``wind_speed_mps`` instead.
    background_utilisation
        Target pad utilisation of other operators' traffic.
    requests_per_day
        Mean requests released per working day (08:00-18:00).
    energy_model
        Energy model JSON to fly with instead of the drone's own.
    exhaustive_k
        Paths examined by the ``exhaustive`` planner.
    exhaustive_literal
        The ``exhaustive`` planner's literal top-k (Yen over every segment).
    recharging, recharging_scale
        Also run the recharging regime at this scale (``None``: by the criterion of
        :func:`~skyroute.simulation.regime.recharging_scale`).
    k_check, k_check_requests, wind_check_model
        The k values, requests, and energy table of :mod:`skyroute.simulation.checks`.
    sensitivity_scales
        Distance scales at which the same settings are run again, with
        ``sensitivity_requests`` requests, for the report's scale-sensitivity table
        (empty: none).
    sensitivity_requests
        Requests per scale of the sensitivity runs (at most ``requests``).
    preset
        Name of the preset these settings started from (for the report).
    payloads_kg
        Payload levels the requests draw from, uniformly (None: the drone's own levels) [kg].
    conflict_headway_s
        Headway below which two drones on one segment count as an in-air conflict in the
        report [s] (:mod:`skyroute.simulation.conflicts`), and the headway deconfliction keeps.
    deconflict
        Keep every fleet's booked flights apart in the air (:mod:`skyroute.model.airspace`),
        and run the same requests without for the report's deconfliction table.
    levels, level_spacing_m
        Flight levels: heading sectors (None: none) and their spacing [m] (docs/model.md).
    """

    network: str | None = None
    distance_scale: float = 10.0
    drone: str = "m200v2"
    speed_mps: float = 15.0
    full_charge_s: float = 2400.0
    reserve_pct: float | None = 0.0
    pads_per_station: int | None = None
    requests: int = 2000
    seed: int = 0
    planners: tuple[str, ...] = field(default_factory=lambda: tuple(planner_names()))
    wind_speed_mps: float = 6.0
    wind_from_deg: float = 0.0
    wind_sweep: bool = False
    background_utilisation: float = 0.2
    requests_per_day: float = 200.0
    energy_model: str | None = None
    exhaustive_k: int = 100
    exhaustive_literal: bool = False
    recharging: bool = False
    recharging_scale: float | None = None
    k_check: tuple[int, ...] = ()
    k_check_requests: int = 200
    wind_check_model: str | None = None
    sensitivity_scales: tuple[float, ...] = ()
    sensitivity_requests: int = 400
    preset: str = "paper"
    payloads_kg: tuple[float, ...] | None = None
    conflict_headway_s: float = DEFAULT_HEADWAY_S
    deconflict: bool = False
    levels: int | None = None
    level_spacing_m: float = DEFAULT_LEVEL_SPACING_M

    def __post_init__(self) -> None:
        if not 1 <= self.requests <= MAX_REQUESTS:
            raise ValidationError(f"requests: got {self.requests}, expected 1 to {MAX_REQUESTS}")
        check_seed("seed", self.seed)
        if self.recharging_scale is not None and not (
            math.isfinite(self.recharging_scale) and self.recharging_scale > 0
        ):
            raise ValidationError(
                f"recharging_scale: got {self.recharging_scale!r}, expected a finite number > 0"
            )
        if any(k < 1 for k in self.k_check) or self.k_check_requests < 1:
            raise ValidationError(
                f"k_check: got {self.k_check!r} with {self.k_check_requests} requests, "
                "expected integers >= 1 and at least 1 request"
            )
        for name in (
            "distance_scale",
            "speed_mps",
            "full_charge_s",
            "requests_per_day",
            "conflict_headway_s",
        ):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0:
                raise ValidationError(f"{name}: got {value!r}, expected a finite number > 0")
        if self.reserve_pct is not None and not (
            math.isfinite(self.reserve_pct) and 0.0 <= self.reserve_pct < 100.0
        ):
            raise ValidationError(
                f"reserve_pct: got {self.reserve_pct!r}, expected a percentage in [0, 100)"
            )
        if self.pads_per_station is not None and self.pads_per_station < 1:
            raise ValidationError(
                f"pads_per_station: got {self.pads_per_station!r}, expected at least 1"
            )
        for scale in self.sensitivity_scales:
            if not math.isfinite(scale) or scale <= 0:
                raise ValidationError(
                    f"sensitivity_scales: got {scale!r}, expected finite numbers > 0"
                )
        if self.sensitivity_requests < 1:
            raise ValidationError(
                f"sensitivity_requests: got {self.sensitivity_requests}, expected at least 1"
            )
        if not self.planners:
            raise ValidationError("planners: got none, expected at least one name")
        valid = planner_names()
        for name in self.planners:
            if name not in valid:
                raise ValidationError(
                    f"planners: unknown name {name!r}; valid names: {', '.join(valid)}"
                )
        ConstantWind(self.wind_speed_mps, self.wind_from_deg)  # validates the wind
        if self.payloads_kg is not None and not self.payloads_kg:
            raise ValidationError("payloads_kg: got an empty list, expected at least one level")
        if not 0.0 <= self.background_utilisation < 1.0:
            raise ValidationError(
                f"background_utilisation: got {self.background_utilisation!r}, expected [0, 1)"
            )

    def drone_spec(self) -> DroneSpec:
        """The drone flown, with the settings' speed, charging and reserve."""
        drone = load_drone(self.drone, self.energy_model).with_speed("ground", self.speed_mps)
        drone = dataclasses.replace(drone, charging=LinearCharging(self.full_charge_s))
        if self.reserve_pct is not None:
            drone = dataclasses.replace(drone, reserve_fraction=self.reserve_pct / 100.0)
        if self.payloads_kg is not None:
            drone = dataclasses.replace(drone, payload_levels_kg=tuple(self.payloads_kg))
        return drone

    def flown_network(self) -> Network:
        """The network flown: loaded, scaled, with the pad override and the levels applied."""
        network = load_network(self.network).scaled(self.distance_scale)
        if self.pads_per_station is not None:
            pads = np.where(network.pads > 0, self.pads_per_station, 0).astype(np.int64)
            network = dataclasses.replace(network, pads=pads)
        return levelled(network, self.levels, self.level_spacing_m)

    def as_dict(self) -> dict[str, Any]:
        """Settings as plain values (for the report)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


def preset_names() -> list[str]:
    """Names of the experiment presets."""
    return ["paper", "paper-x50", "deconflict"]


def preset_config(name: str) -> ExperimentConfig:
    """The settings of a named preset.

    ``paper``
        Two regimes, 2000 requests each: x10 (one battery covers almost every trip) and the
        recharging regime (:func:`~skyroute.simulation.regime.recharging_scale`); reserve 0,
        wind 6 m/s from the north, every planner; per regime the k check at
        :data:`K_CHECK_VALUES` and the wind check with the CMU flight-log table
        (:mod:`skyroute.simulation.checks`); sensitivity runs at :data:`SENSITIVITY_SCALES`.
    ``paper-x50``
        The seed's scale factor 50 read literally on the real coordinates, and nothing else
        changed (reserve 0 like ``paper``; a reserve is its own option), one regime, no
        sensitivity runs.
    ``deconflict``
        The ``paper`` settings with every fleet deconflicted in the air at the 5 s headway
        (ours, beyond the seed), compared with the same requests without; one regime (x10),
        no checks, no sensitivity runs.

    Raises
    ------
    ValidationError
        For an unknown name (the message lists the valid ones).
    """
    if name == "paper":
        return ExperimentConfig(
            sensitivity_scales=SENSITIVITY_SCALES,
            recharging=True,
            k_check=K_CHECK_VALUES,
            wind_check_model=cmu_table_path(),
        )
    if name == "deconflict":
        return ExperimentConfig(deconflict=True, preset="deconflict")
    if name == "paper-x50":
        return ExperimentConfig(distance_scale=50.0, preset="paper-x50")
    raise ValidationError(f"preset: got {name!r}, expected one of {', '.join(preset_names())}")


@dataclass
class ExperimentResult:
    """What an experiment produced.

    Attributes
    ----------
    config
        The settings.
    network
        The (scaled) network flown.
    drone
        The drone flown.
    requests
        The request stream, in release order.
    winds
        Wind of each request (by id).
    plans
        Planner name -> plans in release order.
    intermediate_nodes
        Request id -> intermediate nodes on the shortest path by length.
    wall_s
        Wall time of the planning [s] (of the main run and the sensitivity runs together:
        their planners run as tasks side by side).
    sensitivity
        The runs at the configured sensitivity scales.
    undeconflicted
        With ``deconflict``: the same requests planned without deconfliction.
    recharging, k_check, wind_check
        The recharging regime's run, and this regime's k and wind checks (if run).
    """

    config: ExperimentConfig
    network: Network
    drone: DroneSpec
    requests: list[Request]
    winds: dict[str, ConstantWind]
    plans: dict[str, list[Plan]]
    intermediate_nodes: dict[str, int]
    wall_s: float
    sensitivity: list[ScaleOutcome] = field(default_factory=list)
    undeconflicted: dict[str, list[Plan]] | None = None
    recharging: ExperimentResult | None = None
    k_check: list[KOutcome] = field(default_factory=list)
    wind_check: WindCheck | None = None

    def rows(self) -> list[dict[str, Any]]:
        """One row per request and planner (the columns of ``results.csv``)."""
        out = []
        cap = self.drone.capacity_j
        for name, plans in self.plans.items():
            for plan in plans:
                req = plan.request
                wind = self.winds[req.id]
                ok = plan.delivered
                out.append(
                    {
                        "request": req.id,
                        "source": req.source,
                        "destination": req.destination,
                        "release_s": req.release_s,
                        "payload_kg": req.payload_kg,
                        "wind_speed_mps": wind.speed_mps,
                        "wind_from_deg": wind.from_deg,
                        "planner": name,
                        "status": plan.status,
                        "reason": plan.reason,
                        "delivery_time_s": plan.delivery_time_s if ok else math.nan,
                        "energy_j": plan.energy_j if ok else math.nan,
                        "energy_pct_battery": 100.0 * plan.energy_j / cap if ok else math.nan,
                        "stops": plan.n_stops if ok else math.nan,
                        "wait_s": plan.wait_s if ok else math.nan,
                        "charge_s": plan.charge_s if ok else math.nan,
                        "flown_m": plan.flown_m if ok else math.nan,
                        "flown_through": plan.flown_through if ok else math.nan,
                        "flight_s": plan.flight_s if ok else math.nan,
                        "mean_relative_wind_deg": plan.mean_relative_wind_deg if ok else math.nan,
                        "mean_abs_relative_wind_deg": (
                            plan.mean_abs_relative_wind_deg if ok else math.nan
                        ),
                        "dijkstra_intermediate_nodes": self.intermediate_nodes[req.id],
                        "compute_ms": plan.compute_ms,
                        "proven_optimal": _flag(plan.proven_optimal),
                    }
                )
        return out


def intermediate_nodes(network: Network, requests: Sequence[Request]) -> dict[str, int]:
    """Intermediate stations on each request's shortest path by length (-1: no path)."""
    sources = sorted({network.index(r.source) for r in requests})
    _, pred = dijkstra(
        network.matrix(network.length_m), directed=True, indices=sources, return_predecessors=True
    )
    row = {s: i for i, s in enumerate(sources)}
    out = {}
    for r in requests:
        p = pred[row[network.index(r.source)]]
        v, hops = network.index(r.destination), 0
        while p[v] >= 0:
            v, hops = int(p[v]), hops + 1
        out[r.id] = hops - 1 if v == network.index(r.source) else -1
    return out


def run_experiment(
    config: ExperimentConfig,
    progress: JobProgress | None = None,
    log: Callable[[str], None] | None = None,
    workers: int = 1,
) -> ExperimentResult:
    """Simulate every planner over the configured request stream, and the sensitivity runs.

    Parameters
    ----------
    config
        The settings.
    progress
        Called as ``progress(done, total, stage)`` as requests are planned, over the main run
        and the sensitivity runs together (``stage`` names the runs and planners at work).
    log
        Called with one line of text when a planner has finished a run and when a
        sensitivity scale has finished (for progress shown without a terminal).
    workers
        Processes to plan on: the planners of the main run and of the sensitivity runs are
        independent tasks (:mod:`skyroute.simulation.jobs`); the results do not depend on
        this number.
    """
    n = min(config.sensitivity_requests, config.requests)
    configs = [config]
    if config.recharging:  # the second regime, where trips need recharging
        drone = config.drone_spec()
        wind = ConstantWind(config.wind_speed_mps, config.wind_from_deg)
        scale = config.recharging_scale or recharging_scale(
            load_network(config.network), drone, wind, drone.payload_levels_kg or (0.0,)
        )
        configs.append(
            dataclasses.replace(
                config, distance_scale=scale, recharging=False, sensitivity_scales=()
            )
        )
    regimes = len(configs)
    configs += [
        dataclasses.replace(
            config, distance_scale=scale, requests=n, sensitivity_scales=(), recharging=False
        )
        for scale in config.sensitivity_scales
    ]
    inputs = [run_inputs(c) for c in configs]
    sims = [
        simulation_of(c, x, k >= regimes)
        for k, (c, x) in enumerate(zip(configs, inputs, strict=True))
    ]
    if config.deconflict:  # the same requests without deconfliction, for the comparison
        sims.append(dataclasses.replace(sims[0], label=f"{sims[0].label} free", headway_s=None))
    warm_up()  # compile or load the kernels now, so no planner's first request pays for it
    t0 = time.perf_counter()
    plans = run_simulations(sims, workers, progress, log)
    free = plans.pop() if config.deconflict else None
    wall = time.perf_counter() - t0
    results = [
        ExperimentResult(
            c, network, drone, requests, winds, p, intermediate_nodes(network, requests), wall
        )
        for c, (network, drone, requests, winds, _), p in zip(configs, inputs, plans, strict=True)
    ]
    main = results[0]
    main.undeconflicted = free
    if config.recharging:
        main.recharging = results[1]
    for scale, run in zip(config.sensitivity_scales, results[regimes:], strict=True):
        main.sensitivity.append(
            scale_outcome(scale, run.plans, run.intermediate_nodes, run.drone.capacity_j)
        )
    for regime in (main, main.recharging):
        if regime is not None:
            run_checks(regime, lambda c: _run_one(c, workers), log)
    return main


def _run_one(config: ExperimentConfig, workers: int) -> ExperimentResult:
    """One run of ``config`` (its planners spread over ``workers``), for the checks."""
    inputs = run_inputs(config)
    t0 = time.perf_counter()
    (plans,) = run_simulations([simulation_of(config, inputs, False)], workers)
    network, drone, requests, winds, _ = inputs
    return ExperimentResult(
        config,
        network,
        drone,
        requests,
        winds,
        plans,
        intermediate_nodes(network, requests),
        time.perf_counter() - t0,
    )


def results_csv(result: ExperimentResult) -> str:
    """``results.csv`` as text (NaN written as an empty field)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(CSV_COLUMNS), lineterminator="\n")
    writer.writeheader()
    for row in result.rows():
        writer.writerow({k: _cell(v) for k, v in row.items()})
    return buf.getvalue()


def _flag(value: bool | None) -> int | float:
    """A yes/no/unknown flag as a CSV cell: 1, 0, or NaN (written empty)."""
    return math.nan if value is None else int(value)


def _cell(value: Any) -> Any:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6f}".rstrip("0").rstrip(".")
    return value
