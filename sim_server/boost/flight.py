"""Fixed-step RK4 driver for the boost (docs/model/boost.md sections 10 and 14.2-14.4).

Per step, in this order (section 14.3): staging (clock staging at the stage ignition times;
the mass is set to the ignition weight and omega is kept, H = I_new omega), guidance phase
changes, the cut-off test (|V_go| < 10 ft/s at the step end; no interpolation of the cut-off
time within the step), fuel-out, output, then the AGC deflections held over one RK4 step
(sim_server/dynamics/rk4.py) and a Gram-Schmidt re-orthonormalisation of the direction cosines.
A stage's burn-out inside a step (stage 1 at 56.598 s) splits that step at the burn-out: RK4
to it with thrust, then on to the step's end without, so the jump in thrust and mass flow is
never integrated across (docs/model/boost.md 14.2). A burn-out on a step boundary (stage 2 at
131.6 s) needs no split: the burn interval is closed, so the last step's final RK stage still
sees the thrust, and the next step starts with the thrust off.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from sim_server.boost import autopilot, guidance, orbital
from sim_server.boost.dynamics import make_derivative
from sim_server.boost.propulsion import BURN_EDGE_S
from sim_server.boost.vehicle import G0, MARTINSEN_VEHICLE, mass_properties
from sim_server.dynamics.rk4 import rk4_step
from sim_server.planet.planets import MARTINSEN_1968, Planet

SITES = {  # geodetic lat deg, lon deg (section 11.3 [P])
    "ETR": (28.5, -80.55),
    "WTR": (34.6, -120.6),
    "EQUATOR": (0.0, 0.0),
}
TABLE2_TIMES = (0.0, 27.0, 57.0, 90.0, 131.6, 155.6)


@dataclass
class BoostResult:
    status: str                      # "orbit" | "not_reachable" | "timeout"
    reason: str = ""
    t_cutoff: float = float("nan")
    elements: tuple = ()             # a, e, i, omega, Omega, T at cut-off
    vgo_cutoff: float = float("nan")
    state: list = field(default_factory=list)
    events: list = field(default_factory=list)
    prints: dict = field(default_factory=dict)   # time -> record
    max_q: tuple = (0.0, 0.0, 0.0)               # (q psf, alt ft, t s)
    acquisition: dict = field(default_factory=dict)
    cutoff_record: dict = field(default_factory=dict)


def pad_state(lat_gd_deg, lon_deg, inc, a, e, vehicle=MARTINSEN_VEHICLE, height_ft=0.0,
              planet: Planet = MARTINSEN_1968):
    """Initial 19-state on the pad (t = 0, Greenwich on +x) and (A_i, A_r, eta_pad)."""
    lat, lon = math.radians(lat_gd_deg), math.radians(lon_deg)
    f = planet.flattening
    e2 = f * (2.0 - f)
    n_rad = planet.a_ft / math.sqrt(1.0 - e2 * math.sin(lat) ** 2)
    x = (n_rad + height_ft) * math.cos(lat) * math.cos(lon)
    y = (n_rad + height_ft) * math.cos(lat) * math.sin(lon)
    z = (n_rad * (1.0 - e2) + height_ft) * math.sin(lat)
    r = (x, y, z)
    rl = math.sqrt(x * x + y * y + z * z)
    lat_gc = math.asin(z / rl)
    v_p = math.sqrt(planet.mu_ft3_s2 * (1.0 + e) / (a * (1.0 - e)))
    a_i, a_r = guidance.launch_azimuth(lat_gc, inc, v_p, rl, planet.omega_rad_s)
    u = guidance.unit(r)
    d = guidance.downrange(r, a_r)
    xi = u
    zeta = (-d[0], -d[1], -d[2])
    eta = guidance.cross(u, d)
    w_lb = vehicle.stages[0].ignition_weight_lb
    ixx, iyy, _ = mass_properties(w_lb)
    om = (0.0, 0.0, planet.omega_rad_s)
    ve = guidance.cross(om, r)
    y0 = [x, y, z, ve[0], ve[1], ve[2],
          ixx * guidance.dot(om, xi), iyy * guidance.dot(om, eta), iyy * guidance.dot(om, zeta),
          *xi, *eta, *zeta, w_lb / G0]
    return y0, a_i, a_r, eta


def _orthonormalize(y):
    xi = guidance.unit(y[9:12])
    eta = y[12:15]
    k = guidance.dot(eta, xi)
    eta = guidance.unit((eta[0] - k * xi[0], eta[1] - k * xi[1], eta[2] - k * xi[2]))
    zeta = guidance.cross(xi, eta)
    y[9:18] = [*xi, *eta, *zeta]


def _record(t, y, aux, gd, stage, cmd):
    r_vec = y[0:3]
    u = guidance.unit(r_vec)
    xi = y[9:12]
    wind = aux["wind"]
    v = aux["v_rw_ft_s"]
    theta = math.degrees(math.acos(max(-1.0, min(1.0, guidance.dot(xi, u)))))
    gamma = math.degrees(math.acos(max(-1.0, min(1.0, guidance.dot(wind, u) / v)))) if v > 0 \
        else 0.0
    return dict(t_s=t, alt_ft=aux["alt_ft"], r_ft=aux["r_ft"], v_rel_ft_s=v,
                v_inertial_ft_s=math.sqrt(guidance.dot(y[3:6], y[3:6])),
                thrust_lb=aux["thrust_lb"], weight_lb=aux["weight_lb"], mach=aux["mach"],
                qbar_psf=aux["qbar_psf"], theta_from_vertical_deg=theta,
                gamma_from_vertical_deg=gamma, alpha_deg=gamma - theta,
                alpha_total_deg=math.degrees(aux["alpha_t_rad"]),
                vgo_ft_s=gd.vgo_mag, phase=guidance.PHASE_NAMES[gd.phase], stage=stage + 1,
                delta_theta_deg=math.degrees(cmd[1]), delta_psi_deg=math.degrees(cmd[2]),
                delta_phi_deg=math.degrees(cmd[3]))


MODES = ("auto", "manual", "abort")


class BoostFlight:
    """One boost flight, advanced one integration step at a time by `step()`.

    The same object backs `fly` (fast time) and the frame-stepping server core
    (sim_server/boost/simulation.py). `mode` is the guidance mode: "auto" (the phase logic),
    "manual" (attitude hold on `manual_cmd` = (alpha, beta, bank) rad relative to the
    relative wind; staging continues, no automatic cut-off) or "abort" (thrust cut, nozzles
    centred, coast to ground impact or t_max).
    """

    def __init__(self, a, e, inc_deg, site="ETR", lat_deg=None, lon_deg=None, height_ft=0.0,
                 tilt_deg=34.0, tilt_rate_deg_s=3.0, rise_speed_ft_s=150.0, cutoff_ft_s=10.0,
                 wn=autopilot.WN_PITCH, zeta=autopilot.ZETA_PITCH, wn_roll=autopilot.WN_ROLL,
                 zeta_roll=autopilot.ZETA_ROLL, dt=0.01, t_max=300.0,
                 vehicle=MARTINSEN_VEHICLE, print_times=TABLE2_TIMES, history_every=0,
                 planet: Planet = MARTINSEN_1968):
        if lat_deg is None:
            lat_deg, lon_deg = SITES[site]
        self.target = (a, e, math.radians(inc_deg))
        inc = self.target[2]
        self.planet = planet
        self.y, a_i, a_r, eta_pad = pad_state(lat_deg, lon_deg, inc, a, e, vehicle, height_ft,
                                              planet)
        self.y0 = list(self.y)
        self.lat0_deg, self.lon0_deg = lat_deg, lon_deg
        self.f = make_derivative(vehicle, planet)
        self.gd = guidance.BoostGuidance(a, e, inc, a_r, eta_pad, tilt_deg, tilt_rate_deg_s,
                                         rise_speed_ft_s, cutoff_ft_s, planet.mu_ft3_s2)
        self.gains = (wn, zeta, wn_roll, zeta_roll)
        self.vehicle = vehicle
        self.dt = dt
        self.n_max = int(round(t_max / dt))
        self.res = BoostResult(status="timeout")
        self.res.events.append((0.0, "lift_off", f"A_i {math.degrees(a_i):.3f} deg, "
                                                 f"A_r {math.degrees(a_r):.3f} deg"))
        self.stage = 0
        self.k = 0
        self.ended = False
        self.mode = "auto"
        self.manual_cmd = (0.0, 0.0, 0.0)
        self.cmd = (0, 0.0, 0.0, 0.0, 1)
        self.aux = {}
        self.print_k = {int(round(pt / dt)): pt for pt in print_times}
        self.history_every = history_every
        self.history = []
        self._no_control_noted = False

    @property
    def t(self):
        return self.k * self.dt

    def set_mode(self, mode, alpha=None, beta=None, bank=None):
        if mode not in MODES:
            raise ValueError(f"unknown boost guidance mode {mode!r} (expected auto, manual, "
                             "abort)")
        if self.mode == "abort" and mode != "abort":
            raise ValueError("the boost has been aborted: thrust is cut for good")
        if mode != self.mode:
            self.res.events.append((self.t, "guidance_mode", mode))
        self.mode = mode
        a, b, c = self.manual_cmd
        self.manual_cmd = (a if alpha is None else alpha, b if beta is None else beta,
                           c if bank is None else bank)

    def _end(self, status, kind, detail, reason=""):
        res = self.res
        res.status = status
        res.reason = reason
        res.t_cutoff = self.t
        res.state = list(self.y)
        res.events.append((self.t, kind, detail))
        self.ended = True

    def step(self):
        """Advance one step. Returns False once the flight has ended."""
        if self.ended:
            return False
        if self.k > self.n_max:
            self.ended = True
            self.res.state = list(self.y)
            return False
        y, res, gd, vehicle = self.y, self.res, self.gd, self.vehicle
        stages = vehicle.stages
        n_st = len(stages)
        k, t = self.k, self.t
        stage = self.stage
        dt = self.dt
        # 1. staging (clock)
        if stage + 1 < n_st and t >= stages[stage + 1].ignition_s - 1e-9:
            w_old = y[18] * G0
            ixx0, iyy0, _ = mass_properties(w_old)
            stage += 1
            st = stages[stage]
            ixx1, iyy1, _ = mass_properties(st.ignition_weight_lb)
            y[6] *= ixx1 / ixx0
            y[7] *= iyy1 / iyy0
            y[8] *= iyy1 / iyy0
            y[18] = st.ignition_weight_lb / G0
            res.events.append((t, "staging", f"stage {stage + 1} ignition, jettison "
                                             f"{w_old - st.ignition_weight_lb:.0f} lb"))
            self.stage = stage
        st = stages[stage]
        # the stage burns over [ignition, t_cut]; a step never straddles t_cut (split below)
        t_cut = st.ignition_s + st.burn_time_s
        thrust_on = 0 if self.mode == "abort" or t >= t_cut - BURN_EDGE_S else 1
        aux = self.aux
        self.f(t, y, (stage, 0.0, 0.0, 0.0, thrust_on), aux)
        if aux["qbar_psf"] > res.max_q[0]:
            res.max_q = (aux["qbar_psf"], aux["alt_ft"], t)
        if self.mode == "abort":
            if aux["alt_ft"] < 0.0:
                self._end("aborted", "ground_impact", "", "aborted")
                return False
            c = eta_ref = None
        else:
            # 2.-3. guidance phases and cut-off
            c, eta_ref, entered = gd.step(t, y[0:3], y[3:6], aux["wind"],
                                          allow_cutoff=self.mode == "auto",
                                          thrust_lb=aux["thrust_lb"], mass_slug=y[18], dt_s=dt)
            for ph in entered:
                res.events.append((t, guidance.PHASE_NAMES[ph], ""))
                if ph == guidance.VGO_STEERING:
                    res.acquisition = _record(t, y, aux, gd, stage, (0, 0.0, 0.0, 0.0, 1))
                    res.events[-1] = (t, "perigee_radius_reached",
                                      f"|V_go| {gd.vgo_mag:.1f} ft/s")
            if gd.phase == guidance.CUTOFF:
                res.t_cutoff = t
                res.vgo_cutoff = gd.vgo_mag
                res.elements = orbital.elements_from_state(*y[0:6], mu=self.planet.mu_ft3_s2)
                res.cutoff_record = _record(t, y, aux, gd, stage, (0, 0.0, 0.0, 0.0, 0))
                self._end("orbit", "orbit_achieved",
                          "a %.6e ft e %.6f i %.4f deg" % (res.elements[0], res.elements[1],
                                                           math.degrees(res.elements[2])))
                return False
            # 4. fuel-out of the last stage
            if stage == n_st - 1 and t - st.ignition_s >= st.burn_time_s - 1e-9:
                reason = ("out of fuel before the perigee radius"
                          if gd.phase < guidance.VGO_STEERING
                          else f"out of fuel with |V_go| = {gd.vgo_mag:.0f} ft/s")
                self._end("not_reachable", "out_of_fuel", reason, reason)
                return False
            if self.mode == "manual":
                c, eta_ref = guidance.manual_command(y[0:3], aux["wind"], *self.manual_cmd)
        # 5. AGC
        thr = aux["thrust_lb"]
        if c is not None and thr >= vehicle.min_control_thrust_lb:
            wn, zeta, wn_roll, zeta_roll = self.gains
            xi, eta, zt = y[9:12], y[12:15], y[15:18]
            e_th, e_ps, e_ph = autopilot.attitude_errors(xi, eta, zt, c, eta_ref)
            gains = autopilot.agc_gains(aux["i_xx"], aux["i_yy"], aux["x_cg_ft"], st.x_nozzle_ft,
                                        st.roll_arm_ft, thr, aux["qbar_psf"], st.ref_area_ft2,
                                        aux["c_n_alpha"], aux["x_cp_ft"], wn, zeta, wn_roll,
                                        zeta_roll)
            w_xi, w_eta, w_zeta = aux["w_body"]
            d_th, d_ps, d_ph = autopilot.deflections(gains, e_th, e_ps, e_ph, w_xi, w_eta, w_zeta,
                                                     vehicle.nozzle_limit_rad)
            self._no_control_noted = False
        else:
            d_th = d_ps = d_ph = 0.0
            if not self._no_control_noted:
                self._no_control_noted = True
                res.events.append((t, "no_attitude_control",
                                   "thrust below 1,000 lb: nozzles centred, attitude not held"))
        cmd = (stage, d_th, d_ps, d_ph, thrust_on)
        self.cmd = cmd
        if k in self.print_k:
            res.prints[self.print_k[k]] = _record(t, y, aux, gd, stage, cmd)
        if self.history_every and k % self.history_every == 0:
            self.history.append(_record(t, y, aux, gd, stage, cmd))
        if thrust_on and t_cut < t + dt - BURN_EDGE_S:
            # burn-out inside the step: RK4 up to the cut-off with thrust, then on without it,
            # so neither part integrates across the jump in thrust and mass flow
            y = rk4_step(self.f, t, y, t_cut - t, cmd)
            y = rk4_step(self.f, t_cut, y, t + dt - t_cut, (stage, d_th, d_ps, d_ph, 0))
        else:
            y = rk4_step(self.f, t, y, dt, cmd)
        _orthonormalize(y)
        self.y = y
        self.k = k + 1
        return True

    def record(self):
        """Output record of the current state (not advanced)."""
        aux = {}
        self.f(self.t, self.y, self.cmd, aux)
        return _record(self.t, self.y, aux, self.gd, self.stage, self.cmd)


def fly(a, e, inc_deg, **kw):
    """Fly one boost to cut-off in fast time (see BoostFlight for the arguments). Returns a
    BoostResult; infeasible geometry raises orbital.Infeasible before launch."""
    fl = BoostFlight(a, e, inc_deg, **kw)
    while fl.step():
        pass
    res = fl.res
    if res.status == "timeout":
        res.state = list(fl.y)
    res.history = fl.history
    return res
