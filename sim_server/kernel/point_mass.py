"""The panel's predictor kernel: a batch of 3-DOF point-mass trajectories (docs/panel.md, "The
predictor"), each flown with classical RK4 at a fixed step to an end altitude.

The physics (instruments/predictor.py's docstring says why each choice): a point mass on the
scenario's rotating spherical planet (or, with PM_FLATTENING, over an ellipsoid: altitude and
latitude geodetic, sim_server.planet.wgs84; with PM_J2 the J2 gravitation of
sim_server.planet.zonal_gravity, axisymmetric so the same in the inertial frame), inverse-square or constant gravity, the core's
atmospheres (`glider_atmosphere`), the trimmed glider aerodynamics of the core (C_X constant,
C_Z in alpha and Mach with the Mach floor), the atmosphere rotating with the planet
(V_a = V - Omega x r), alpha / beta / Euler bank held at their commands, the Euler bank turned
into the wind-axis bank mu by `wind_bank_cos_sin`; or, in guidance mode gamma_hold, the bank
commanded at each step's start by the glider's own law (sim_server.guidance, NAVTRADEVCEN 801A
4.2) from the point mass's state, as the glider's core commands it at each frame boundary.
With the roll gains PM_BANK_K_* the bank is not held but rolled to its command as the glider's
ideal controller rolls it (`roll_rates`: NAVTRADEVCEN 801A Eq. 4.39 on the roll axis, the gains
of sim_server.dynamics.production.controller_gains): the wind-axis bank mu and the body roll
rate join the RK4 state. The frame is inertial and coincides with
the earth-fixed frame at the prediction's start.

Plain Python on flat vectors so that one source is both the reference kernel (CPython, lists)
and the compiled one (`sim_server.kernel.compile`, numpy arrays; the same bits,
docs/kernel.md): scalar `math` calls, powers written as products, no `hypot` (CPython's own
algorithm, not the C library's), angles wrapped with `wrap_pi` (mathfns' fmod).

Layouts (the driver, instruments.predictor.propagate, builds them):
- `ys`: 6 per trajectory (inertial x, y, z ft, vx, vy, vz ft/s);
- `cmds`: 3 per trajectory (alpha, beta, Euler bank rad, in force at the start);
- `follows`: 1.0 where the trajectory follows the schedule;
- `burns`: B_LEN per trajectory (B_*), a retro-burn (the de-orbit planner's);
- `sched`: S_LEN per command (S_*), the timed ones first in time order, then the
  event-relative ones; S_AXIS is alpha / beta / bank (0-2) or AXIS_MODE (the value a MODE_*);
- `prm`: the parameter vector (PM_*); `ends`: E_LEN per trajectory (E_*), written here;
- `hist`: per trajectory `rows` rows of H_LEN (t, alt, v, lat, lon), NaN where not flown.
"""
from __future__ import annotations

import math

from sim_server.commands import limit_axis, ramp_step
from sim_server.dynamics.frames import ned_rows_eci, wrap_pi
from sim_server.dynamics.production import glider_atmosphere
from sim_server.guidance import gamma_hold_bank_rad
from sim_server.outputs import load_factor_g
from sim_server.planet.wgs84 import geodetic_lat_alt
from sim_server.planet.zonal_gravity import gravity_j2
from sim_server.kernel.mathfns import new_vector

# --- the parameter vector prm
(PM_OMEGA, PM_MU, PM_RADIUS, PM_CONST_GRAVITY, PM_G_CONST, PM_ATM, PM_AERO_SCALE, PM_CX, PM_CZ0,
 PM_CZ1, PM_CZ1M, PM_CZ2, PM_CZ2M, PM_MACH_FLOOR, PM_HEAT_K, PM_WING_LOADING, PM_T0,
 PM_END_ALT, PM_DT, PM_T_MAX, PM_RECORD_EVERY, PM_STOP_ON_PULLOUT, PM_N_TIMED, PM_N_EVENT,
 PM_FOUND_MIN, PM_FOUND_MAX, PM_BURN_ACCEL, PM_G0, PM_MODE, PM_FLATTENING, PM_BANK_K_ANG,
 PM_BANK_K_RATE, PM_J2, PM_J2_A, PM_DT_VACUUM) = range(35)
