"""One boost Monte Carlo run: load the boost scenario with the run's `--set` items and fly it
in fast time exactly as `udoftt run boostNN --set ...` does (sim_server/boost/serving.fly_to_end:
the compiled kernel in one batch, or the reference under the python kernel), then reduce it to
its insertion outcome.

The outcome: the osculating a, e, i at cut-off and their errors from the target, the cut-off
time and |V_go| there, the propellant left in the burning stage (its weight at cut-off less its
burn-out weight, sim_server/boost/scenario.burnout_weight_lb), the peak dynamic pressure and the
end reason (orbit, not_reachable: out of fuel, timeout).
"""
from __future__ import annotations

import math


def fly_boost(scenario: str, items: list[str], kernel: str | None = None) -> dict:
    """`kernel`: "python" or "numba" (None: the process's); both give the same bits."""
    from sim_server.boost import scenario as bs
    from sim_server.boost.serving import fly_to_end, served_boost

    _face, sim = served_boost(scenario, overrides=items, kernel_name=kernel)
    scn = sim.scenario
    res = fly_to_end(sim)
    out = {"end_reason": res.status, "end_detail": res.reason,
           "t_cutoff_s": res.t_cutoff, "vgo_cutoff_ft_s": res.vgo_cutoff,
           "max_qbar_psf": res.max_q[0], "a_ft": None, "e": None, "i_deg": None,
           "a_error_ft": None, "e_error": None, "i_error_deg": None,
           "perigee_alt_ft": None, "fuel_left_lb": None, "steps": None}
    if res.status == "orbit":
        from sim_server.boost.orbital import A_E

        a, e, i = res.elements[:3]
        rec = res.cutoff_record
        out.update(a_ft=a, e=e, i_deg=math.degrees(i), a_error_ft=a - scn.a_ft,
                   e_error=e - scn.e, i_error_deg=math.degrees(i) - scn.inc_deg,
                   perigee_alt_ft=a * (1.0 - e) - A_E,
                   fuel_left_lb=rec["weight_lb"] - bs.burnout_weight_lb(scn.vehicle,
                                                                        rec["stage"] - 1))
    elif res.status == "not_reachable":
        out["fuel_left_lb"] = 0.0
    if not math.isfinite(out["t_cutoff_s"]):
        out["t_cutoff_s"] = None
    if not (isinstance(out["vgo_cutoff_ft_s"], float) and math.isfinite(out["vgo_cutoff_ft_s"])):
        out["vgo_cutoff_ft_s"] = None
    out["steps"] = int(round(res.t_cutoff / scn.dt)) if out["t_cutoff_s"] is not None else None
    return out
