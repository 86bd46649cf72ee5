"""The oracle's own charging curves (SPEC section 3, docs/model.md "Stops, pads and waiting").

* linear: ``t = (S_to - S_from) * T_full``, full at SoC 1;
* exponential (CC-CV-like): ``t = -tau ln((1 - S_to) / (1 - S_from))``, the target capped at
  ``full_soc`` (< 1, the curve never reaches 1).

A target at or below the current SoC costs nothing (the drone does not discharge on a pad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class Charging:
    """One charging curve.

    Attributes
    ----------
    kind
        ``"linear"`` or ``"exponential"``.
    full_charge_s
        Linear: time from empty to full [s].
    tau_s
        Exponential: time constant [s].
    full_soc
        The SoC "charge to full" reaches (1 for linear charging).
    """

    kind: Literal["linear", "exponential"]
    full_charge_s: float = math.nan
    tau_s: float = math.nan
    full_soc: float = 1.0

    @classmethod
    def linear(cls, full_charge_s: float) -> Charging:
        """Linear charging, empty to full in ``full_charge_s`` [s]."""
        return cls("linear", full_charge_s=float(full_charge_s))

    @classmethod
    def exponential(cls, tau_s: float, full_soc: float = 0.98) -> Charging:
        """Exponential charging with time constant ``tau_s`` [s], full at ``full_soc``."""
        return cls("exponential", tau_s=float(tau_s), full_soc=float(full_soc))

    def time_s(self, soc_from: float, soc_to: float) -> float:
        """Seconds on a pad to go from ``soc_from`` to ``soc_to`` (0 if not above it)."""
        soc_to = min(soc_to, self.full_soc)
        if soc_to <= soc_from:
            return 0.0
        if self.kind == "linear":
            return (soc_to - soc_from) * self.full_charge_s
        return -self.tau_s * math.log((1.0 - soc_to) / (1.0 - soc_from))

    def seconds_per_soc_bound(self) -> float:
        """A rate r with ``time_s(a, b) >= r (b - a)`` for every ``a <= b`` [s].

        Linear: ``T_full``. Exponential: ``tau``, since ``-tau ln((1-b)/(1-a))`` is
        ``tau`` times the integral of ``1/(1-s)`` from a to b, and ``1/(1-s) >= 1``.
        """
        return self.full_charge_s if self.kind == "linear" else self.tau_s