N_PM = 35
# PM_G0: the g0 weight is referred to; PM_MODE: the guidance mode at the start; PM_FLATTENING:
# the ellipsoid's (PM_RADIUS its equatorial radius; 0: the sphere); PM_BANK_K_*: the roll
# axis's ideal-controller gains (both 0: the bank is held at its command); PM_J2 (0: none) and
# its reference radius PM_J2_A (inverse-square gravity only); PM_DT_VACUUM (> PM_DT; 0: none)
# the step where a step starts above VACUUM_ALT_FT
VACUUM_ALT_FT = 400_000.0    # the entry interface: the air above it does nothing to the glider

# --- one trajectory's retro-burn (`burns`): its start (seconds after the prediction's start)
# and its delta-V (0: none), delivered at PM_BURN_ACCEL along minus the inertial velocity
B_START, B_DV = range(2)
B_LEN = 2

# --- one scheduled command
S_AXIS, S_OP, S_VALUE, S_RATE, S_AT, S_EVENT = range(6)
S_LEN = 6
OP_SET, OP_STEP, OP_RAMP = 0.0, 1.0, 2.0
AXIS_MODE = 3                        # a guidance-mode command (after alpha, beta, bank)
MODE_MANUAL, MODE_GAMMA_HOLD = 0.0, 1.0
EVENT_MIN, EVENT_MAX, EVENT_BURN_END = 1.0, 2.0, 3.0   # first altitude min / max, the burn's end

# --- one trajectory's end
(E_T, E_LAT, E_LON, E_V, E_GAMMA, E_ALT, E_REASON, E_PEAK_HEAT, E_PEAK_QBAR,
 E_PEAK_LOAD) = range(10)
E_LEN = 10
REASON_ALTITUDE, REASON_TIME, REASON_PULLOUT = 1.0, 3.0, 4.0

# --- one history row
H_LEN = 5


def wind_bank_cos_sin(cos_gamma, sin_gamma, cos_alpha, sin_alpha, cos_phi, sin_phi):
    """(cos mu, sin mu) of the wind-axis bank mu that gives Euler bank phi at angle of attack
    alpha (beta = 0) and air-relative flight-path angle gamma: with beta = 0,
    phi = atan2(cos(gamma) sin(mu), cos(alpha) cos(gamma) cos(mu) - sin(alpha) sin(gamma)),
    inverted here (instruments/predictor.py's docstring). The one home of that inversion."""
    a = cos_gamma * cos_phi
    b = cos_alpha * cos_gamma * sin_phi
    rr = max(math.sqrt(a * a + b * b), 1e-12)
    s_e = min(max(-sin_alpha * sin_gamma * sin_phi / rr, -1.0), 1.0)
    c_e = math.sqrt(1.0 - s_e * s_e)
    cd, sd = a / rr, b / rr
    return cd * c_e - sd * s_e, sd * c_e + cd * s_e


