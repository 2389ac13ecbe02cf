"""Boost guidance phases (Martinsen 1968 pp. 37-40; docs/model/boost.md sections 8 and 14).

Vertical rise until |V_RW| >= 150 ft/s; tilt at `tilt_rate` up to `tilt_deg` in the launch
azimuth plane, held until the relative wind is `tilt_deg` from the vertical; gravity turn on
the relative wind; at r >= r_p = a(1 - e), V_go steering c = V_go/|V_go| with
V_go = V_REQ(r) - v (eqs. 32-37); cut-off at |V_go| < 10 ft/s, tested every step end.
"""
from __future__ import annotations

import math

from sim_server.boost import orbital
from sim_server.boost.orbital import required_velocity
from sim_server.kernel.mathfns import hypot

VERTICAL, TILT, GRAVITY_TURN, VGO_STEERING, CUTOFF = range(5)
PHASE_NAMES = ("vertical_rise", "tilt", "gravity_turn", "vgo_steering", "cutoff")


def launch_azimuth(lat_gc_rad, inc_rad, v_p, r_l, omega_e=orbital.OMEGA_E):
    """(A_i, A_r) rad on the north-east branch; raises Infeasible if cos i / cos lat > 1."""
    s = math.cos(inc_rad) / math.cos(lat_gc_rad)
    if s > 1.0 + 1e-12:
        raise orbital.Infeasible(
            f"launch latitude {math.degrees(lat_gc_rad):.2f} deg exceeds the inclination "
            f"{math.degrees(inc_rad):.2f} deg: no launch azimuth reaches that plane")
    a_i = math.asin(min(1.0, s))
    a_r = math.atan2(v_p * math.sin(a_i) - omega_e * r_l * math.cos(lat_gc_rad),
                     v_p * math.cos(a_i))
    return a_i, a_r


def unit(v):
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return (v[0] / n, v[1] / n, v[2] / n)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def downrange(r_vec, az):
    """Horizontal unit vector at azimuth az (from geocentric north, toward east)."""
    x, y, z = r_vec
    rxy = hypot(x, y)
    r = math.sqrt(rxy * rxy + z * z)
    sl, cl = z / r, rxy / r
    co, so = (x / rxy, y / rxy) if rxy > 0.0 else (1.0, 0.0)
    n = (-sl * co, -sl * so, cl)
    e = (-so, co, 0.0)
    ca, sa = math.cos(az), math.sin(az)
    return (ca * n[0] + sa * e[0], ca * n[1] + sa * e[1], ca * n[2] + sa * e[2])


class BoostGuidance:
    """Phase logic; `step` is called once per integration step (commands held over it)."""

    def __init__(self, a, e, inc, azimuth_r, eta_pad, tilt_deg=34.0, tilt_rate_deg_s=3.0,
                 rise_speed=150.0, cutoff_ft_s=10.0, mu=orbital.MU):
        self.a, self.e, self.inc, self.mu = a, e, inc, mu
        self.r_p = a * (1.0 - e)
        self.az = azimuth_r
        self.eta_pad = eta_pad
        self.tilt = math.radians(tilt_deg)
        self.tilt_rate = math.radians(tilt_rate_deg_s)
        self.rise_speed = rise_speed
        self.cutoff = cutoff_ft_s
        self.phase = VERTICAL
        self.t_tilt = None
        self.vgo = None
        self.vgo_mag = None

    def step(self, t, r_vec, v_vec, wind, allow_cutoff=True, thrust_lb=0.0, mass_slug=1.0,
             dt_s=0.0):
        """Return (c, eta_ref, transitions) for the state at time t; transitions lists the
        phases entered at this step (in order). With allow_cutoff False (manual attitude
        hold) V_go is still computed but the cut-off phase is not entered. thrust_lb,
        mass_slug and dt_s (the coming step) widen the cut-off band on coarse steps
        (`phase_step`)."""
        t_tilt = -1.0 if self.t_tilt is None else self.t_tilt
        (phase, t_tilt, entered, new_vgo, vgo, vgo_mag, has_c, c,
         eta_ref) = phase_step(self.phase, t_tilt, t, r_vec, v_vec, wind, allow_cutoff,
                               self.a, self.e, self.inc, self.mu, self.r_p, self.az,
                               self.eta_pad, self.tilt, self.tilt_rate, self.rise_speed,
                               self.cutoff, thrust_lb, mass_slug, dt_s)
        self.phase = phase
        if phase >= TILT:
            self.t_tilt = t_tilt
        if new_vgo:
            self.vgo, self.vgo_mag = vgo, vgo_mag
        transitions = [ph for ph in range(TILT, CUTOFF + 1) if entered & (1 << ph)]
        if not has_c:
            return None, None, transitions
        return c, eta_ref, transitions


