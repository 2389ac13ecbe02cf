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
        return grid_time(k, self.dt_s, self.fine_dt_s is not None, self.fine_dt_s or 0.0,
                         self.k_fine_start, self.n_fine)

    def step(self, k: int) -> float:
        """Size of step k (from time(k) to time(k+1))."""
        return grid_step(k, self.dt_s, self.fine_dt_s is not None, self.fine_dt_s or 0.0,
                         self.k_fine_start, self.n_fine)

    def as_vector(self) -> tuple:
        """(dt, has_fine, fine_dt, k_fine_start, n_fine) as floats, for the compiled kernel."""
        return (self.dt_s, 1.0 if self.fine_dt_s is not None else 0.0, self.fine_dt_s or 0.0,
                float(self.k_fine_start), float(self.n_fine))

    def first_step_at_or_after(self, t_s: float) -> int:
        """Smallest k with time(k) >= t_s (to within 1e-9 s, so 185.0 lands on 185)."""
        k = max(0, int(t_s / self.dt_s) - 2)
        while self.time(k) < t_s - 1e-9:
            k += 1
        # the fine window can put an earlier k on t_s; walk back while still >= t_s
        while k > 0 and self.time(k - 1) >= t_s - 1e-9:
            k -= 1
        return k


# The grid as plain functions of plain numbers: StepGrid and the compiled kernel share them.
def grid_time(k, dt_s, has_fine, fine_dt_s, k_fine_start, n_fine):
    """Sim time after k steps."""
    if not has_fine or k <= k_fine_start:
        return k * dt_s
    t0 = k_fine_start * dt_s
    if k <= k_fine_start + n_fine:
        return t0 + (k - k_fine_start) * fine_dt_s
    return t0 + n_fine * fine_dt_s + (k - k_fine_start - n_fine) * dt_s


def grid_step(k, dt_s, has_fine, fine_dt_s, k_fine_start, n_fine):
    """Size of step k (from time(k) to time(k+1))."""
    if has_fine and k_fine_start <= k < k_fine_start + n_fine:
        return fine_dt_s
    return dt_s
