"""The oracle's drones, read from its own data file ``drones.toml`` (sources in the file).

Derivations (SPEC section 3): with a hover endurance ``T_h`` the hover power empty is
``P_h = E_battery / T_h`` and ``c_h = P_h / (M g)^1.5``; ``c4``, ``c5`` of a frame other than
the M100 are the M100's times the square of the frame-diagonal ratio. One take-off and one
landing each cost ``stop_hover_s`` seconds of hover at the empty mass.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from oracle.charging import Charging

DATA_FILE = Path(__file__).with_name("drones.toml")
WH_J = 3600.0
"""Joules per watt-hour."""


@cache
def _table() -> dict[str, Any]:
    with DATA_FILE.open("rb") as fh:
        return tomllib.load(fh)


def gravity() -> float:
    """Gravitational acceleration of the model [m/s^2]."""
    return float(_table()["constants"]["gravity_mps2"])


@dataclass(frozen=True)
class Drone:
    """A drone as the oracle models it (fields as in ``drones.toml``; SI units)."""

    name: str
    empty_mass_kg: float
    max_payload_kg: float
    battery_wh: float
    reserve_fraction: float
    speed_policy: str
    cruise_speed_mps: float
    c_h: float
    c4: float
    c5: float
    climb_efficiency: float
    stop_hover_s: float
    charging: Charging
    max_airspeed_mps: float | None = None

    @property
    def capacity_j(self) -> float:
        """Nominal battery energy [J]."""
        return self.battery_wh * WH_J

    @property
    def usable_j(self) -> float:
        """Energy above the reserve from a full battery [J]."""
        return self.capacity_j * (1.0 - self.reserve_fraction)

    def hover_power_w(self, mass_kg: float) -> float:
        """Liu model at zero airspeed, ``c_h (m g)^1.5`` [W]."""
        return self.c_h * (mass_kg * gravity()) ** 1.5

    @property
    def takeoff_j(self) -> float:
        """One take-off: ``stop_hover_s`` of hover at the empty mass [J]."""
        return self.hover_power_w(self.empty_mass_kg) * self.stop_hover_s

    @property
    def landing_j(self) -> float:
        """One landing, priced like a take-off [J]."""
        return self.takeoff_j

    def but(self, **changes: Any) -> Drone:
        """The same drone with some fields changed (speed policy, charging, ...)."""
        return dataclasses.replace(self, **changes)


def drone_names() -> list[str]:
    """Drones in the data file."""
    return [k for k in _table() if k != "constants"]


def load_drone(name: str) -> Drone:
    """The drone ``name`` of ``drones.toml``."""
    table = _table()
    if name not in table or name == "constants":
        raise KeyError(f"drone {name!r} is not in {DATA_FILE.name} ({drone_names()})")
    row = table[name]
    ref = table["m100"]
    mass = float(row["empty_mass_kg"])
    if "c_h" in row:
        c_h = float(row["c_h"])
    else:
        hover_w = float(row["battery_wh"]) * WH_J / (float(row["hover_min"]) * 60.0)
        c_h = hover_w / (mass * gravity()) ** 1.5
    ratio2 = (float(row["frame_diagonal_m"]) / float(ref["frame_diagonal_m"])) ** 2
    c4 = float(row.get("c4", float(ref["c4"]) * ratio2))
    c5 = float(row.get("c5", float(ref["c5"]) * ratio2))
    return Drone(
        name=name, empty_mass_kg=mass, max_payload_kg=float(row["max_payload_kg"]),
        battery_wh=float(row["battery_wh"]), reserve_fraction=float(row["reserve_fraction"]),
        speed_policy=str(row["speed_policy"]), cruise_speed_mps=float(row["cruise_speed_mps"]),
        c_h=c_h, c4=c4, c5=c5, climb_efficiency=float(row["climb_efficiency"]),
        stop_hover_s=float(row["stop_hover_s"]),
        charging=Charging.linear(float(row["full_charge_s"])),
        max_airspeed_mps=None if math.isnan(float(row.get("max_airspeed_mps", math.nan)))
        else float(row["max_airspeed_mps"]),
    )
