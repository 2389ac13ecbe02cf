"""The attitude display: a 3-D glider in the local horizon (NED) frame and a 2-D ADI.

Geometry only (numpy arrays); instruments.views logs it. Conventions: body axes x forward,
y right wing, z down; the state's `quat_body_from_ned` is the scalar-first quaternion of
C_body_from_ned (sim_server.dynamics.frames), so its own rotation, written (x, y, z, w) =
(q1, q2, q3, q0), turns body-frame coordinates into NED ones: exactly the child-to-parent
rotation rerun's Transform3D expects for the vehicle under the NED frame.

ADI (2-D, y pointing down as in rerun's 2-D views, 100 units = the instrument radius): the
horizon and pitch ladder move down by `PITCH_SCALE` units per degree of pitch and turn counter-
clockwise by the bank; the bank pointer at the top of the sky turns with them against a fixed
bank scale (0, 10, 20, 30, 45, 60 deg each side); the heading tape above shows +-40 deg around
the heading; the aircraft symbol is fixed.
"""
from __future__ import annotations

import math

import numpy as np

RADIUS = 100.0
PITCH_SCALE = 4.0            # display units per degree of pitch
LADDER_STEP_DEG = 5.0
BANK_MARKS_DEG = (-60, -45, -30, -20, -10, 0, 10, 20, 30, 45, 60)
TAPE_Y = -128.0              # heading tape centre line (above the instrument)
TAPE_HALF_DEG = 40.0
TAPE_SCALE = 2.4             # units per degree of heading


def ned_from_body_xyzw(q_body_from_ned) -> list[float]:
    """Rotation (x, y, z, w) taking body coordinates to NED, from quat_body_from_ned."""
    q0, q1, q2, q3 = (float(v) for v in q_body_from_ned)
    return [q1, q2, q3, q0]


def rotate(q_xyzw, v):
    """Rotate vector v by the quaternion (x, y, z, w) (for tests and the nose marker)."""
    x, y, z, w = q_xyzw
    u = np.array([x, y, z])
    v = np.asarray(v, float)
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def glider_mesh():
    """A delta glider in body axes, feet-ish units (nose at +x, fins up = -z)."""
    v = np.array([
        [4.0, 0.0, 0.0],      # 0 nose
        [-2.0, 3.0, 0.0],     # 1 right wing tip
        [-2.0, -3.0, 0.0],    # 2 left wing tip
        [-2.0, 0.0, 0.0],     # 3 tail centre
        [-1.6, 0.0, -0.7],    # 4 fuselage top (above the wing)
        [-2.0, 3.0, -1.2],    # 5 right fin top
        [-1.0, 3.0, 0.0],     # 6 right fin root front
        [-2.0, -3.0, -1.2],   # 7 left fin top
        [-1.0, -3.0, 0.0],    # 8 left fin root front
    ])
    tri = np.array([[0, 1, 3], [0, 3, 2], [0, 4, 1], [0, 2, 4], [4, 3, 1], [4, 2, 3],
                    [1, 5, 6], [2, 8, 7]])
    col = np.array([[200, 200, 210]] * 4 + [[120, 140, 220]] + [[230, 90, 60]] * 4,
                   dtype=np.uint8)
    return v, tri, col


def horizon_grid(half=8.0, step=2.0):
    """Lines of the local horizontal plane (NED, z = 0) around the vehicle."""
    ticks = np.arange(-half, half + 1e-9, step)
    lines = [np.array([[t, -half, 0.0], [t, half, 0.0]]) for t in ticks]
    lines += [np.array([[-half, t, 0.0], [half, t, 0.0]]) for t in ticks]
    return lines


def _rot_screen(points, bank_deg):
    """Counter-clockwise on screen (y down) by the bank angle."""
    b = math.radians(bank_deg)
    c, s = math.cos(b), math.sin(b)
    x, y = points[..., 0], points[..., 1]
    return np.stack([x * c + y * s, -x * s + y * c], axis=-1)


def _clip_segment_to_circle(p, q, r):
    """Clip each segment p->q (arrays (N, 2)) to the disc of radius r; NaN where outside."""
    d = q - p
    a = np.sum(d * d, axis=1)
    b = 2.0 * np.sum(p * d, axis=1)
    c = np.sum(p * p, axis=1) - r * r
    disc = b * b - 4 * a * c
    ok = disc > 0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    t0 = np.clip((-b - sq) / (2 * a), 0.0, 1.0)
    t1 = np.clip((-b + sq) / (2 * a), 0.0, 1.0)
    ok &= t1 > t0
    p2 = p + t0[:, None] * d
    q2 = p + t1[:, None] * d
    seg = np.stack([p2, q2], axis=1)
    seg[~ok] = np.nan
    return seg