def point_mass_accel(x, y, z, vx, vy, vz, alpha, ca, sa, cb, sb, cp, sp, thrust, wb, prm):
    """Inertial acceleration of the point mass holding alpha / beta / Euler bank (their cosines
    and sines given; with `wb` != 0 (cp, sp) are those of the wind-axis bank mu instead), with `thrust` ft/s^2 along minus the inertial velocity (a retro-burn; 0
    outside one), and what the driver records: (ax, ay, az, alt_ft, v_rel_ft_s, sin(gamma),
    qbar_psf, rho_slug_ft3, C_Z)."""
    om = prm[PM_OMEGA]
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    ux, uy, uz = x / r, y / r, z / r                      # local up
    vax, vay, vaz = vx + om * y, vy - om * x, vz          # V_a = V - Omega x r
    v = math.sqrt(vax * vax + vay * vay + vaz * vaz)
    tx, ty, tz = vax / v, vay / v, vaz / v                # x_w
    sg = tx * ux + ty * uy + tz * uz                      # sin(gamma), air-relative
    # vertical lift direction n0 (up, normal to V_a) and the right wing e at mu = 0
    nx, ny, nz = ux - sg * tx, uy - sg * ty, uz - sg * tz
    cg = math.sqrt(nx * nx + ny * ny + nz * nz)           # = cos(gamma)
    nx, ny, nz = nx / cg, ny / cg, nz / cg
    ex, ey, ez = ty * nz - tz * ny, tz * nx - tx * nz, tx * ny - ty * nx   # x_w x n0
    if wb != 0.0:
        cm, sm = cp, sp
    else:
        cm, sm = wind_bank_cos_sin(cg, sg, ca, sa, cp, sp)
    # wind axes at mu: y_w = cos(mu) e - sin(mu) n0, z_w = -(cos(mu) n0 + sin(mu) e)
    h = altitude_ft(x, y, z, r, prm)
    rho, a_snd = glider_atmosphere(prm[PM_ATM], h)
    qbar = 0.5 * rho * v * v
    mf = max(v / a_snd, prm[PM_MACH_FLOOR])
    cz = (prm[PM_CZ0] - (prm[PM_CZ1] + prm[PM_CZ1M] / mf) * alpha
          - (prm[PM_CZ2] + prm[PM_CZ2M] / mf) * alpha * abs(alpha))
    cxw, cyw, czw = wind_force_coefficients(ca, sa, cb, sb, prm[PM_CX], cz)
    qk = qbar * prm[PM_AERO_SCALE]
    f_t = qk * cxw
    f_e = qk * (cyw * cm - czw * sm)
    f_n = qk * (-cyw * sm - czw * cm)
    if prm[PM_CONST_GRAVITY] != 0.0:
        g = prm[PM_G_CONST]
        gx, gy, gz = -g * ux, -g * uy, -g * uz
    elif prm[PM_J2] != 0.0:
        gx, gy, gz = gravity_j2(x, y, z, prm[PM_MU], prm[PM_J2_A], prm[PM_J2])
    else:
        gk = prm[PM_MU] / (r2 * r)
        gx, gy, gz = -gk * x, -gk * y, -gk * z
    if thrust != 0.0:
        vi = math.sqrt(vx * vx + vy * vy + vz * vz)
        gx, gy, gz = gx - thrust * vx / vi, gy - thrust * vy / vi, gz - thrust * vz / vi
    return (f_t * tx + f_e * ex + f_n * nx + gx, f_t * ty + f_e * ey + f_n * ny + gy,
            f_t * tz + f_e * ez + f_n * nz + gz, h, v, sg, qbar, rho, cz)


def altitude_ft(x, y, z, r, prm):
    """Altitude above the sphere (radial) or above the ellipsoid (geodetic); r = |position|."""
    if prm[PM_FLATTENING] != 0.0:
        return geodetic_lat_alt(x * x + y * y, z, prm[PM_RADIUS], prm[PM_FLATTENING])[1]
    return r - prm[PM_RADIUS]


def latitude_rad(x, y, z, prm):
    """Geocentric latitude on the sphere, geodetic over the ellipsoid."""
    if prm[PM_FLATTENING] != 0.0:
        return geodetic_lat_alt(x * x + y * y, z, prm[PM_RADIUS], prm[PM_FLATTENING])[0]
    return math.atan2(z, math.sqrt(x * x + y * y))


def roll_rates(mu, p, sg, ca, sa, phi_cmd, prm):
    """(d mu/dt, dp/dt) of the rolling glider: the ideal controller's roll axis drives the body
    roll rate p from the Euler bank phi and its rate (Eq. 4.39: dp/dt = K_ang (phi - phi_c) +
    K_rate phidot, the gyroscopic term left out); with alpha held and beta kept at 0 by the yaw
    axis the body rolls about the velocity at d mu/dt = p / cos(alpha) (r = p tan(alpha)); phi
    follows from mu as `wind_bank_cos_sin` inverts it, phi = atan2(cos(gamma) sin(mu),
    cos(alpha) cos(gamma) cos(mu) - sin(alpha) sin(gamma)), and phidot = (d phi/d mu) d mu/dt
    (the change of gamma left out)."""
    cg = math.sqrt(max(1.0 - sg * sg, 0.0))
    mu_dot = p / ca
    cm, sm = math.cos(mu), math.sin(mu)
    n = cg * sm
    d = ca * cg * cm - sa * sg
    phi = math.atan2(n, d)
    phi_dot = (d * cg * cm + n * ca * cg * sm) / (n * n + d * d) * mu_dot
    return mu_dot, prm[PM_BANK_K_ANG] * wrap_pi(phi - phi_cmd) + prm[PM_BANK_K_RATE] * phi_dot


