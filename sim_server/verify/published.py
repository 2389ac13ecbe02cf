"""The report's published numbers (docs/model/reentry.md 9), as transcribed, with readings applied.

Keys: h_ft, v_ft_s (|V_E|, relative), gamma_deg, t_s, heat (BTU/ft^2 s), qbar_psf, lon_deg,
lat_deg, heading_deg (psi_T), range_nmi. `SUSPECT` marks cells that the specification calls
reconstructed, misprinted or hand-calculated: they are reported, not failed.
"""
from __future__ import annotations

TABLE_5_1 = {
    "case1": {
        "min": {"h_ft": 206_677, "v_ft_s": 22_082, "gamma_deg": -0.0034, "t_s": 185, "heat": 228, "qbar_psf": 91.2},
        "max": {"h_ft": 276_236, "v_ft_s": 21_442, "gamma_deg": 0.0046, "t_s": 390, "qbar_psf": 4.5},
        "end": {"h_ft": 100_184, "v_ft_s": 2_033, "gamma_deg": -3.86, "lon_deg": 122.53, "lat_deg": 0.0,
                "heading_deg": 90.00, "t_s": 3_035, "range_nmi": 7_330},
    },
    "case2": {
        "min": {"h_ft": 207_337, "v_ft_s": 22_385, "gamma_deg": 0.0597, "t_s": 185, "heat": 240, "qbar_psf": 91.1},
        "max": {"h_ft": 276_312, "v_ft_s": 21_442, "gamma_deg": -0.0213, "t_s": 390, "qbar_psf": 4.5},
        "end": {"h_ft": 100_148, "v_ft_s": 2_005, "gamma_deg": -3.65, "lon_deg": 113.66, "lat_deg": -33.66,
                "heading_deg": 117.00, "t_s": 3_065, "range_nmi": 7_450},
    },
    "case3": {
        "min": {"h_ft": 207_337, "v_ft_s": 22_385, "gamma_deg": 0.0597, "t_s": 185, "heat": 240, "qbar_psf": 91.1},
        "max": {"h_ft": 252_278, "v_ft_s": 21_635, "gamma_deg": 0.0083, "t_s": 366, "qbar_psf": 12.7},
        "end": {"h_ft": 100_032, "v_ft_s": 2_464, "gamma_deg": -4.03, "lon_deg": 49.17, "lat_deg": -31.11,
                "heading_deg": 350.29, "t_s": 2_146, "range_nmi": 4_607},
    },
}