def adi_frame():
    """Static parts: instrument ring, bank scale ticks, aircraft symbol, tape box."""
    th = np.linspace(0.0, 2.0 * math.pi, 97)
    ring = np.column_stack([RADIUS * np.cos(th), RADIUS * np.sin(th)])
    ticks = []
    for m in BANK_MARKS_DEG:
        ang = math.radians(m)
        inner = RADIUS * (0.86 if m % 30 == 0 or abs(m) == 45 else 0.91)
        ticks.append(np.array([[inner * math.sin(ang), -inner * math.cos(ang)],
                               [RADIUS * math.sin(ang), -RADIUS * math.cos(ang)]]))
    aircraft = [np.array([[-45.0, 0.0], [-15.0, 0.0], [-8.0, 8.0], [0.0, 0.0], [8.0, 8.0],
                          [15.0, 0.0], [45.0, 0.0]]), np.array([[-1.5, 0.0], [1.5, 0.0]])]
    w = TAPE_HALF_DEG * TAPE_SCALE
    tape = [np.array([[-w, TAPE_Y - 12], [w, TAPE_Y - 12], [w, TAPE_Y + 12], [-w, TAPE_Y + 12],
                      [-w, TAPE_Y - 12]]),
            np.array([[0.0, TAPE_Y + 12], [-4.0, TAPE_Y + 18], [4.0, TAPE_Y + 18],
                      [0.0, TAPE_Y + 12]])]
    return ring, ticks, aircraft, tape


NEAR_VERTICAL_DEG = 10.0     # within this of +-90 deg pitch the ADI folds bank into heading


def adi_bank_heading(pitch_deg: float, roll_deg: float, heading_deg: float):
    """(bank, heading) the ADI shows. At pitch +-90 deg the Euler roll and heading are one
    rotation (only heading - roll, or heading + roll at -90, is defined), so a vertical rocket's
    frames carry any roll (boost01 at lift-off: +141 deg). Within NEAR_VERTICAL_DEG of the
    vertical the shown bank fades to 0 and the heading takes up the difference, so the
    instrument stays continuous and reads wings level on the pad."""
    w = min(1.0, max(0.0, (90.0 - abs(pitch_deg)) / NEAR_VERTICAL_DEG))
    sign = 1.0 if pitch_deg >= 0.0 else -1.0
    bank = w * roll_deg
    heading = heading_deg - sign * (roll_deg - bank)
    return bank, heading % 360.0


FILL_STEP = 10.0             # display units between the fill's chords (each as wide)


def _ball_fill(y0: float, bank_deg: float):
    """The ball's sky and ground as chords of the instrument, FILL_STEP apart and as wide
    (drawn as lines a little thicker than FILL_STEP, so they tile), the sky's above the horizon line at y0 and
    the ground's below it, turned with the bank: (sky, ground) segment arrays."""
    c = y0 + FILL_STEP * (np.arange(-30, 30) + 0.5)
    c = c[np.abs(c) < RADIUS]
    seg = np.stack([np.column_stack([np.full_like(c, -300.0), c]),
                    np.column_stack([np.full_like(c, 300.0), c])], axis=1)
    seg = _rot_screen(seg, bank_deg) if len(seg) else np.zeros((0, 2, 2))
    # chords end FILL_STEP/2 inside the ring: the lines' round caps reach it
    clipped = _clip_segment_to_circle(seg[:, 0], seg[:, 1], RADIUS - 0.5 * FILL_STEP) \
        if len(seg) else seg
    ok = ~np.isnan(clipped).any(axis=(1, 2)) if len(seg) else np.zeros(0, bool)
    return clipped[ok & (c < y0)], clipped[ok & (c > y0)]