def wind_force_coefficients(ca, sa, cb, sb, cx, cz):
    """The body force coefficients (C_X, C_Z; C_Y = 0) in wind axes at alpha, beta (their
    cosines and sines): (C_xw, C_yw, C_zw); the lift is -C_zw."""
    return (ca * cb * cx + sa * cb * cz, -ca * sb * cx - sa * sb * cz, -sa * cx + ca * cz)


def gamma_hold_bank_pm(x, y, z, vx, vy, vz, alpha, ca, sa, cb, sb, cp, sp, wb, bank_now, prm):
    """Guidance mode gamma_hold on the point mass: the glider's law (sim_server.guidance) fed
    from the point mass's state, with the Euler pitch of its attitude (beta taken as 0:
    sin(theta) = cos(alpha) sin(gamma) + sin(alpha) cos(mu) cos(gamma)); (cp, sp, wb) the bank
    flown, as point_mass_accel takes it."""
    _ax, _ay, _az, h, v, sg, qbar, rho, cz = point_mass_accel(
        x, y, z, vx, vy, vz, alpha, ca, sa, cb, sb, cp, sp, 0.0, wb, prm)
    _cxw, _cyw, czw = wind_force_coefficients(ca, sa, cb, sb, prm[PM_CX], cz)
    g0 = prm[PM_G0]
    lift_per_weight = -qbar * prm[PM_AERO_SCALE] * czw / g0
    om = prm[PM_OMEGA]
    rxy = math.sqrt(x * x + y * y)
    r = math.sqrt(rxy * rxy + z * z)
    slat, clat = z / r, rxy / r
    vax, vay, vaz = vx + om * y, vy - om * x, vz          # V_a = V - Omega x r
    rows = ned_rows_eci(x, y, rxy, slat, clat)
    v_n = rows[2] * vax + rows[3] * vay + rows[4] * vaz
    v_e = rows[5] * vax + rows[6] * vay
    cg = math.sqrt(max(1.0 - sg * sg, 0.0))
    cm = cp
    if wb == 0.0:
        cm, _sm = wind_bank_cos_sin(cg, sg, ca, sa, cp, sp)
    s_theta = min(max(ca * sg + sa * cm * cg, -1.0), 1.0)
    return gamma_hold_bank_rad(v, flight_path_angle(sg), r, lift_per_weight, math.asin(s_theta),
                               math.atan2(slat, clat), math.atan2(v_e, v_n), g0, prm[PM_MU], om,
                               bank_now)


def flight_path_angle(sin_gamma):
    return math.asin(min(max(sin_gamma, -1.0), 1.0))


def _apply(sched, j, cmd, ramp_on, ramp_target, ramp_rate):
    """Command j of the schedule on the commands in force (a new one cancels a ramp)."""
    b = j * S_LEN
    axis = int(sched[b + S_AXIS])
    if axis == AXIS_MODE:
        cmd[AXIS_MODE] = sched[b + S_VALUE]
        return
    op = sched[b + S_OP]
    ramp_on[axis] = 0.0
    if op == OP_RAMP:
        ramp_on[axis] = 1.0
        ramp_target[axis] = sched[b + S_VALUE]
        ramp_rate[axis] = sched[b + S_RATE]
    elif op == OP_SET:
        cmd[axis] = limit_axis(axis, sched[b + S_VALUE])
    else:
        cmd[axis] = limit_axis(axis, cmd[axis] + sched[b + S_VALUE])


def _finish(ends, i, x, y, z, tau, h, v, sg, reason, peaks, prm):
    b = i * E_LEN
    ends[b + E_T] = prm[PM_T0] + tau
    ends[b + E_LAT] = latitude_rad(x, y, z, prm)
    ends[b + E_LON] = wrap_pi(math.atan2(y, x) - prm[PM_OMEGA] * tau)
    ends[b + E_V] = v
    ends[b + E_GAMMA] = flight_path_angle(sg)
    ends[b + E_ALT] = h
    ends[b + E_REASON] = reason
    ends[b + E_PEAK_HEAT] = peaks[0]
    ends[b + E_PEAK_QBAR] = peaks[1]
    ends[b + E_PEAK_LOAD] = peaks[2]


