"""The boost's frame stepper (Martinsen 1968; docs/model/boost.md 14.3): per step the clock
staging, the guidance phases (or manual attitude hold, or abort), the cut-off and fuel-out
tests, the AGC deflections (eq. 26), RK4 of `boost_terms` with the deflections held, the step
split at a burn-out inside it (stage 1 at 56.598 s; the burn interval is closed), and the
Gram-Schmidt re-orthonormalisation of the direction cosines.

The same order and the same arithmetic as `sim_server.boost.flight.BoostFlight.step`, the
reference, on a flat state vector `st` (layout below): CPython runs this source on a list,
`sim_server.kernel.compile` compiles it with numba on a numpy array, and both give the
reference's bits (tests/test_boost_kernel.py). It returns flags;
`sim_server.boost.kernel_driver` builds the flight's events and records from them exactly as
the reference does. The derivative, the phase logic, the manual attitude command and the
autopilot are the reference's own functions, called here unchanged.
"""
from __future__ import annotations

from sim_server.boost.autopilot import agc_gains, attitude_errors, deflections
from sim_server.boost.dynamics import boost_terms
from sim_server.boost.guidance import cross, dot, manual_command, phase_step, unit
from sim_server.boost.propulsion import BURN_EDGE_S
from sim_server.boost.vehicle import G0, interp
from sim_server.kernel.mathfns import new_vector

N_Y = 19
# --- the state vector st
Y = 0              # the 19-state
K = 19             # step index (exact as a float below 2**53)
STAGE = 20         # stage index
PHASE = 21         # guidance phase (sim_server.boost.guidance)
T_TILT = 22        # the tilt's start time (meaningful once PHASE >= TILT)
VGO = 23           # the last V_go (3) and |V_go|
VGO_MAG = 26
HAS_VGO = 27       # 1.0 once V_go has been computed
MODE = 28          # MODE_AUTO, MODE_MANUAL, MODE_ABORT
MANUAL = 29        # manual alpha, beta, bank (rad)
CMD = 32           # stage, delta_theta, delta_psi, delta_phi, thrust_on held over the last step
NO_CONTROL = 37    # 1.0 while "no attitude control" has been noted
MAX_Q = 38         # q psf, altitude ft, t s of the largest q so far
K_LAST = 41        # the step index of the last step taken (its flags' time)
THRUST_ON = 42     # that step's thrust_on
W_OLD = 43         # the weight before the last staging
Y_START = 44       # the state at the last step's start (after its staging)
N_ST = 63
MODE_AUTO, MODE_MANUAL, MODE_ABORT = 0, 1, 2

# --- the frame parameter vector fp
(F_DT, F_N_MAX, F_A, F_E, F_INC, F_MU, F_R_P, F_AZ, F_ETA_PAD, F_TILT, F_TILT_RATE, F_RISE,
 F_CUTOFF, F_WN, F_ZETA, F_WN_ROLL, F_ZETA_ROLL, F_NOZZLE_LIMIT, F_MIN_CONTROL_THRUST,
 F_N_STAGES, F_IGNITION_W) = (0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20,
                              21, 22)
# F_IGNITION_W + i: stage i's ignition weight lb

# --- flags returned
EV_STAGING = 1
ENTERED_SHIFT = 1  # phase p entered: bit 1 << (p + ENTERED_SHIFT) (TILT = 1 ... CUTOFF = 4)
EV_NO_CONTROL = 64
END_ORBIT = 128       # cut-off: the step ends before integrating (as the reference's _end)
END_OUT_OF_FUEL = 256
END_GROUND_IMPACT = 512
END_TIMEOUT = 1024
END_ANY = END_ORBIT | END_OUT_OF_FUEL | END_GROUND_IMPACT | END_TIMEOUT
CUTOFF_PHASE = 4
VGO_STEERING_PHASE = 3


