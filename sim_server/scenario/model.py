"""The scenario as the core sees it: plain frozen dataclasses, SI-free report units.

Every quantity is stored in the unit its name ends with (ft, s, rad, ...). The TOML loader
(`sim_server.scenario.loader`) is the only place that converts from what a user wrote; the
dynamics never see a unit string.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

FORMULATIONS = ("production", "report_12state")
SHAPES = ("sphere", "wgs84")
GRAVITY_MODELS = ("inverse_square", "constant", "j2", "j2_j6", "none")  # none: check solutions
ATMOSPHERES = ("navtradevcen_1962", "us76", "ussa62_isothermal_180k", "vacuum")  # vacuum: check solutions
WIND_MODELS = ("none", "navtradevcen_1962", "constant", "profile")
# Table 6.1 simplifications, by name (reentry-model.md 8.4).
SIMPLIFICATIONS = (
    "s1_drop_ver_dot",            # drop Vdot_er from Eq. 3.73 (S1)
    "s2_drop_transport_ver",      # also drop w_B/ES x V_er: (Vdot_a)_B = (Vdot)_B (S2)
    "s5_omega_e_equals_omega",    # Omega dropped from the angular equations only (S5)
    "s6_omega_bes_equals_omega",  # w_B/ES = w in the Euler rates and step 8 (S6)
)
COMMAND_KINDS = ("alpha", "beta", "bank", "mode", "abort")
COMMAND_OPS = ("set", "step", "ramp")
GUIDANCE_MODES = ("manual", "gamma_hold")
EVENT_NAMES = ("first_altitude_minimum", "first_altitude_maximum")


@dataclass(frozen=True)
class WindModel:
    kind: str = "none"
    # constant: wind velocity (the air's motion) in NED, ft/s
    constant_ned_ft_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # profile: (altitude_ft, north_ft_s, east_ft_s, down_ft_s) points, ascending altitude,
    # linear in between and held beyond the ends
    profile: tuple[tuple[float, float, float, float], ...] = ()


@dataclass(frozen=True)
class ModelOptions:
    formulation: str = "production"
    shape: str = "sphere"
    radius_ft: float = 20_860_000.0          # sphere radius R0 (reentry-model.md 3.1)
    rotation: bool = True
    rotation_rate_rad_s: float = 7.292e-5    # App. D value (reentry-model.md 13.4.3)
    gravity: str = "inverse_square"
    g0_ft_s2: float = 32.17                  # g at r = R0 for inverse_square
    g_constant_ft_s2: float = 31.2643        # for gravity = constant (S3, Eq. 6.5)
    gm_ft3_s2: float | None = None           # None: g0 R0^2 for the sphere
    atmosphere: str = "navtradevcen_1962"
    wind: WindModel = field(default_factory=WindModel)
    omit_transport_vertical: bool = False    # reentry-model.md 13.2
    simplifications: tuple[str, ...] = ()

    @property
    def omega_rad_s(self) -> float:
        return self.rotation_rate_rad_s if self.rotation else 0.0

    @property
    def mu_ft3_s2(self) -> float:
        if self.gm_ft3_s2 is not None:
            return self.gm_ft3_s2
        return self.g0_ft_s2 * self.radius_ft * self.radius_ft


@dataclass(frozen=True)
class GliderVehicle:
    """The NAVTRADEVCEN 801A study glider (reentry-model.md 5): trimmed C_X, C_Z, no moments."""
    name: str = "navtradevcen_glider"
    wing_loading_psf: float = 23.6
    gx: float = -0.66    # (Iy - Iz)/Ix
    gy: float = 0.94     # (Iz - Ix)/Iy
    gz: float = -0.74    # (Ix - Iy)/Iz
    nose_radius_ft: float = 0.5
    cx: float = -0.025                    # Eq. 5.3
    cz0: float = 0.0325                   # Eq. 5.4: C_Z = cz0 - (cz1 + cz1m/M) a - (cz2 + cz2m/M) a|a|
    cz1: float = 0.401
    cz1m: float = 2.063
    cz2: float = 1.166
    cz2m: float = -2.298
    mach_floor: float = 2.0               # coefficients held below this Mach (13.4.12)
    heating_k: float = 2.50e-8            # Q = K sqrt(rho/R_N) V^3 (reentry-model.md 7)
    # Placeholder absolute values (labelled as such, reentry-model.md 5): keep W/S = 23.6.
    ref_area_ft2: float = 330.0
    weight_lb: float = 7788.0


@dataclass(frozen=True)
class Controller:
    """Ideal three-axis alpha/beta/bank controller (reentry-model.md 6, Eqs. 4.39-4.41)."""
    wn_rad_s: float = 0.3
    zeta: float = 0.7
    enabled: bool = True     # off: torque-free body (App. D.3.2 check solution 1)


@dataclass(frozen=True)
class InitialState:
    """Initial condition in the report's terms (App. D.3)."""
    altitude_ft: float = 300_000.0
    speed_ft_s: float = 24_000.0
    speed_kind: str = "inertial"          # inertial | relative
    gamma_rad: float = 0.0                # relative flight-path angle
    latitude_rad: float = 0.0
    longitude_rad: float = 0.0
    heading_rad: float = 0.0              # psi_T of the relative velocity
    alpha_rad: float = 0.0
    beta_rad: float = 0.0
    bank_rad: float = 0.0
    body_rates_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rates_frame: str = "inertial"         # inertial | earth


@dataclass(frozen=True)
class ScheduledCommand:
    """One entry of a command schedule. Exactly one of at_sim_time_s / at_event is set."""
    kind: str                             # alpha | beta | bank | mode | abort
    op: str = "set"                       # set | step | ramp
    value_rad: float = 0.0
    rate_rad_s: float = 0.0
    mode: str = ""                        # for kind = mode
    at_sim_time_s: float | None = None
    at_event: str | None = None           # e.g. first_altitude_minimum
    origin: str = "scenario"


@dataclass(frozen=True)
class StopConditions:
    altitude_below_ft: float | None = 100_000.0
    time_s: float | None = None
    max_time_s: float = 20_000.0          # safety net


@dataclass(frozen=True)
class Integration:
    dt_s: float = 0.01
    frame_rate_hz: float = 100.0
    # Optional finer step inside a window (the report's grid: 5 s, 1 s for 185-206 s).
    fine_dt_s: float | None = None
    fine_from_s: float | None = None
    fine_to_s: float | None = None


@dataclass(frozen=True)
class Scenario:
    name: str
    title: str = ""
    description: str = ""
    model: ModelOptions = field(default_factory=ModelOptions)
    vehicle: GliderVehicle = field(default_factory=GliderVehicle)
    controller: Controller = field(default_factory=Controller)
    initial: InitialState = field(default_factory=InitialState)
    commands: tuple[ScheduledCommand, ...] = ()
    stop: StopConditions = field(default_factory=StopConditions)
    integration: Integration = field(default_factory=Integration)
    source_text: str = ""                 # the TOML text it came from (recorded in sessions)
    source_path: str = ""

    def with_changes(self, **kw) -> "Scenario":
        return replace(self, **kw)