def fly_one(i, ys, cmds, follows, burns, sched, prm, ends, hist, rows):
    """Fly trajectory i to its end; returns the steps it took (the pull-out's step uncounted)."""
    b = i * 6
    x, y, z, vx, vy, vz = ys[b], ys[b + 1], ys[b + 2], ys[b + 3], ys[b + 4], ys[b + 5]
    cmd = new_vector(4)                      # alpha, beta, bank, guidance mode
    cmd[AXIS_MODE] = prm[PM_MODE]
    ramp_on = new_vector(3)
    ramp_target = new_vector(3)
    ramp_rate = new_vector(3)
    for a in range(3):
        cmd[a] = cmds[i * 3 + a]
    peaks = new_vector(3)
    follow = follows[i] != 0.0
    t0, dt, t_max, end_alt = prm[PM_T0], prm[PM_DT], prm[PM_T_MAX], prm[PM_END_ALT]
    heat_k, wl = prm[PM_HEAT_K], prm[PM_WING_LOADING]
    lag = prm[PM_BANK_K_ANG] != 0.0 or prm[PM_BANK_K_RATE] != 0.0
    # the bank flown: held, the Euler bank phi at its command (wb 0); rolled, the wind-axis
    # bank mu and the body roll rate pb (wb 1), mu starting at the commanded phi's
    wb = 1.0 if lag else 0.0
    phi = cmd[2]
    mu, pb = 0.0, 0.0
    if lag:
        ca0, sa0 = math.cos(cmd[0]), math.sin(cmd[0])
        _a, _b, _c, _h, _v, sg0, _q, _rho, _cz = point_mass_accel(
            x, y, z, vx, vy, vz, cmd[0], ca0, sa0, math.cos(cmd[1]), math.sin(cmd[1]),
            math.cos(phi), math.sin(phi), 0.0, 0.0, prm)
        cm0, sm0 = wind_bank_cos_sin(math.sqrt(max(1.0 - sg0 * sg0, 0.0)), sg0, ca0, sa0,
                                     math.cos(phi), math.sin(phi))
        mu = math.atan2(sm0, cm0)
    record_every = int(prm[PM_RECORD_EVERY])
    n_timed, n_event = int(prm[PM_N_TIMED]), int(prm[PM_N_EVENT])
    pullout = prm[PM_STOP_ON_PULLOUT] != 0.0
    found_min, found_max = prm[PM_FOUND_MIN] != 0.0, prm[PM_FOUND_MAX] != 0.0
    cx = prm[PM_CX]
    burn_dv, burn_start = burns[i * B_LEN + B_DV], burns[i * B_LEN + B_START]
    burn_end = burn_start + burn_dv / prm[PM_BURN_ACCEL] if burn_dv > 0.0 else -1.0
    burn_over = burn_dv <= 0.0
    prev_h, prev2_h = math.nan, math.nan
    was_down = False
    nxt = 0
    tau = 0.0
    k = 0
    while True:
        t = t0 + tau
        while nxt < n_timed and sched[nxt * S_LEN + S_AT] <= t + 1e-9:
            if follow:
                _apply(sched, nxt, cmd, ramp_on, ramp_target, ramp_rate)
            nxt += 1
        # ramps move at their rate, held within a step
        for a in range(3):
            if ramp_on[a] != 0.0:
                value, done = ramp_step(a, cmd[a], ramp_target[a], ramp_rate[a], dt)
                cmd[a] = value
                if done:
                    ramp_on[a] = 0.0
        alpha = cmd[0]
        ca, sa = math.cos(alpha), math.sin(alpha)
        cb, sb = math.cos(cmd[1]), math.sin(cmd[1])
        if lag:
            cp, sp = math.cos(mu), math.sin(mu)
        else:
            cp, sp = math.cos(cmd[2]), math.sin(cmd[2])
        if cmd[AXIS_MODE] == MODE_GAMMA_HOLD:
            # the glider's core: the law's bank replaces the bank command (and its ramp)
            cmd[2] = gamma_hold_bank_pm(x, y, z, vx, vy, vz, alpha, ca, sa, cb, sb, cp, sp, wb,
                                        cmd[2], prm)
            ramp_on[2] = 0.0
            if not lag:
                cp, sp = math.cos(cmd[2]), math.sin(cmd[2])
        # the burn is on over whole steps (they land on its start and end)
        thrust = 0.0
        if burn_dv > 0.0 and burn_start - 1e-9 <= tau < burn_end - 1e-9:
            thrust = prm[PM_BURN_ACCEL]
        ax1, ay1, az1, h, v, sg, qbar, rho, cz = point_mass_accel(
            x, y, z, vx, vy, vz, alpha, ca, sa, cb, sb, cp, sp, thrust, wb, prm)
        if k % record_every == 0:
            row = k // record_every
            if row < rows:
                hb = (i * rows + row) * H_LEN
                hist[hb] = t
                hist[hb + 1] = h
                hist[hb + 2] = v
                hist[hb + 3] = latitude_rad(x, y, z, prm)
                hist[hb + 4] = wrap_pi(math.atan2(y, x) - prm[PM_OMEGA] * tau)
        peaks[0] = max(peaks[0], heat_k * math.sqrt(rho) * (v * v * v))
        peaks[1] = max(peaks[1], qbar)
        peaks[2] = max(peaks[2], load_factor_g(qbar, cx, 0.0, cz, wl))   # no side force
        # events of the predicted path (the core's first altitude minimum / maximum)
        if n_event > 0:
            hit = 0.0
            if not found_min and prev_h < prev2_h and h >= prev_h:
                found_min = True
                hit = EVENT_MIN
            elif found_min and not found_max and prev_h > prev2_h and h <= prev_h:
                found_max = True
                hit = EVENT_MAX
            if hit != 0.0 and follow:
                for j in range(n_timed, n_timed + n_event):
                    if sched[j * S_LEN + S_EVENT] == hit:
                        _apply(sched, j, cmd, ramp_on, ramp_target, ramp_rate)
            prev2_h = prev_h
            prev_h = h
            # the burn's end (the mission's burn_end): the first step start at or after it
            if not burn_over and tau >= burn_end - 1e-9:
                burn_over = True
                if follow:
                    for j in range(n_timed, n_timed + n_event):
                        if sched[j * S_LEN + S_EVENT] == EVENT_BURN_END:
                            _apply(sched, j, cmd, ramp_on, ramp_target, ramp_rate)
        gam = flight_path_angle(sg)
        if pullout:
            was_down = was_down or gam < -1e-4
            if was_down and gam >= 0.0:
                _finish(ends, i, x, y, z, tau, h, v, sg, REASON_PULLOUT, peaks, prm)
                return k
        hs = dt
        if h > VACUUM_ALT_FT and prm[PM_DT_VACUUM] > dt:
            hs = prm[PM_DT_VACUUM]
        if nxt < n_timed:
            at = sched[nxt * S_LEN + S_AT]
            if t + 1e-9 < at < t + hs - 1e-9:
                hs = at - t                          # land on the next command's time
        if burn_dv > 0.0:
            if tau + 1e-9 < burn_start < tau + hs - 1e-9:
                hs = burn_start - tau
            elif tau + 1e-9 < burn_end < tau + hs - 1e-9:
                hs = burn_end - tau
        # classical RK4, the commands held over the step; d(position)/dt is the velocity (and
        # with the bank lag, d(bank)/dt the bank rate)
        hh = 0.5 * hs
        cp2, sp2, cp3, sp3, cp4, sp4 = cp, sp, cp, sp, cp, sp
        md1 = md2 = md3 = md4 = pd1 = pd2 = pd3 = pd4 = pb2 = pb3 = pb4 = 0.0
        if lag:
            md1, pd1 = roll_rates(mu, pb, sg, ca, sa, cmd[2], prm)
            pb2 = pb + hh * pd1
            m2 = mu + hh * md1
            cp2, sp2 = math.cos(m2), math.sin(m2)
        x2, y2, z2 = x + hh * vx, y + hh * vy, z + hh * vz
        vx2, vy2, vz2 = vx + hh * ax1, vy + hh * ay1, vz + hh * az1
        ax2, ay2, az2, _h, _v, sg2, _q, _rho, _cz = point_mass_accel(
            x2, y2, z2, vx2, vy2, vz2, alpha, ca, sa, cb, sb, cp2, sp2, thrust, wb, prm)
        if lag:
            md2, pd2 = roll_rates(m2, pb2, sg2, ca, sa, cmd[2], prm)
            pb3 = pb + hh * pd2
            m3 = mu + hh * md2
            cp3, sp3 = math.cos(m3), math.sin(m3)
        x3, y3, z3 = x + hh * vx2, y + hh * vy2, z + hh * vz2
        vx3, vy3, vz3 = vx + hh * ax2, vy + hh * ay2, vz + hh * az2
        ax3, ay3, az3, _h, _v, sg3, _q, _rho, _cz = point_mass_accel(
            x3, y3, z3, vx3, vy3, vz3, alpha, ca, sa, cb, sb, cp3, sp3, thrust, wb, prm)
        if lag:
            md3, pd3 = roll_rates(m3, pb3, sg3, ca, sa, cmd[2], prm)
            pb4 = pb + hs * pd3
            m4 = mu + hs * md3
            cp4, sp4 = math.cos(m4), math.sin(m4)
        x4, y4, z4 = x + hs * vx3, y + hs * vy3, z + hs * vz3
        vx4, vy4, vz4 = vx + hs * ax3, vy + hs * ay3, vz + hs * az3
        ax4, ay4, az4, _h, _v, sg4, _q, _rho, _cz = point_mass_accel(
            x4, y4, z4, vx4, vy4, vz4, alpha, ca, sa, cb, sb, cp4, sp4, thrust, wb, prm)
        h6 = hs / 6.0
        if lag:
            md4, pd4 = roll_rates(m4, pb4, sg4, ca, sa, cmd[2], prm)
            mu = wrap_pi(mu + h6 * (md1 + 2.0 * md2 + 2.0 * md3 + md4))
            pb = pb + h6 * (pd1 + 2.0 * pd2 + 2.0 * pd3 + pd4)
        xn = x + h6 * (vx + 2.0 * vx2 + 2.0 * vx3 + vx4)
        yn = y + h6 * (vy + 2.0 * vy2 + 2.0 * vy3 + vy4)
        zn = z + h6 * (vz + 2.0 * vz2 + 2.0 * vz3 + vz4)
        vxn = vx + h6 * (ax1 + 2.0 * ax2 + 2.0 * ax3 + ax4)
        vyn = vy + h6 * (ay1 + 2.0 * ay2 + 2.0 * ay3 + ay4)
        vzn = vz + h6 * (az1 + 2.0 * az2 + 2.0 * az3 + az4)
        hn = altitude_ft(xn, yn, zn, math.sqrt(xn * xn + yn * yn + zn * zn), prm)
        tau_n = tau + hs
        if hn < end_alt:
            # the crossing, interpolated within the step
            w = (h - end_alt) / (h - hn)
            xc, yc, zc = x + w * (xn - x), y + w * (yn - y), z + w * (zn - z)
            vxc, vyc, vzc = vx + w * (vxn - vx), vy + w * (vyn - vy), vz + w * (vzn - vz)
            _a, _b, _c, hc, vc, sgc, _q, _rho, _cz = point_mass_accel(
                xc, yc, zc, vxc, vyc, vzc, alpha, ca, sa, cb, sb, cp, sp, thrust, wb, prm)
            _finish(ends, i, xc, yc, zc, tau + w * hs, hc, vc, sgc, REASON_ALTITUDE, peaks, prm)
            return k + 1
        x, y, z, vx, vy, vz = xn, yn, zn, vxn, vyn, vzn
        if tau_n >= t_max - 1e-9:
            _a, _b, _c, hk, vk, sgk, _q, _rho, _cz = point_mass_accel(
                x, y, z, vx, vy, vz, alpha, ca, sa, cb, sb, cp, sp, thrust, wb, prm)
            _finish(ends, i, x, y, z, tau_n, hk, vk, sgk, REASON_TIME, peaks, prm)
            return k + 1
        tau = tau_n
        k += 1


def fly_batch(ys, cmds, follows, burns, sched, prm, ends, hist, rows):
    """Fly every trajectory of the batch; returns the most steps any took."""
    steps = 0
    for i in range(len(follows)):
        s = fly_one(i, ys, cmds, follows, burns, sched, prm, ends, hist, rows)
        if s > steps:
            steps = s
    return steps
