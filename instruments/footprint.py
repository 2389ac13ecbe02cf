"""The predicted footprint: where the glider can still reach, from the latest state.

Following docs/model/reentry.md 11.2 (our choice): sweep constant Euler bank, left and right, from wings
level up to the largest bank allowed, and alpha over the fitted range 10-30 deg, each held from
the moment of prediction and flown (instruments.predictor, one numpy batch) to the scenario's end
altitude. The **footprint is the convex hull of the end points** (in an azimuthal-equidistant
plane about the current position). **Cross range** is the signed great-circle distance of an end
point from the predicted wings-level ground track at the alpha in force (right of travel
positive; docs/model/reentry.md 13.4.9 measures Case III's cross range the same way, from Case II's
track); **range** is the great-circle distance from the current position.

"The largest bank the corridor allows": a trajectory is admissible while its peak dynamic
pressure stays within the 500 psf structural limit and its load factor within 5 g (the
manoeuvre limit; schema.LOAD_FACTOR_LIMIT_G); the heating line is displayed but not used to
exclude trajectories, since the nominal entry itself crosses it at the first skip (11.2). The
bank sweep stops at the first magnitude whose wings-level-alpha trajectory is not admissible;
inadmissible end points are kept in the result but left out of the hull.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from instruments import geo
from instruments.models import LOAD_FACTOR_LIMIT_G, QBAR_LIMIT_PSF, FlightModel
from instruments.predictor import NMI_FT, Prediction, StartState, propagate

DEFAULT_BANKS_DEG = (0.0, 15.0, 30.0, 45.0, 60.0, 75.0)
DEFAULT_ALPHAS_DEG = (10.0, 15.0, 20.0, 25.0, 30.0)


@dataclass
class Footprint:
    prediction: Prediction
    alpha_deg: np.ndarray          # per trajectory
    bank_deg: np.ndarray
    admissible: np.ndarray         # bool per trajectory
    range_nmi: np.ndarray          # from the start point
    cross_range_nmi: np.ndarray    # signed, right of the wings-level track positive
    hull_lat_deg: np.ndarray       # closed polygon
    hull_lon_deg: np.ndarray
    max_bank_deg: float            # the largest bank the limits allow
    ref_index: int                 # the wings-level trajectory at the alpha in force
    max_right: int                 # index of the largest cross range to the right
    max_left: int
    nominal: Prediction | None = None   # the predicted landing (commands in force + schedule)

    @property
    def end_lat_deg(self):
        return np.degrees(self.prediction.lat_end_rad)

    @property
    def end_lon_deg(self):
        return np.degrees(self.prediction.lon_end_rad)


def sweep_grid(alpha_in_force_deg: float, banks_deg=DEFAULT_BANKS_DEG,
               alphas_deg=DEFAULT_ALPHAS_DEG):
    """(alpha, bank) pairs: every alpha (plus the one in force) times 0 and +-each bank."""
    alphas = sorted(set(float(a) for a in alphas_deg) | {round(float(alpha_in_force_deg), 6)})
    mags = sorted(set(abs(float(b)) for b in banks_deg))
    banks = [0.0] + [s * m for m in mags if m > 0 for s in (1.0, -1.0)]
    a = np.repeat(alphas, len(banks))
    b = np.tile(banks, len(alphas))
    return a, b


def compute(model: FlightModel, start: StartState, *, end_alt_ft: float = 100_000.0,
            banks_deg=DEFAULT_BANKS_DEG, alphas_deg=DEFAULT_ALPHAS_DEG, dt_s: float = 5.0,
            grid=None, nominal: bool = False, schedule=(), events_seen=()) -> Footprint:
    """Fly the sweep in one batch. With `nominal`, trajectory 0 of the batch is the predicted
    landing: the commands in force and then `schedule` (the rest of the scenario's commands);
    it is not part of the footprint's hull (`Footprint.nominal`)."""
    alpha_c = math.degrees(start.alpha_cmd_rad)
    a_deg, b_deg = grid if grid is not None else sweep_grid(alpha_c, banks_deg, alphas_deg)
    a_deg, b_deg = np.asarray(a_deg, float), np.asarray(b_deg, float)
    a_all, b_all = np.radians(a_deg), np.radians(b_deg)
    off = 0
    mask = None
    if nominal:
        a_all = np.concatenate([[start.alpha_cmd_rad], a_all])
        b_all = np.concatenate([[start.bank_cmd_rad], b_all])
        mask = np.zeros(a_all.shape, bool)
        mask[0] = True
        off = 1
    pred_all = propagate(model, start, a_all, b_all, np.full(a_all.shape, start.beta_cmd_rad),
                         end_alt_ft=end_alt_ft, dt_s=dt_s, schedule=schedule if nominal else (),
                         events_seen=events_seen, schedule_mask=mask)
    pred = pred_all.subset(slice(off, None))
    rng = pred.range_nmi(model.radius_ft)
    # reference: wings level at the alpha in force (or the nearest alpha of the grid)
    wl = np.where(b_deg == 0.0)[0]
    ref = int(wl[np.argmin(np.abs(a_deg[wl] - alpha_c))]) if wl.size else 0
    _t, _h, _v, tlat, tlon = pred.track(ref)
    xr = geo.signed_cross_range(tlat, tlon, pred.lat_end_rad, pred.lon_end_rad)
    xr_nmi = xr * model.radius_ft / NMI_FT
    ok_limits = ((pred.peak_qbar <= QBAR_LIMIT_PSF) & (pred.peak_load_g <= LOAD_FACTOR_LIMIT_G)
                 & (pred.reason == 1))
    # the largest bank magnitude whose trajectory at the reference alpha is admissible
    mags = sorted(set(np.abs(b_deg).tolist()))
    max_bank = 0.0
    a_ref = a_deg[ref]
    for m in mags:
        sel = (np.abs(b_deg) == m) & (a_deg == a_ref)
        if sel.any() and ok_limits[sel].all():
            max_bank = m
        else:
            break
    admissible = ok_limits & (np.abs(b_deg) <= max_bank + 1e-9)
    idx = np.where(admissible)[0]
    if idx.size < 3:
        idx = np.where(pred.reason == 1)[0]
    x, y = geo.local_xy(start.lat_rad, start.lon_rad, pred.lat_end_rad[idx], pred.lon_end_rad[idx])
    hull = idx[geo.convex_hull(np.column_stack([x, y]))] if idx.size else idx
    hull = np.append(hull, hull[:1])
    cand = np.where(admissible)[0] if admissible.any() else np.arange(len(a_deg))
    right = int(cand[np.argmax(xr_nmi[cand])])
    left = int(cand[np.argmin(xr_nmi[cand])])
    return Footprint(pred, a_deg, b_deg, admissible, rng, xr_nmi,
                     np.degrees(pred.lat_end_rad[hull]), np.degrees(pred.lon_end_rad[hull]),
                     max_bank, ref, right, left,
                     pred_all.subset(slice(0, 1)) if nominal else None)


def cross_range_by_bank(model: FlightModel, start: StartState, banks_deg, *,
                        end_alt_ft: float = 100_000.0, dt_s: float = 5.0):
    """Range and cross range (n.mi.) at the alpha in force for each (right) bank of a list;
    the first entry must be 0 (the reference track)."""
    banks = np.asarray(banks_deg, float)
    a = np.full(banks.shape, math.degrees(start.alpha_cmd_rad))
    fp = compute(model, start, end_alt_ft=end_alt_ft, dt_s=dt_s, grid=(a, banks))
    return fp.range_nmi, fp.cross_range_nmi, fp
