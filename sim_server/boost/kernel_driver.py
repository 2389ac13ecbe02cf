"""A `BoostFlight` stepped by the frame kernel (sim_server/kernel/boost_frame.py) instead of its
own `step()`: the flight's state goes into the kernel's flat vector, the kernel runs up to a
step index, the state comes back, and the kernel's flags become the flight's events and
records exactly as `BoostFlight.step` makes them (the same texts, times and records).

`kernel_name` "python" runs the flat source in CPython, "numba" its compiled version
(docs/kernel.md); both give the bits of `BoostFlight.step` (tests/test_boost_kernel.py).
"""
from __future__ import annotations

import math

from sim_server import kernel
from sim_server.boost import guidance, orbital
from sim_server.boost.dynamics import boost_params
from sim_server.boost.flight import MODES, _record
from sim_server.kernel import boost_frame as bf

_MODE_CODES = {m: i for i, m in enumerate(MODES)}     # auto 0, manual 1, abort 2
assert (_MODE_CODES["auto"], _MODE_CODES["manual"], _MODE_CODES["abort"]) == \
    (bf.MODE_AUTO, bf.MODE_MANUAL, bf.MODE_ABORT)


class BoostKernel:
    """The kernel's constants for one flight and the calls that step it."""

    def __init__(self, fl, kernel_name: str):
        gd, veh = fl.gd, fl.vehicle
        fp = [0.0] * (bf.F_IGNITION_W + len(veh.stages))
        fp[bf.F_DT] = fl.dt
        fp[bf.F_N_MAX] = fl.n_max
        fp[bf.F_A], fp[bf.F_E], fp[bf.F_INC], fp[bf.F_MU] = gd.a, gd.e, gd.inc, gd.mu
        fp[bf.F_R_P], fp[bf.F_AZ] = gd.r_p, gd.az
        fp[bf.F_ETA_PAD:bf.F_ETA_PAD + 3] = list(gd.eta_pad)
        fp[bf.F_TILT], fp[bf.F_TILT_RATE] = gd.tilt, gd.tilt_rate
        fp[bf.F_RISE], fp[bf.F_CUTOFF] = gd.rise_speed, gd.cutoff
        fp[bf.F_WN], fp[bf.F_ZETA], fp[bf.F_WN_ROLL], fp[bf.F_ZETA_ROLL] = fl.gains
        fp[bf.F_NOZZLE_LIMIT] = veh.nozzle_limit_rad
        fp[bf.F_MIN_CONTROL_THRUST] = veh.min_control_thrust_lb
        fp[bf.F_N_STAGES] = len(veh.stages)
        for i, s in enumerate(veh.stages):
            fp[bf.F_IGNITION_W + i] = s.ignition_weight_lb
        fp = [float(v) for v in fp]
        self.stages, self.tables, self.prm = boost_params(veh, fl.planet)
        if kernel_name == "numba":
            import numpy as np
            tab, off = bf.pack_params(self.stages, self.tables, self.prm)
            self.tab = np.array(tab, dtype=np.float64)
            self.off = np.array(off, dtype=np.int64)
            self.fp = np.array(fp, dtype=np.float64)
            self.st = np.zeros(bf.N_ST)
            # called directly, not through numba's dispatcher (kernel.entry_point): it runs
            # once per frame when served or replayed
            self.fn = kernel.entry_point(kernel.compile(bf.boost_frame_packed),
                                         (self.st, self.tab, self.off, self.fp, 0))
        else:
            self.fp = tuple(fp)
            self.st = [0.0] * bf.N_ST
            self.fn = bf.boost_frame
        self.name = kernel_name
        self._pulled = None            # (flight, its y list, k) as the last pull left them

    # ----- the flight's state in and out of the vector
    def push(self, fl) -> None:
        st, gd = self.st, fl.gd
        st[bf.Y:bf.Y + bf.N_Y] = fl.y
        st[bf.K] = fl.k
        st[bf.STAGE] = fl.stage
        st[bf.PHASE] = gd.phase
        st[bf.T_TILT] = -1.0 if gd.t_tilt is None else gd.t_tilt
        if gd.vgo is None:
            st[bf.HAS_VGO] = 0.0
        else:
            st[bf.VGO:bf.VGO + 3] = list(gd.vgo)
            st[bf.VGO_MAG] = gd.vgo_mag
            st[bf.HAS_VGO] = 1.0
        st[bf.MODE] = _MODE_CODES[fl.mode]
        st[bf.MANUAL:bf.MANUAL + 3] = list(fl.manual_cmd)
        st[bf.CMD:bf.CMD + 5] = list(fl.cmd)
        st[bf.NO_CONTROL] = 1.0 if fl._no_control_noted else 0.0
        st[bf.MAX_Q:bf.MAX_Q + 3] = list(fl.res.max_q)

    def _pull(self, fl) -> None:
        st, gd = self.st, fl.gd
        v = st.tolist() if self.name == "numba" else list(st)     # plain floats
        fl.y = v[bf.Y:bf.Y + bf.N_Y]
        fl.k = int(v[bf.K])
        fl.stage = int(v[bf.STAGE])
        gd.phase = int(v[bf.PHASE])
        if gd.phase >= guidance.TILT:
            gd.t_tilt = v[bf.T_TILT]
        if v[bf.HAS_VGO] != 0.0:
            gd.vgo = (v[bf.VGO], v[bf.VGO + 1], v[bf.VGO + 2])
            gd.vgo_mag = v[bf.VGO_MAG]
        c = v[bf.CMD:bf.CMD + 5]
        fl.cmd = (int(c[0]), c[1], c[2], c[3], int(c[4]))
        fl._no_control_noted = v[bf.NO_CONTROL] != 0.0
        fl.res.max_q = (v[bf.MAX_Q], v[bf.MAX_Q + 1], v[bf.MAX_Q + 2])
        self._pulled = (fl, fl.y, fl.k)

    # ----- stepping
    def run(self, fl, k_end: int) -> bool:
        """Step `fl` up to step index k_end (fewer if the flight ends); False once it has
        ended. fl.manual_cmd is held over these steps."""
        if fl.ended:
            return False
        p = self._pulled
        if p is not None and p[0] is fl and p[1] is fl.y and p[2] == fl.k:
            # nothing but the guidance mode and the manual command can have changed since the
            # last pull (a reference step, a restore or a reset make a new y or flight)
            st = self.st
            st[bf.MODE] = _MODE_CODES[fl.mode]
            st[bf.MANUAL], st[bf.MANUAL + 1], st[bf.MANUAL + 2] = fl.manual_cmd
        else:
            self.push(fl)
        while True:
            if self.name == "numba":
                flags = self.fn(self.st, self.tab, self.off, self.fp, k_end)
            else:
                flags = self.fn(self.st, self.stages, self.tables, self.prm, self.fp, k_end)
            self._pull(fl)
            if flags == 0:
                return True
            self._events(fl, flags)
            if fl.ended:
                return False

    def _events(self, fl, flags: int) -> None:
        """The events and records of the step that raised `flags`, in the reference's order."""
        st, res, gd = self.st, fl.res, fl.gd
        if flags & bf.END_TIMEOUT:
            fl.ended = True
            res.state = list(fl.y)
            return
        k = int(st[bf.K_LAST])
        t = k * fl.dt
        stage = fl.stage
        # the state at the step's start (after its staging): what the reference's records see
        y = [float(v) for v in st[bf.Y_START:bf.Y_START + bf.N_Y]]
        aux = None

        def start_aux():
            # the record's inputs at the step's start (y, thrust_on, no deflection), as the
            # reference's first derivative call of the step
            nonlocal aux
            if aux is None:
                aux = {}
                fl.f(t, y, (stage, 0.0, 0.0, 0.0, int(st[bf.THRUST_ON])), aux)
            return aux

        if flags & bf.EV_STAGING:
            w_old = float(st[bf.W_OLD])
            w_new = fl.vehicle.stages[stage].ignition_weight_lb
            res.events.append((t, "staging", f"stage {stage + 1} ignition, jettison "
                                             f"{w_old - w_new:.0f} lb"))
        if flags & bf.END_GROUND_IMPACT:
            fl._end("aborted", "ground_impact", "", "aborted")
            return
        for ph in range(guidance.TILT, guidance.CUTOFF + 1):
            if flags & (1 << (ph + bf.ENTERED_SHIFT)):
                res.events.append((t, guidance.PHASE_NAMES[ph], ""))
                if ph == guidance.VGO_STEERING:
                    res.acquisition = _record(t, y, start_aux(), gd, stage,
                                              (0, 0.0, 0.0, 0.0, 1))
                    res.events[-1] = (t, "perigee_radius_reached",
                                      f"|V_go| {gd.vgo_mag:.1f} ft/s")
        if flags & bf.END_ORBIT:
            res.t_cutoff = t
            res.vgo_cutoff = gd.vgo_mag
            res.elements = orbital.elements_from_state(*y[0:6], mu=fl.planet.mu_ft3_s2)
            res.cutoff_record = _record(t, y, start_aux(), gd, stage, (0, 0.0, 0.0, 0.0, 0))
            fl._end("orbit", "orbit_achieved",
                    "a %.6e ft e %.6f i %.4f deg" % (res.elements[0], res.elements[1],
                                                     math.degrees(res.elements[2])))
            return
        if flags & bf.END_OUT_OF_FUEL:
            reason = ("out of fuel before the perigee radius"
                      if gd.phase < guidance.VGO_STEERING
                      else f"out of fuel with |V_go| = {gd.vgo_mag:.0f} ft/s")
            fl._end("not_reachable", "out_of_fuel", reason, reason)
            return
        if flags & bf.EV_NO_CONTROL:
            res.events.append((t, "no_attitude_control",
                               "thrust below 1,000 lb: nozzles centred, attitude not held"))
