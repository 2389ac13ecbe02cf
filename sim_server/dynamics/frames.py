"""Frames and attitude parameterisations (docs/model/reentry.md 2, Eqs. 3.22-3.32).

Matrices are row-major 9-tuples `C_a_from_b` that map components in frame b to frame a:
`v_a = C_a_from_b @ v_b`. Quaternions are scalar-first `(q0, q1, q2, q3)` and describe the
rotation that takes frame-a components to body components, i.e. `C_body_from_a(q)`.
These helpers are for set-up and outputs; the derivative functions inline what they need.
"""
from __future__ import annotations

import math

from sim_server.kernel.mathfns import fmod

Mat3 = tuple[float, float, float, float, float, float, float, float, float]
Quat = tuple[float, float, float, float]


def mat_mul(a: Mat3, b: Mat3) -> Mat3:
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6],
        a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
        a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6],
        a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )


def mat_t(a: Mat3) -> Mat3:
    return (a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8])


def mat_vec(a: Mat3, v) -> tuple[float, float, float]:
    return (
        a[0] * v[0] + a[1] * v[1] + a[2] * v[2],
        a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
        a[6] * v[0] + a[7] * v[1] + a[8] * v[2],
    )


def rot_x(a: float) -> Mat3:
    c, s = math.cos(a), math.sin(a)
    return (1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c)


def rot_y(a: float) -> Mat3:
    c, s = math.cos(a), math.sin(a)
    return (c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)


def rot_z(a: float) -> Mat3:
    c, s = math.cos(a), math.sin(a)
    return (c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)


def C_ned_from_ecef_spherical(lat_rad: float, lon_rad: float) -> Mat3:
    """L_ES/E = Ry(-90 deg) Ry(-lat) Rz(lon) for geocentric latitude (docs/model/reentry.md 2)."""
    sl, cl = math.sin(lat_rad), math.cos(lat_rad)
    so, co = math.sin(lon_rad), math.cos(lon_rad)
    return (-sl * co, -sl * so, cl, -so, co, 0.0, -cl * co, -cl * so, -sl)


def C_body_from_ned_euler(phi_rad: float, theta_rad: float, psi_rad: float) -> Mat3:
    """L_B/ES = Rx(phi) Ry(theta) Rz(psi) (Eq. 3.28): 3-2-1 Euler angles."""
    return mat_mul(rot_x(phi_rad), mat_mul(rot_y(theta_rad), rot_z(psi_rad)))


def C_body_from_wind(alpha_rad: float, beta_rad: float) -> Mat3:
    """L_B/W = Ry(alpha) Rz(-beta)."""
    return mat_mul(rot_y(alpha_rad), rot_z(-beta_rad))


def euler_from_C_body_from_ned(c: Mat3) -> tuple[float, float, float]:
    """(phi, theta, psi) from L_B/ES (Eqs. 3.59-3.64, the regular set); psi in (-pi, pi]."""
    s = -c[2]
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    return math.atan2(c[5], c[8]), math.asin(s), math.atan2(c[1], c[0])


def quat_from_C(c: Mat3) -> Quat:
    """Scalar-first quaternion of a rotation matrix (Shepperd's method, largest pivot)."""
    t = c[0] + c[4] + c[8]
    if t >= c[0] and t >= c[4] and t >= c[8]:
        q0 = 0.5 * math.sqrt(1.0 + t)
        f = 0.25 / q0
        q = (q0, (c[5] - c[7]) * f, (c[6] - c[2]) * f, (c[1] - c[3]) * f)
    elif c[0] >= c[4] and c[0] >= c[8]:
        q1 = 0.5 * math.sqrt(1.0 + 2.0 * c[0] - t)
        f = 0.25 / q1
        q = ((c[5] - c[7]) * f, q1, (c[1] + c[3]) * f, (c[6] + c[2]) * f)
    elif c[4] >= c[8]:
        q2 = 0.5 * math.sqrt(1.0 + 2.0 * c[4] - t)
        f = 0.25 / q2
        q = ((c[6] - c[2]) * f, (c[1] + c[3]) * f, q2, (c[5] + c[7]) * f)
    else:
        q3 = 0.5 * math.sqrt(1.0 + 2.0 * c[8] - t)
        f = 0.25 / q3
        q = ((c[1] - c[3]) * f, (c[6] + c[2]) * f, (c[5] + c[7]) * f, q3)
    if q[0] < 0.0:
        q = (-q[0], -q[1], -q[2], -q[3])
    return q


def C_from_quat(q: Quat) -> Mat3:
    """C_body_from_a of a scalar-first quaternion (the inverse of quat_from_C)."""
    q0, q1, q2, q3 = q
    return (
        q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3, 2.0 * (q1 * q2 + q0 * q3), 2.0 * (q1 * q3 - q0 * q2),
        2.0 * (q1 * q2 - q0 * q3), q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3, 2.0 * (q2 * q3 + q0 * q1),
        2.0 * (q1 * q3 + q0 * q2), 2.0 * (q2 * q3 - q0 * q1), q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3,
    )


def ned_rows_eci(x, y, rxy, slat, clat):
    """(cos lon, sin lon, the N, E, D rows of C_ned_from_eci) at ECI position (x, y, .) with
    rxy = sqrt(x^2 + y^2) and latitude (slat, clat); E has no z component. On the axis
    (rxy = 0) the longitude is taken as 0."""
    if rxy > 0.0:
        clon = x / rxy
        slon = y / rxy
    else:
        clon, slon = 1.0, 0.0
    return (clon, slon, -slat * clon, -slat * slon, clat, -slon, clon,
            -clat * clon, -clat * slon, -slat)


def quat_rates(q0, q1, q2, q3, p, q, r):
    """d/dt of the scalar-first quaternion of C_body_from_a with body rates (p, q, r) rad/s."""
    return (-0.5 * (p * q1 + q * q2 + r * q3),
            0.5 * (p * q0 + r * q2 - q * q3),
            0.5 * (q * q0 - r * q1 + p * q3),
            0.5 * (r * q0 + q * q1 - p * q2))


def wrap_pi(a: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    a = fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def wrap_2pi(a: float) -> float:
    """Angle wrapped to [0, 2 pi)."""
    a = math.fmod(a, 2.0 * math.pi)
    return a + 2.0 * math.pi if a < 0.0 else a
