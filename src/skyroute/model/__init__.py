"""The model: what a skyway network, a drone and a delivery are, and what a plan costs.

Owns the geometry and the network (stations, segments, no-fly zones and their vertical limits
in ``vertical_limits``, synthetic networks, station siting in ``siting``), wind,
energy models (the physics model and the registry of model kinds), segment pricing, charging,
drones, pad calendars, the airspace calendar of booked flights (``airspace``, ``crossings``),
requests, plans and the one evaluator that turns a route and its stop decisions into a
:class:`~skyroute.model.plan.Plan` (SPEC sections 1-5).

May import: :mod:`skyroute.errors` and third-party libraries only. Every other layer builds on
this one; energy-model kinds defined elsewhere (fitted models, tables) register through the
entry-point group ``skyroute.energy_models`` so that the model never imports them.

Public API: :class:`Network`, :class:`DroneSpec` and :func:`get_drone`, :class:`ConstantWind`
and :class:`WindSeries`, :class:`EnergyModel`, :class:`LiuModel` and
:func:`load_energy_model`, :func:`price_segments`, :class:`Request`, :class:`Plan`,
:class:`Context` (the one evaluator itself is
:func:`skyroute.model.evaluate.evaluate`), :class:`PadCalendar` and :class:`MemoryPadCalendar`.
"""

from skyroute.model.drones import DroneSpec, get_drone
from skyroute.model.energy import EnergyModel, LiuModel, load_energy_model
from skyroute.model.evaluate import Context
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar, PadCalendar
from skyroute.model.plan import Plan
from skyroute.model.pricing import price_segments
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, WindSeries

__all__ = [
    "ConstantWind",
    "Context",
    "DroneSpec",
    "EnergyModel",
    "LiuModel",
    "MemoryPadCalendar",
    "Network",
    "PadCalendar",
    "Plan",
    "Request",
    "WindSeries",
    "get_drone",
    "load_energy_model",
    "price_segments",
]