def phase_step(phase, t_tilt, t, r_vec, v_vec, wind, allow_cutoff, a, e, inc, mu, r_p, az,
               eta_pad, tilt, tilt_rate, rise_speed, cutoff, thrust_lb, mass_slug, dt_s):
    """One step of the phase logic on plain values (the one home of it: `BoostGuidance.step`
    and the compiled kernel, sim_server/kernel/boost_frame.py, call it).

    Returns (phase, t_tilt, entered, new_vgo, vgo, vgo_mag, has_c, c, eta_ref): entered has
    bit 1 << p set for each phase p entered at this step; new_vgo says V_go was computed (in
    V_go steering); has_c is False after cut-off (no command).

    Cut-off is Martinsen's |V_go| < `cutoff` (10 ft/s), tested every step, or, where one step
    of thrust adds more than twice that (a coarse step near burn-out), |V_go| under half the
    velocity the coming step adds (thrust_lb / mass_slug * dt_s): the step boundary nearest
    to |V_go| = 0. Otherwise |V_go| steps over the 10 ft/s band, turns round and the steering
    chases it until the fuel runs out (boost01 at dt 0.1 s). On the report's steps (0.005 s,
    at most ~3 ft/s a step) the band is the 10 ft/s alone."""
    entered = 0
    u = unit(r_vec)
    v_rw = math.sqrt(dot(wind, wind))
    r = math.sqrt(dot(r_vec, r_vec))
    if phase == VERTICAL and v_rw >= rise_speed:
        phase, t_tilt = TILT, t
        entered |= 1 << TILT
    if phase == TILT and v_rw > 0.0:
        gam = math.acos(max(-1.0, min(1.0, dot(wind, u) / v_rw)))
        th_c = min(tilt, tilt_rate * (t - t_tilt))
        if th_c >= tilt and gam >= tilt:
            phase = GRAVITY_TURN
            entered |= 1 << GRAVITY_TURN
    if phase == GRAVITY_TURN and r >= r_p:
        phase = VGO_STEERING
        entered |= 1 << VGO_STEERING
    new_vgo = False
    vgo = (0.0, 0.0, 0.0)
    vgo_mag = 0.0
    if phase == VGO_STEERING:
        vr = required_velocity(r_vec[0], r_vec[1], r_vec[2], a, e, inc, mu)
        vgo = (vr[0] - v_vec[0], vr[1] - v_vec[1], vr[2] - v_vec[2])
        vgo_mag = math.sqrt(dot(vgo, vgo))
        new_vgo = True
        if allow_cutoff and vgo_mag < max(cutoff, 0.5 * thrust_lb / mass_slug * dt_s):
            phase = CUTOFF
            entered |= 1 << CUTOFF
    if phase == VERTICAL:
        return phase, t_tilt, entered, new_vgo, vgo, vgo_mag, True, u, eta_pad
    if phase == TILT:
        th_c = min(tilt, tilt_rate * (t - t_tilt))
        if th_c <= 0.0:
            return phase, t_tilt, entered, new_vgo, vgo, vgo_mag, True, u, eta_pad
        d = downrange(r_vec, az)
        c = (math.cos(th_c) * u[0] + math.sin(th_c) * d[0],
             math.cos(th_c) * u[1] + math.sin(th_c) * d[1],
             math.cos(th_c) * u[2] + math.sin(th_c) * d[2])
    elif phase == GRAVITY_TURN:
        c = unit(wind)
    elif phase == VGO_STEERING:
        c = unit(vgo)
    else:
        return phase, t_tilt, entered, new_vgo, vgo, vgo_mag, False, u, eta_pad
    return phase, t_tilt, entered, new_vgo, vgo, vgo_mag, True, c, unit(cross(u, c))


def manual_command(r_vec, wind, alpha, beta, bank):
    """Manual attitude hold (docs/model/boost.md 14.13): the thrust axis at pitch `alpha` (toward the
    local vertical, alpha = gamma - theta) and yaw `beta` (toward the left, +eta side) from the
    relative wind, rolled by `bank` (right wing down positive) from wings level.
    Returns (c, eta_ref)."""
    u = unit(r_vec)
    v = math.sqrt(dot(wind, wind))
    w = unit(wind) if v > 1.0 else u
    n = cross(u, w)
    sn = math.sqrt(dot(n, n))
    if sn < 1e-9:                      # wind along the vertical: pick any horizontal axis
        n = cross(u, (0.0, 0.0, 1.0)) if abs(u[2]) < 0.9 else cross(u, (1.0, 0.0, 0.0))
        sn = math.sqrt(dot(n, n))
    n = (n[0] / sn, n[1] / sn, n[2] / sn)
    h = cross(w, n)                    # in the vertical plane, toward the local vertical
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    c = unit((cb * (ca * w[0] + sa * h[0]) + sb * n[0], cb * (ca * w[1] + sa * h[1]) + sb * n[1],
              cb * (ca * w[2] + sa * h[2]) + sb * n[2]))
    e0 = cross(u, c)
    s0 = math.sqrt(dot(e0, e0))
    e0 = (e0[0] / s0, e0[1] / s0, e0[2] / s0) if s0 > 1e-9 else n
    z0 = cross(c, e0)
    cp, sp = math.cos(bank), math.sin(bank)
    return c, (cp * e0[0] + sp * z0[0], cp * e0[1] + sp * z0[1], cp * e0[2] + sp * z0[2])