def rk4_boost(t, y, h, cmd, stages, tables, prm):
    """One RK4 step of boost_terms with cmd held (the arithmetic of sim_server/dynamics/rk4.py)."""
    hh = 0.5 * h
    k1, _aux = boost_terms(t, y, cmd, stages, tables, prm)
    ys = new_vector(N_Y)
    for i in range(N_Y):
        ys[i] = y[i] + hh * k1[i]
    k2, _aux = boost_terms(t + hh, ys, cmd, stages, tables, prm)
    for i in range(N_Y):
        ys[i] = y[i] + hh * k2[i]
    k3, _aux = boost_terms(t + hh, ys, cmd, stages, tables, prm)
    for i in range(N_Y):
        ys[i] = y[i] + h * k3[i]
    k4, _aux = boost_terms(t + h, ys, cmd, stages, tables, prm)
    h6 = h / 6.0
    out = new_vector(N_Y)
    for i in range(N_Y):
        out[i] = y[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
    return out


def boost_step(st, stages, tables, prm, fp):
    """One step (docs/model/boost.md 14.3); returns flags. On an END_* flag other than the
    time-out the state is that at the step's start (the reference ends before integrating)."""
    k = int(st[K])
    dt = fp[F_DT]
    if k > int(fp[F_N_MAX]):
        return END_TIMEOUT
    t = k * dt
    st[K_LAST] = k
    flags = 0
    stage = int(st[STAGE])
    n_st = int(fp[F_N_STAGES])
    tw, tix, tiy = tables[0], tables[1], tables[2]
    # 1. staging (clock): the ignition weight, omega kept (H = I_new omega)
    if stage + 1 < n_st and t >= stages[stage + 1][0] - 1e-9:
        w_old = st[Y + 18] * G0
        ixx0 = interp(tw, tix, w_old)
        iyy0 = interp(tw, tiy, w_old)
        stage += 1
        w_new = fp[F_IGNITION_W + stage]
        ixx1 = interp(tw, tix, w_new)
        iyy1 = interp(tw, tiy, w_new)
        st[Y + 6] *= ixx1 / ixx0
        st[Y + 7] *= iyy1 / iyy0
        st[Y + 8] *= iyy1 / iyy0
        st[Y + 18] = w_new / G0
        st[W_OLD] = w_old
        st[STAGE] = stage
        flags |= EV_STAGING
    t_ign = stages[stage][0]
    t_burn = stages[stage][1]
    t_cut = t_ign + t_burn
    mode = int(st[MODE])
    thrust_on = 0 if mode == MODE_ABORT or t >= t_cut - BURN_EDGE_S else 1
    st[THRUST_ON] = thrust_on
    y = new_vector(N_Y)
    for i in range(N_Y):
        y[i] = st[Y + i]
        st[Y_START + i] = y[i]
    _r, aux = boost_terms(t, y, (stage, 0.0, 0.0, 0.0, thrust_on), stages, tables, prm)
    (alt, _rr, _vrw, wx, wy, wz, _mach, qbar, _pa, thr, _tvac, _w, i_xx, i_yy, x_cg, x_cp,
     x_n, r_roll, s_ref, _ca, c_na, _at, w_xi, w_eta, w_zeta, _fne, _fnz, _tr) = aux
    if qbar > st[MAX_Q]:
        st[MAX_Q] = qbar
        st[MAX_Q + 1] = alt
        st[MAX_Q + 2] = t
    wind = (wx, wy, wz)
    r_vec = (y[0], y[1], y[2])
    c = (0.0, 0.0, 0.0)
    eta_ref = (0.0, 0.0, 0.0)
    has_c = False
    if mode == MODE_ABORT:
        if alt < 0.0:
            return flags | END_GROUND_IMPACT
    else:
        # 2.-3. guidance phases and cut-off
        (phase, t_tilt, entered, new_vgo, vgo, vgo_mag, has_c, c,
         eta_ref) = phase_step(int(st[PHASE]), st[T_TILT], t, r_vec, (y[3], y[4], y[5]), wind,
                               mode == MODE_AUTO, fp[F_A], fp[F_E], fp[F_INC], fp[F_MU],
                               fp[F_R_P], fp[F_AZ],
                               (fp[F_ETA_PAD], fp[F_ETA_PAD + 1], fp[F_ETA_PAD + 2]),
                               fp[F_TILT], fp[F_TILT_RATE], fp[F_RISE], fp[F_CUTOFF], thr,
                               y[18], dt)
        st[PHASE] = phase
        st[T_TILT] = t_tilt
        if new_vgo:
            st[VGO] = vgo[0]
            st[VGO + 1] = vgo[1]
            st[VGO + 2] = vgo[2]
            st[VGO_MAG] = vgo_mag
            st[HAS_VGO] = 1.0
        flags |= entered << ENTERED_SHIFT
        if phase == CUTOFF_PHASE:
            return flags | END_ORBIT
        # 4. fuel-out of the last stage
        if stage == n_st - 1 and t - t_ign >= t_burn - 1e-9:
            return flags | END_OUT_OF_FUEL
        if mode == MODE_MANUAL:
            c, eta_ref = manual_command(r_vec, wind, st[MANUAL], st[MANUAL + 1],
                                        st[MANUAL + 2])
            has_c = True
    # 5. AGC
    if has_c and thr >= fp[F_MIN_CONTROL_THRUST]:
        xi = (y[9], y[10], y[11])
        eta = (y[12], y[13], y[14])
        zt = (y[15], y[16], y[17])
        e_th, e_ps, e_ph = attitude_errors(xi, eta, zt, c, eta_ref)
        gains = agc_gains(i_xx, i_yy, x_cg, x_n, r_roll, thr, qbar, s_ref, c_na, x_cp,
                          fp[F_WN], fp[F_ZETA], fp[F_WN_ROLL], fp[F_ZETA_ROLL])
        d_th, d_ps, d_ph = deflections(gains, e_th, e_ps, e_ph, w_xi, w_eta, w_zeta,
                                       fp[F_NOZZLE_LIMIT])
        st[NO_CONTROL] = 0.0
    else:
        d_th = d_ps = d_ph = 0.0
        if st[NO_CONTROL] == 0.0:
            st[NO_CONTROL] = 1.0
            flags |= EV_NO_CONTROL
    st[CMD] = stage
    st[CMD + 1] = d_th
    st[CMD + 2] = d_ps
    st[CMD + 3] = d_ph
    st[CMD + 4] = thrust_on
    if thrust_on and t_cut < t + dt - BURN_EDGE_S:
        # burn-out inside the step: RK4 up to it with thrust, then on without. thrust_off is
        # an int64 variable, not the literal 0: numba types a literal inside a tuple as its
        # own type (Literal[int](0)) and would compile rk4_boost and boost_terms, the largest
        # function, a second time (bench/bench_startup.py lists what a start compiles)
        thrust_off = thrust_on - 1
        y = rk4_boost(t, y, t_cut - t, (stage, d_th, d_ps, d_ph, thrust_on), stages, tables,
                      prm)
        y = rk4_boost(t_cut, y, t + dt - t_cut, (stage, d_th, d_ps, d_ph, thrust_off), stages,
                      tables, prm)
    else:
        y = rk4_boost(t, y, dt, (stage, d_th, d_ps, d_ph, thrust_on), stages, tables, prm)
    # Gram-Schmidt on the direction cosines
    xi = unit((y[9], y[10], y[11]))
    kk = dot((y[12], y[13], y[14]), xi)
    eta = unit((y[12] - kk * xi[0], y[13] - kk * xi[1], y[14] - kk * xi[2]))
    zeta = cross(xi, eta)
    for i in range(9):
        st[Y + i] = y[i]
    for i in range(3):
        st[Y + 9 + i] = xi[i]
        st[Y + 12 + i] = eta[i]
        st[Y + 15 + i] = zeta[i]
    st[Y + 18] = y[18]
    st[K] = k + 1
    return flags


def boost_frame(st, stages, tables, prm, fp, k_end):
    """Step until step index k_end or until a step raises a flag (returned; 0: k_end reached)."""
    while int(st[K]) < k_end:
        flags = boost_step(st, stages, tables, prm, fp)
        if flags != 0:
            return flags
    return 0


# --- the boost's constants packed for one cheap call (frame by frame, the serve/replay path):
# handing numba the nested tuples of boost_params (28 arrays and 40 floats) costs ~30 us per
# call to unbox, more than a step; one flat float64 array and its offsets cost ~1 us. The
# flat form is built once per flight (pack_params) and unpacked inside the compiled code into
# the very tuples boost_terms reads (array slices are views: no copy, the same numbers).
N_STAGES = 3                       # Martinsen's vehicle (sim_server/boost/vehicle.py)
STAGE_ARRAYS = (2, 3, 9, 10, 11, 12, 13, 14)       # positions of the tables in a stage tuple
STAGE_FLOATS = (0, 1, 4, 5, 6, 7, 8, 15, 16)       # positions of its scalars
N_STAGE_FIELDS = len(STAGE_ARRAYS) + len(STAGE_FLOATS)
N_TABLES = 4                       # Table 4's W, I_xx, I_yy, X_CG
N_ARRAYS = N_STAGES * len(STAGE_ARRAYS) + N_TABLES
N_PRM = 13


def pack_params(stages, tables, prm):
    """(tab, offsets) from boost_params' CPython tuples: array j is tab[off[j]:off[j + 1]]
    (the stages' tables, then Table 4's), then the stages' scalars and prm from tab[off[-1]]."""
    if len(stages) != N_STAGES or len(tables) != N_TABLES or len(prm) != N_PRM:
        raise ValueError("the packed boost kernel takes 3 stages, 4 mass tables, 13 constants")
    arrays = [s[p] for s in stages for p in STAGE_ARRAYS] + list(tables)
    tab, off = [], [0]
    for a in arrays:
        tab.extend(float(v) for v in a)
        off.append(len(tab))
    for s in stages:
        tab.extend(float(s[p]) for p in STAGE_FLOATS)
    tab.extend(float(v) for v in prm)
    return tab, off


def _table(tab, off, j):
    return tab[off[j]:off[j + 1]]


def _stage(tab, off, i):
    a = len(STAGE_ARRAYS) * i
    s = off[N_ARRAYS] + len(STAGE_FLOATS) * i
    return (tab[s], tab[s + 1], _table(tab, off, a), _table(tab, off, a + 1), tab[s + 2],
            tab[s + 3], tab[s + 4], tab[s + 5], tab[s + 6], _table(tab, off, a + 2),
            _table(tab, off, a + 3), _table(tab, off, a + 4), _table(tab, off, a + 5),
            _table(tab, off, a + 6), _table(tab, off, a + 7), tab[s + 7], tab[s + 8])


def boost_frame_packed(st, tab, off, fp, k_end):
    """boost_frame on the constants of pack_params."""
    # stage indices from off[0] (0 by construction), not literals: numba would compile _stage
    # once per literal index (Literal[int](0), (1), (2)) at a first start
    i = off[0]
    stages = (_stage(tab, off, i), _stage(tab, off, i + 1), _stage(tab, off, i + 2))
    t0 = len(STAGE_ARRAYS) * N_STAGES
    tables = (_table(tab, off, t0), _table(tab, off, t0 + 1), _table(tab, off, t0 + 2),
              _table(tab, off, t0 + 3))
    p = off[N_ARRAYS] + N_STAGES * len(STAGE_FLOATS)
    prm = (tab[p], tab[p + 1], tab[p + 2], tab[p + 3], tab[p + 4], tab[p + 5], tab[p + 6],
           tab[p + 7], tab[p + 8], tab[p + 9], tab[p + 10], tab[p + 11], tab[p + 12])
    return boost_frame(st, stages, tables, prm, fp, k_end)