# Table 6.1 (simplifications of Case III), with the 5->9 OCR readings of docs/model/reentry.md 9.3.
TABLE_6_1 = {
    "s1": {
        "min": {"h_ft": 207_291, "v_ft_s": 22_385, "gamma_deg": 0.0583, "t_s": 185, "qbar_psf": 91.3, "heat": 239},
        "max": {"h_ft": 252_236, "v_ft_s": 21_639, "gamma_deg": 0.0090, "t_s": 366, "qbar_psf": 12.7},
        "end": {"h_ft": 100_039, "v_ft_s": 2_463, "gamma_deg": -4.04, "t_s": 2_146, "heading_deg": 350.27,
                "lon_deg": 49.17, "lat_deg": -31.11, "range_nmi": 4_607},
    },
    "s2": {
        "min": {"h_ft": 207_326, "v_ft_s": 22_385, "gamma_deg": 0.0584, "t_s": 185, "qbar_psf": 91.2, "heat": 239},
        "max": {"h_ft": 251_912, "v_ft_s": 21_634, "gamma_deg": 0.0167, "t_s": 366, "qbar_psf": 12.9},
        "end": {"h_ft": 100_559, "v_ft_s": 2_440, "gamma_deg": -4.50, "t_s": 2_146, "heading_deg": 350.05,
                "lon_deg": 49.18, "lat_deg": -31.12, "range_nmi": 4_607},
    },
    "s3": {
        "min": {"h_ft": 208_140, "v_ft_s": 22_396, "gamma_deg": 0.0540, "t_s": 185, "qbar_psf": 88.2, "heat": 234},
        "max": {"h_ft": 253_246, "v_ft_s": 21_655, "gamma_deg": -0.0057, "t_s": 371, "qbar_psf": 12.2},
        "end": {"h_ft": 100_065, "v_ft_s": 2_398, "gamma_deg": -4.94, "t_s": 2_196, "heading_deg": 352.32,
                "lon_deg": 50.33, "lat_deg": -32.51, "range_nmi": 4_690},
    },
    "s4": {
        "min": {"h_ft": 209_632, "v_ft_s": 23_590, "gamma_deg": 0.0803, "t_s": 180, "qbar_psf": 91.8, "heat": 267},
        "max": {"h_ft": 256_923, "v_ft_s": 22_933, "gamma_deg": 0.0065, "t_s": 361, "qbar_psf": 11.7},
        "end": {"h_ft": 100_219, "v_ft_s": 2_576, "gamma_deg": -4.09, "t_s": 2_261, "heading_deg": 352.15,
                "lon_deg": 54.72, "lat_deg": -37.29, "range_nmi": 5_060},
    },
    "s5": {
        "min": {"h_ft": 200_283, "v_ft_s": 22_356, "gamma_deg": -0.126, "t_s": 170, "qbar_psf": 122.5, "heat": 269},
        "max": {"h_ft": 253_049, "v_ft_s": 21_516, "gamma_deg": 0.0083, "t_s": 336, "qbar_psf": 12.1},
        "end": {"h_ft": 100_526, "v_ft_s": 2_589, "gamma_deg": -3.35, "t_s": 2_001, "heading_deg": 344.6,
                "lon_deg": 44.70, "lat_deg": -25.30, "range_nmi": 4_190},
    },
    "s6": {
        "min": {"h_ft": 153_169, "v_ft_s": 21_494, "gamma_deg": 0.1374, "t_s": 100, "qbar_psf": 834.0, "heat": 547},
        "max": {"h_ft": 274_648, "v_ft_s": 19_689, "gamma_deg": 0.0059, "t_s": 203, "qbar_psf": 4.1},
        "end": {"h_ft": 100_679, "v_ft_s": 2_893, "gamma_deg": -8.31, "t_s": 1_191, "heading_deg": 329.13,
                "lon_deg": 19.74, "lat_deg": 2.80, "range_nmi": 2_260},
    },
}

# Table 5.2: deltas from III (P1-P3) and from III-S1 (P4-P6).
TABLE_5_2 = {
    "p1": {"max": {"h_ft": 5_920, "v_ft_s": -36, "t_s": 5, "qbar_psf": -2.9},
           "end": {"v_ft_s": -105, "gamma_deg": -0.20, "lon_deg": 0.10, "lat_deg": 0.47, "heading_deg": 0.45,
                   "t_s": -15, "range_nmi": -17}},
    "p4": {"max": {"h_ft": -6_125, "v_ft_s": 53, "t_s": -5, "qbar_psf": 3.8}},
    "p2": {"max": {"h_ft": -1_115, "v_ft_s": -6, "t_s": 0, "qbar_psf": 0.6},
           "end": {"v_ft_s": 80, "gamma_deg": 0.48, "lon_deg": -1.06, "lat_deg": 1.01, "heading_deg": 0.22,
                   "t_s": -40, "range_nmi": -81}},
    "p5": {"max": {"h_ft": 1_085, "v_ft_s": 6, "t_s": 0, "qbar_psf": -0.6}},
    "p3": {"max": {"h_ft": -403, "v_ft_s": -2, "t_s": 0, "qbar_psf": 0.2},
           "end": {"v_ft_s": 70, "gamma_deg": 0.35, "lon_deg": -0.32, "lat_deg": 0.26, "heading_deg": -2.54,
                   "t_s": -15, "range_nmi": -64}},
    "p6": {"max": {"h_ft": 398, "v_ft_s": 2, "t_s": 0, "qbar_psf": -0.2}},
}