def adi_dynamic(pitch_deg: float, bank_deg: float, heading_deg: float):
    """Moving parts: horizon, pitch ladder (with labels), bank pointer, heading tape."""
    # horizon: a long line through the pitch-shifted centre, clipped to the instrument
    y0 = pitch_deg * PITCH_SCALE
    hz = _rot_screen(np.array([[[-300.0, y0], [300.0, y0]]]), bank_deg)
    horizon = _clip_segment_to_circle(hz[:, 0], hz[:, 1], RADIUS)
    # ladder: lines every 5 deg within +-30 deg of the current pitch
    base = LADDER_STEP_DEG * math.floor(pitch_deg / LADDER_STEP_DEG)
    marks = [base + k * LADDER_STEP_DEG for k in range(-6, 8)]
    marks = [m for m in marks if m != 0 and -90 <= m <= 90]
    seg, lab_pts, lab_txt = [], [], []
    for m in marks:
        half = 30.0 if m % 10 == 0 else 16.0
        yy = (pitch_deg - m) * PITCH_SCALE
        seg.append([[-half, yy], [half, yy]])
        if m % 10 == 0:
            lab_pts.append([half + 10.0, yy])
            lab_txt.append(f"{m:+.0f}")
    seg = _rot_screen(np.array(seg, float), bank_deg) if seg else np.zeros((0, 2, 2))
    ladder = _clip_segment_to_circle(seg[:, 0], seg[:, 1], RADIUS * 0.8) if len(seg) else seg
    lab = _rot_screen(np.array(lab_pts, float), bank_deg) if lab_pts else np.zeros((0, 2))
    keep = np.hypot(lab[:, 0], lab[:, 1]) < RADIUS * 0.85 if len(lab) else np.zeros(0, bool)
    # bank pointer: a triangle at the top of the sky, turning with the horizon
    ptr = _rot_screen(np.array([[0.0, -RADIUS * 0.84], [-6.0, -RADIUS * 0.72],
                                [6.0, -RADIUS * 0.72], [0.0, -RADIUS * 0.84]]), bank_deg)
    # heading tape
    hd = heading_deg % 360.0
    first = 10.0 * math.ceil((hd - TAPE_HALF_DEG) / 10.0)
    tape_ticks, tape_pts, tape_txt = [], [], []
    for k in range(9):
        mark = first + 10.0 * k
        if mark > hd + TAPE_HALF_DEG + 1e-9:
            break
        x = (mark - hd) * TAPE_SCALE
        big = int(round(mark)) % 30 == 0
        tape_ticks.append([[x, TAPE_Y + 12], [x, TAPE_Y + (2 if big else 6)]])
        if big:
            tape_pts.append([x, TAPE_Y - 3])
            tape_txt.append(f"{int(round(mark)) % 360:03d}")
    sky, ground = _ball_fill(y0, bank_deg)
    return {
        "sky": sky,
        "ground": ground,
        "horizon": horizon,
        "ladder": ladder,
        "ladder_labels": (lab[keep] if len(lab) else lab, [t for t, k in zip(lab_txt, keep) if k]),
        "bank_pointer": ptr,
        "tape_ticks": np.array(tape_ticks, float).reshape(-1, 2, 2),
        "tape_labels": (np.array(tape_pts, float).reshape(-1, 2), tape_txt),
    }


def rocket_mesh(segments: int = 16):
    """A slim launch vehicle along body +x (nose), feet-ish units like the glider: a cylinder
    of radius 0.5 from x = -4 to 2.4, a nose cone to x = 4, and four tail fins (in the body
    y and z planes, so roll shows)."""
    th = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    rad, x_tail, x_shoulder, x_nose = 0.5, -4.0, 2.4, 4.0
    ring = np.column_stack([np.cos(th), np.sin(th)]) * rad
    tail = np.column_stack([np.full(segments, x_tail), ring])
    shoulder = np.column_stack([np.full(segments, x_shoulder), ring])
    v = [tail, shoulder, [[x_nose, 0.0, 0.0]], [[x_tail, 0.0, 0.0]]]
    n = segments
    nose, base = 2 * n, 2 * n + 1
    tri = []
    for i in range(n):
        j = (i + 1) % n
        tri += [[i, j, n + j], [i, n + j, n + i],      # body
                [n + i, n + j, nose],                 # cone
                [base, j, i]]                         # base plate
    col = [[225, 225, 230]] * n + [[225, 225, 230]] * n + [[220, 40, 40], [90, 90, 90]]
    # fins: a triangle per side, root on the body from x = -4 to -2.6, tip out 0.9
    fins = []
    for d in ([0.0, 1.0], [0.0, -1.0], [1.0, 0.0], [-1.0, 0.0]):
        d = np.array(d)
        k = sum(len(p) for p in v) + len(fins) * 3
        fins.append([[x_tail, *(d * rad)], [x_tail + 1.4, *(d * rad)],
                     [x_tail, *(d * (rad + 0.9))]])
        tri += [[k, k + 1, k + 2], [k, k + 2, k + 1]]          # both faces
        col += [[70, 90, 200]] * 3
    verts = np.vstack([np.vstack([np.asarray(p, float) for p in v]), np.vstack(fins)])
    return verts, np.array(tri), np.array(col, dtype=np.uint8)
