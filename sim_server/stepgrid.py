"""The integration-step grid: sim time of step k from integers, never accumulated.

A fixed grid has t_k = k dt. The report's grid (docs/model/reentry.md 10) is 5 s with a window of
1-s steps (185-206 s for Case III-type runs); `StepGrid` expresses both.
"""
from __future__ import annotations

from dataclasses import dataclass

from sim_server.scenario.model import Integration


@dataclass(frozen=True)
class StepGrid:
    dt_s: float
    fine_dt_s: float | None = None
    k_fine_start: int = 0        # index of the step that starts the fine window
    n_fine: int = 0              # fine steps in the window

    @classmethod
    def from_integration(cls, integ: Integration) -> "StepGrid":
        if integ.fine_dt_s is None:
            return cls(integ.dt_s)
        k0 = round(integ.fine_from_s / integ.dt_s)
        if abs(k0 * integ.dt_s - integ.fine_from_s) > 1e-9 * max(1.0, integ.fine_from_s):
            raise ValueError("integration.fine_from must be a whole number of steps dt")
        n = round((integ.fine_to_s - integ.fine_from_s) / integ.fine_dt_s)
        return cls(integ.dt_s, integ.fine_dt_s, k0, n)

    def time(self, k: int) -> float:
        """Sim time after k steps."""
        if self.fine_dt_s is None or k <= self.k_fine_start:
            return k * self.dt_s
        t0 = self.k_fine_start * self.dt_s
        if k <= self.k_fine_start + self.n_fine:
            return t0 + (k - self.k_fine_start) * self.fine_dt_s
        return t0 + self.n_fine * self.fine_dt_s + (k - self.k_fine_start - self.n_fine) * self.dt_s

    def step(self, k: int) -> float:
        """Size of step k (from time(k) to time(k+1))."""
        if self.fine_dt_s is not None and self.k_fine_start <= k < self.k_fine_start + self.n_fine:
            return self.fine_dt_s
        return self.dt_s

    def first_step_at_or_after(self, t_s: float) -> int:
        """Smallest k with time(k) >= t_s (to within 1e-9 s, so 185.0 lands on 185)."""
        k = max(0, int(t_s / self.dt_s) - 2)
        while self.time(k) < t_s - 1e-9:
            k += 1
        # the fine window can put an earlier k on t_s; walk back while still >= t_s
        while k > 0 and self.time(k - 1) >= t_s - 1e-9:
            k -= 1
        return k