# Table 6.2: short-period response to the 185 s roll step (value, time s).
TABLE_6_2 = {
    "case3": {"alpha_min": (14.89, 189), "alpha_max": (16.13, 196), "beta_max": (2.36, 190),
              "beta_min": (-1.50, 200), "p_max": (5.96, 189)},
    "s1": {"alpha_min": (14.87, 189), "alpha_max": (16.11, 196), "beta_max": (2.36, 190),
           "beta_min": (-1.50, 200), "p_max": (5.95, 189)},
    "s2": {"alpha_min": (14.67, 190), "alpha_max": (15.56, 197), "beta_max": (2.19, 190),
           "beta_min": (-1.58, 200), "p_max": (5.96, 189)},
    "s3": {"alpha_min": (14.67, 190), "alpha_max": (15.56, 197), "beta_max": (2.19, 190),
           "beta_min": (-1.58, 200), "p_max": (5.96, 189)},
    "s4": {"alpha_min": (14.90, 189), "alpha_max": (16.13, 196), "beta_max": (2.37, 190),
           "beta_min": (-1.50, 200), "p_max": (5.96, 189)},
    "s5": {"alpha_min": (14.90, 189), "alpha_max": (16.13, 196), "beta_max": (2.36, 190),
           "beta_min": (-1.50, 200), "p_max": (5.95, 189)},
    "s6": {"alpha_min": (14.91, 189), "alpha_max": (16.15, 196), "beta_max": (2.39, 190),
           "beta_min": (-1.49, 200), "p_max": (5.95, 189)},
}

# Cells the specification marks as reconstructed, misprinted or hand-calculated
# (docs/model/reentry.md 9.1-9.4, 13.3): (table key, row, column) -> reason.
SUSPECT = {
    ("case1", "end", "range_nmi"): "hand-calculated; Eq. 5.10 from the printed lat/lon gives 7,342 (note c)",
    ("case2", "max", "h_ft"): "note (a): reproduction 276,871, possibly 276,812",
    ("case2", "max", "v_ft_s"): "note (b): copied from Case I in the original (about 21,712)",
    ("case1", "min", "heat"): "heating K fitted to II/III; I is 2 % off in any reading (7)",
    ("s3", "min", "h_ft"): "read 206,140 -> 208,140 (note f)",
    ("s3", "end", "range_nmi"): "Eq. 5.10 gives 4,710 (note j)",
    ("s4", "min", "v_ft_s"): "reconstructed from qbar (note h)",
    ("s4", "end", "t_s"): "printed 2,261 may be 2,281 (6<->8)",
    ("s5", "min", "h_ft"): "reconstructed from '200,2183' (note g)",
    ("s5", "min", "heat"): "S5 heating unexplained (13.3.5)",
    ("s6", "min", "heat"): "S6 heating unexplained (13.3.5)",
    ("s6", "max", "v_ft_s"): "reproduction 19,859",
    ("s6", "end", "v_ft_s"): "printed 2,893 (2,853?)",
    ("s6", "end", "heading_deg"): "reproduction 325.18",
    ("s6", "end", "lat_deg"): "sign: Eq. 5.10 with the printed range needs -2.80 (note i)",
    ("s6", "end", "range_nmi"): "hand-calculated; Eq. 5.10 gives 1,978 for lat +2.80 (note i)",
    ("p1", "end", "lon_deg"): "sign illegible",
    ("p3", "end", "range_nmi"): "Eq. 5.10 on the table's own deltas gives -23 (note e)",
    ("p4", "max", "v_ft_s"): "possibly OCR 3->5 (note d)",
}

# Cells where an independent reproduction of the report's model, written from the report alone
# (12-state RK4 on the report's step grid), gives the same value as ours to the printed digit
# and the report prints another: the printed number is the report's own (a misprint, or what
# its program did), not a miss of ours to tune away. Such a cell is *reported* only while ours
# still equals the reproduction to the printed digit; any other value is judged by the bar, so
# a real miss still fails. Evidence: docs/validation/seed.md ("Reported: the report's own
# numbers"). (table key, row, column) -> (reproduction value, printed decimals).
REPRODUCED = {
    ("s4", "max", "v_ft_s"): (22_913.0, 0),          # printed 22,933
    ("s6", "min", "gamma_deg"): (0.1565, 4),         # printed 0.1374
    ("s6", "t62", "beta_max"): (2.35, 2),            # printed 2.39
}

# S1 as read here ("drop Vdot_er") barely moves the trajectory: the first maximum by -10 ft, not
# the printed -42 ft (docs/model/reentry.md 13.4.11). Its cells are reported, not failed.
for _row, _cells in TABLE_6_1["s1"].items():
    for _key in _cells:
        SUSPECT.setdefault(("s1", _row, _key), "S1 reading moves the first max -10 ft, not -42 (13.4.11)")
for _key in TABLE_6_2["s1"]:
    SUSPECT.setdefault(("s1", "t62", _key), "S1 reading moves the first max -10 ft, not -42 (13.4.11)")
