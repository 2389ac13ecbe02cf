"""The wire protocol: the single source of key expressions, field names, units and versions.

The server, the consoles, the panel and replay import this module; `docs/protocol.md` is
generated from it (`python -m sim_server.schema > docs/protocol.md`, checked by a test).
All payloads are msgpack maps carrying "v" (the schema version).
"""
from __future__ import annotations

SCHEMA_VERSION = 1
KEY_PREFIX = "udoftt"
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
# the `vehicle` of a status and a session header: which stepping core flies it
VEHICLE_GLIDER = "navtradevcen_1962"       # re-entry glider (docs/model/reentry.md)
VEHICLE_BOOST = "martinsen_1968"           # boost to orbit (docs/model/boost.md)
VEHICLE_MISSION = "mission"                # boost, orbit, de-orbit, re-entry (docs/model/missions.md)

# key expression suffix -> (direction, content)
KEYS = {
    "state": ("server ->", "a state frame (STATE_FIELDS), every frame up to 1,000 frames per wall "
                           "second, decimated above that (`every`)"),
    "events": ("server ->", "EVENT_KINDS: altitude extrema, limit crossings, commands applied, "
                            "pause/resume/reset, clock slips, end of scenario"),
    "stats": ("server ->", "1 Hz: STATS_FIELDS"),
    "cmd": ("-> server", "pilot commands (COMMAND_FIELDS); a query's reply is the ack, a put's ack "
                         "goes to `ack`"),
    "cmd/<name>": ("-> server", "as `cmd`, from the authenticated identity <name>: the access "
                                "control lets an identity use only its own key, and the server "
                                "records <name> as the origin (docs/remote-operation.md)"),
    "ack": ("server ->", "acks (ACK_FIELDS) for commands that arrived as puts"),
    "control": ("-> server", "query: CONTROL_OPS; the reply is the result"),
    "control/<name>": ("-> server", "as `control`, from the authenticated identity <name>"),
    "status": ("queryable", "STATUS_FIELDS"),
    "alive/**": ("liveliness", "tokens: `alive/server` and `alive/client/<origin>`; clients are "
                               "counted from them"),
}


def key(sim_id: str, suffix: str) -> str:
    return f"{KEY_PREFIX}/{sim_id}/{suffix}"


# name -> (unit or type, meaning). Angles are degrees on the wire (the edge says so).
STATE_FIELDS = {
    "type": ("str", "`state`, the first key: the frame's packed bytes are also the session "
                    "file's state record"),
    "v": ("int", "schema version"),
    "sim_id": ("str", "server id"),
    "scenario": ("str", "scenario name"),
    "epoch": ("int", "increments on reset and restore; a frame is identified by (epoch, frame)"),
    "frame": ("int", "frames since the epoch's start"),
    "t_s": ("s", "sim time, frame * steps_per_frame * dt from integers"),
    "wall_time_s": ("s", "server wall clock (UNIX time) when the frame was served: read as "
                    "its step starts (under a millisecond before it is published)"),
    "speed": ("x or 'max'", "speed factor in force"),
    "every": ("int", "publishing decimation: every n-th frame is sent"),
    "run_state": ("str", "running | paused | ended"),
    "guidance_mode": ("str", "manual | gamma_hold"),
    "alt_ft": ("ft", "altitude above the reference surface"),
    "lat_deg": ("deg", "latitude (geocentric on the sphere)"),
    "lon_deg": ("deg", "earth-fixed longitude, -180..180"),
    "pos_eci_ft": ("ft[3]", "inertial position (ECI = earth-fixed at t = 0)"),
    "pos_ecef_ft": ("ft[3]", "earth-fixed position"),
    "v_inertial_ft_s": ("ft/s", "inertial speed"),
    "v_rel_ft_s": ("ft/s", "earth-relative speed |V_E|"),
    "v_air_ft_s": ("ft/s", "air-relative speed"),
    "v_north_ft_s": ("ft/s", "earth-relative velocity, north"),
    "v_east_ft_s": ("ft/s", "earth-relative velocity, east"),
    "v_down_ft_s": ("ft/s", "earth-relative velocity, down"),
    "gamma_deg": ("deg", "relative flight-path angle"),
    "heading_deg": ("deg", "ground-track heading psi_T, 0..360"),
    "mach": ("-", "Mach number"),
    "alpha_deg": ("deg", "angle of attack"),
    "beta_deg": ("deg", "sideslip"),
    "bank_deg": ("deg", "bank: the Euler roll the report commands"),
    "mu_deg": ("deg", "velocity (wind-axis) bank"),
    "roll_deg": ("deg", "Euler roll of body from NED"),
    "pitch_deg": ("deg", "Euler pitch from the horizontal"),
    "yaw_deg": ("deg", "Euler heading, 0..360"),
    "quat_body_from_ned": ("[4]", "scalar-first quaternion of C_body_from_ned"),
    "alpha_dot_deg_s": ("deg/s", "alpha rate from the relative-wind kinematics"),
    "beta_dot_deg_s": ("deg/s", "beta rate from the relative-wind kinematics"),
    "bank_dot_deg_s": ("deg/s", "Euler roll rate"),
    "p_deg_s": ("deg/s", "inertial body rate p"), "q_deg_s": ("deg/s", "inertial body rate q"),
    "r_deg_s": ("deg/s", "inertial body rate r"),
    "p_rel_deg_s": ("deg/s", "earth-relative body rate p"),
    "q_rel_deg_s": ("deg/s", "earth-relative body rate q"),
    "r_rel_deg_s": ("deg/s", "earth-relative body rate r"),
    "rho_slug_ft3": ("slug/ft^3", "air density"),
    "sound_speed_ft_s": ("ft/s", "speed of sound"),
    "qbar_psf": ("lbf/ft^2", "dynamic pressure"),
    "heat_btu_ft2_s": ("BTU/ft^2/s", "stagnation-point heating rate"),
    "heat_load_btu_ft2": ("BTU/ft^2", "integrated heat load"),
    "n_x_g": ("g", "aerodynamic load factor, body x"), "n_y_g": ("g", "body y"),
    "n_z_g": ("g", "body z"), "load_factor_g": ("g", "total aerodynamic load factor"),
    "cl": ("-", "lift coefficient"), "cd": ("-", "drag coefficient"),
    "lift_over_drag": ("-", "L/D"),
    "lift_per_weight": ("-", "lift / weight"), "drag_per_weight": ("-", "drag / weight"),
    "alpha_cmd_deg": ("deg", "alpha command in force"),
    "beta_cmd_deg": ("deg", "beta command in force"),
    "bank_cmd_deg": ("deg", "bank command in force"),
    "last_command": ("map|nil", "the last command applied: id, origin, frame, kind"),
    "range_nmi": ("n.mi.", "great-circle range flown from the start"),
}

# what a boost's state frame carries besides the shared fields above (t_s, frame, epoch,
# alt_ft, lat_deg (geodetic), lon_deg, pos_eci_ft, pos_ecef_ft, v_*, gamma_deg, mach, qbar_psf,
# alpha_deg, the Euler angles, quat_body_from_ned, the commands, guidance_mode, range_nmi)
BOOST_STATE_FIELDS = {
    "r_ft": ("ft", "geocentric radius"),
    "thrust_lb": ("lbf", "thrust"), "weight_lb": ("lbf", "weight (mass * g0)"),
    "mass_slug": ("slug", "mass"),
    "stage": ("int", "burning stage, 1..3"),
    "phase": ("str", "vertical_rise | tilt | gravity_turn | vgo_steering | cutoff"),
    "theta_from_vertical_deg": ("deg", "thrust axis from the geocentric vertical"),
    "gamma_from_vertical_deg": ("deg", "relative wind from the geocentric vertical"),
    "alpha_total_deg": ("deg", "total angle of attack"),
    "vgo_ft_s": ("ft/s", "|V_go|, velocity to be gained (nil before the perigee radius)"),
    "delta_theta_deg": ("deg", "pitch nozzle deflection"),
    "delta_psi_deg": ("deg", "yaw nozzle deflection"),
    "delta_phi_deg": ("deg", "roll nozzle deflection"),
    "vel_eci_ft_s": ("ft/s[3]", "inertial velocity"),
    "orbit_a_ft": ("ft", "osculating semimajor axis (Appendix I)"),
    "orbit_e": ("-", "osculating eccentricity"),
    "orbit_i_deg": ("deg", "osculating inclination"),
    "perigee_alt_ft": ("ft", "osculating perigee radius - equatorial radius"),
    "apogee_alt_ft": ("ft", "osculating apogee radius - equatorial radius"),
}

SCENARIO_COMMAND_KINDS = ("alpha", "beta", "bank", "mode", "abort")   # a scenario file's
COMMAND_KINDS = SCENARIO_COMMAND_KINDS + ("burn",)     # burn: a mission's glider phases only
BURN_DIRECTIONS = ("retrograde", "body_axis")       # a burn's op (docs/model/missions.md 4)
BURN_MAX_DELTA_V_FT_S = 30_000.0
BURN_MAX_ACCEL_G = 10.0
EVENT_NAMES = ("first_altitude_minimum", "first_altitude_maximum")   # for at_event
# what a mission's command may wait for besides those (its cores' and its own events,
# docs/model/missions.md): a mission file's `at_event`, a script's `at burn end ...` and the
# wire's `at_event` accept the same names
MISSION_EVENT_NAMES = EVENT_NAMES + ("cutoff", "orbit_achieved", "burn_start", "burn_end",
                                     "entry_interface", "handover")
COMMAND_OPS = ("set", "step", "ramp")
GUIDANCE_MODES = ("manual", "gamma_hold")          # re-entry
BOOST_GUIDANCE_MODES = ("auto", "manual")           # boost: phase logic, or attitude hold
COMMAND_FIELDS = {
    "v": ("int", "schema version (1)"),
    "id": ("str", "client's id for the command (<= 128 chars), echoed in the ack"),
    "origin": ("str", "who sent it (pilot, instructor, a console id; <= 64 chars)"),
    "kind": ("str", " | ".join(COMMAND_KINDS)),
    "op": ("str", " | ".join(COMMAND_OPS) + " (alpha, beta, bank); "
           + " | ".join(BURN_DIRECTIONS) + " (burn: along minus the inertial velocity, or "
           "along minus the body x axis)"),
    "value_deg": ("deg", "set: absolute; step: added; ramp: target"),
    "rate_deg_s": ("deg/s", "ramp rate, 0 < r <= 20"),
    "mode": ("str", "for kind = mode: re-entry " + " | ".join(GUIDANCE_MODES)
             + "; boost " + " | ".join(BOOST_GUIDANCE_MODES)),
    "delta_v_ft_s": ("ft/s", "burn: the velocity change, 0 < dV <= 30000 (a mission's glider "
                             "phases have the retro-rockets; other vehicles reject it)"),
    "accel_ft_s2": ("ft/s^2", "burn: the constant acceleration, 0 < a <= 10 g (1 g = "
                              "32.174 ft/s^2); the burn lasts dV / a"),
    "at_frame": ("int", "optional: apply exactly at this frame (not in the past, not beyond the "
                        "scenario's end: its stop time or max_time)"),
    "at_sim_time_s": ("s", "optional: apply at the first frame whose time is >= this (not "
                           "beyond the scenario's end)"),
    "at_event": ("str", "optional: apply at the frame boundary after this event is detected, "
                        "as a scenario's at_event command: " + " or ".join(EVENT_NAMES)
                 + "; a mission's also " + ", ".join(MISSION_EVENT_NAMES[len(EVENT_NAMES):])
                 + " (the first time it happens; other vehicles reject those; not with "
                   "at_frame or at_sim_time_s; rejected once the event happened)"),
}
COMMAND_RANGES_DEG = {"alpha": (-10.0, 50.0), "beta": (-20.0, 20.0), "bank": (-180.0, 180.0)}
RATE_MAX_DEG_S = 20.0
MAX_PAYLOAD_BYTES = 64 * 1024
ACK_FIELDS = {
    "v": ("int", "schema version"), "id": ("str", "the command's id"),
    "origin": ("str", "the command's origin"),
    "accepted": ("bool", "true: applied or scheduled; false: rejected"),
    "frame": ("int", "accepted: the frame it takes effect at (absent with at_event)"),
    "at_event": ("str", "accepted with at_event: waiting for that event; its "
                        "`command_applied` event gives the frame"),
    "epoch": ("int", "accepted: the epoch of that frame"),
    "reason": ("str", "rejected: why, naming the field"),
}
CONTROL_OPS = {
    "pause": "stop stepping (state republished at 1 Hz with run_state = paused)",
    "resume": "continue",
    "step": "while paused, advance `n` frames (1 <= n <= STEP_MAX_N), in slices of at most "
            "STEP_SLICE_S wall seconds; any other control that arrives ends the step early "
            "(the reply's `stepped` says how far it got, `interrupted_by` by what)",
    "speed": "`value`: 0.1..100, or \"max\" (as fast as possible)",
    "reset": "back to the scenario's initial state; a new epoch",
    "snapshot": "save the full simulation state; the reply carries its `snapshot_id`",
    "restore": "restore `snapshot_id` (a new epoch); never from a client payload",
    "delete": "forget the snapshot `snapshot_id` (frees one of the MAX_SNAPSHOTS places)",
    "stop": "end the session cleanly (trailer written) and exit",
    "seek": "replay --publish only: jump to sim time `value` s",
}
CONTROL_FIELDS = {"v": ("int", "schema version"), "op": ("str", " | ".join(CONTROL_OPS)),
                  "n": ("int", "for step"), "value": ("x, 'max' or s", "for speed; for seek the sim time"),
                  "snapshot_id": ("str", "for restore and delete"), "origin": ("str", "who sent it")}
STATS_FIELDS = {
    "v": ("int", "schema version"), "frames": ("int", "frames stepped since start"),
    "frame": ("int", "current frame"), "epoch": ("int", "current epoch"),
    "overruns_total": ("int", "frames that started more than a frame period late"),
    "overruns_consecutive": ("int", "current run of late frames"),
    "slips": ("int", "times the clock was slipped after the catch-up bound"),
    "jitter_p50_ms": ("ms", "frame-start lateness, last second"),
    "jitter_p99_ms": ("ms", "frame-start lateness, last second"),
    "jitter_max_ms": ("ms", "frame-start lateness, last second"),
    "cpu_per_frame_p50_ms": ("ms", "thread CPU per frame, last second"),
    "cpu_per_frame_p99_ms": ("ms", "thread CPU per frame, last second"),
    "clients": ("int", "liveliness tokens of clients"),
    "commands_accepted": ("int", "since start"), "commands_rejected": ("int", "since start"),
    "controls_rejected": ("int", "since start"),
    "queue_rejected": ("int", "commands refused because the queue was full (flood)"),
    "pending_rejected": ("int", "commands refused because too many wait for a later frame "
                                "(MAX_PENDING_PER_ORIGIN, MAX_PENDING_TOTAL)"),
    "horizon_rejected": ("int", "commands refused for a frame beyond the scenario's end"),
    "control_queue_rejected": ("int", "controls refused because the control queue was full"),
    "snapshots_rejected": ("int", "snapshots refused: MAX_SNAPSHOTS are held"),
    "callback_errors": ("int", "unexpected errors inside a Zenoh callback (answered, counted)"),
    "publish_dropped": ("int", "events, acks and replies dropped because the outbox was full "
                               "(a subscriber that does not read)"),
    "speed": ("x or 'max'", "speed factor"), "every": ("int", "publishing decimation"),
}
EVENT_KINDS = {
    "first_altitude_minimum": "bottom of the first skip (sampled on the step grid)",
    "first_altitude_maximum": "top of the first skip",
    "limit_heating": "heating crossed 200 BTU/ft^2 s (data.above true/false)",
    "limit_qbar": "dynamic pressure crossed 500 psf",
    "limit_load_factor": "load factor crossed 5 g",
    "command_applied": "a command took effect (id, origin, frame)",
    "paused": "", "resumed": "", "reset": "", "restored": "", "speed": "speed changed",
    "clock_slip": "overrun beyond the catch-up bound: sim time slipped against the wall clock",
    "mach_floor": "Mach fell below 2: the hypersonic aerodynamics are held at M = 2",
    "end": "end of scenario (reason, end state)",
    "phase": "mission: a phase begins (phase, index, core, ends_on)",
    "handover": "mission: the state handed to the next phase's core (from, to, reason, "
                "pos_eci_ft, vel_eci_ft_s; the same bits in both cores)",
    "burn_start": "mission: a retro-burn starts (delta_v_ft_s, accel_ft_s2, direction, "
                  "duration_s, origin); its command's record carries the delta-V and the "
                  "acceleration in `mode` as delta_v_ft_s=...;accel_ft_s2=... (exact floats)",
    "burn_end": "mission: the burn has delivered its delta-V (delta_v_ft_s, steps)",
    "burn_refused": "mission: a burn command due now cannot start (reason: the boost phase, "
                    "a burn under way, or a phase in the atmosphere: a burn starts in a coast "
                    "phase)",
    "entry_interface": "mission: the first step below the entry interface (alt_ft, ...)",
    "recording_failed": "the session file could not be written (data.error, data.path): "
                        "recording is off, the flight goes on, the server exits 3 at the end",
}
EVENT_FIELDS = {"v": ("int", "schema version"), "kind": ("str", "EVENT_KINDS"),
                "epoch": ("int", ""), "frame": ("int", ""), "t_s": ("s", ""),
                "data": ("map", "kind-specific")}
STATUS_FIELDS = {
    "v": ("int", "schema version"), "sim_id": ("str", ""), "scenario": ("str", ""),
    "title": ("str", ""), "vehicle": ("str", f"{VEHICLE_GLIDER} (re-entry) or {VEHICLE_BOOST} (boost)"),
    "model_options": ("map", "the scenario's model options"),
    "t_s": ("s", "sim time"), "frame": ("int", ""), "epoch": ("int", ""),
    "speed": ("x or 'max'", ""), "run_state": ("str", "running | paused | ended"),
    "rate_hz": ("Hz", "frame rate"), "dt_s": ("s", "integration step"),
    "every": ("int", "publishing decimation"), "session_file": ("str", "recording file name (not its folder)"),
    "software_version": ("str", ""), "endpoints": ("list", "listen endpoints, without options after `#`"),
    "snapshots": ("list", "snapshot ids held in memory (at most MAX_SNAPSHOTS)"),
    "recording": ("bool", "false once a write error turned recording off"),
}

# Bounds on what clients can make the server hold or do (the untrusted-input rules of docs/protocol.md): each
# refusal is counted in `stats`, so a flood costs the loop a bounded amount per frame.
LIMITS = {
    "MAX_PAYLOAD_BYTES": (MAX_PAYLOAD_BYTES, "bytes in one `cmd` or `control` payload"),
    "MAX_QUEUED_COMMANDS": (512, "commands received and not yet handled at a frame boundary"),
    "MAX_QUEUED_CONTROLS": (64, "controls received and not yet handled"),
    "MAX_PENDING_PER_ORIGIN": (256, "commands of one origin waiting for a later frame or an event"),
    "MAX_PENDING_TOTAL": (1024, "commands of all origins waiting for a later frame or an event"),
    "MAX_SNAPSHOTS": (16, "snapshots held in memory (`delete` frees one)"),
    "STEP_MAX_N": (100_000, "frames in one `step`"),
    "STEP_SLICE_S": (0.005, "wall seconds of stepping between two services of the controls"),
    "OUTBOX": (4096, "events, acks and replies waiting for the publishing thread"),
}
MAX_QUEUED_COMMANDS = LIMITS["MAX_QUEUED_COMMANDS"][0]
MAX_QUEUED_CONTROLS = LIMITS["MAX_QUEUED_CONTROLS"][0]
MAX_PENDING_PER_ORIGIN = LIMITS["MAX_PENDING_PER_ORIGIN"][0]
MAX_PENDING_TOTAL = LIMITS["MAX_PENDING_TOTAL"][0]
MAX_SNAPSHOTS = LIMITS["MAX_SNAPSHOTS"][0]
STEP_MAX_N = LIMITS["STEP_MAX_N"][0]
STEP_SLICE_S = LIMITS["STEP_SLICE_S"][0]
OUTBOX = LIMITS["OUTBOX"][0]

# limits that raise events (docs/model/reentry.md 11.1)
HEATING_LIMIT_BTU_FT2_S = 200.0
QBAR_LIMIT_PSF = 500.0
LOAD_FACTOR_LIMIT_G = 5.0


# what changed on the wire, newest first: (schema version, what)
WIRE_CHANGES = (
    (1, "under the compiled kernel the production glider's served frame writes the whole "
        "state frame, tail included (sim_server/kernel/served_frame.py): the same fields, "
        "order and encoding, the same bytes for the same values. `wall_time_s` is read as the "
        "paced frame's step starts instead of just before its publication (tens of "
        "microseconds earlier). The schema version stays 1."),
    (1, "a command's `at_event` also takes a mission's own events (" + ", ".join(
        MISSION_EVENT_NAMES[len(EVENT_NAMES):]) + "), as a mission file's `at_event` and a "
        "script's `at burn end ...` do; a core that does not raise the event (a re-entry "
        "glider, a boost) rejects the command with the reason in the ack. Additive: the "
        "schema version stays 1."),
    (1, "`serve --speed max` steps in batches (the compiled kernel's frames between two "
        "boundaries in one call), each up to the next frame that is published, recorded or "
        "archived, and measures its own frame rate every 0.25 wall s: `every` becomes "
        "ceil(frames per wall second / 1,000), so a subscriber sees at most about 1,000 state "
        "frames per wall second, each published frame's number a multiple of the `every` it "
        "carries (besides the frames published on a pause, a step's end or the end), and "
        "`every` changes in the frames and the status as the achieved rate does (it starts "
        "at 20 after a resume). A command that arrives during a batch takes effect at the "
        "batch's last boundary, and events keep their own frames. The session records every "
        "state, command, event and archive frame exactly as frame by frame. The production "
        "glider's state frame is observed in one compiled call (sim_server/kernel/"
        "glider_observe.py, the fields in sim_server/outputs.py's declared order) and packed "
        "from that vector by sim_server/server/frame_codec.py: the same fields in the same "
        "order, the same bytes as before, so the schema version stays 1."),
    (1, "state frames carry `type` = `state` as their first key: a frame is observed and "
        "packed once, and the same bytes go to Zenoh and into the session file (observe once, "
        "encode once). The status's static fields (title, vehicle, model options, endpoints, "
        "versions) are built once per server. Additive: no field changed, so the schema "
        "version stays 1."),
)


def protocol_markdown() -> str:
    def table(fields: dict) -> list[str]:
        rows = ["| field | unit / type | meaning |", "|---|---|---|"]
        rows += [f"| `{k}` | {u} | {m} |" for k, (u, m) in fields.items()]
        return rows

    out = ["# udoftt wire protocol", "",
           f"Generated from `sim_server/schema.py` (schema version {SCHEMA_VERSION}); do not edit "
           "by hand: `python -m sim_server.schema > docs/protocol.md`.", "",
           "Every payload is a msgpack map with `\"v\"`. Key expressions are "
           f"`{KEY_PREFIX}/<sim-id>/<key>`; the default sim id is the scenario name. The server "
           f"listens on `{DEFAULT_ENDPOINT}` only, with multicast scouting and gossip off.", "",
           "| key | direction | content |", "|---|---|---|"]
    out += [f"| `{KEY_PREFIX}/<sim-id>/{k}` | {d} | {c} |" for k, (d, c) in KEYS.items()]
    out += ["", "## State frame (`state`)", ""] + table(STATE_FIELDS)
    out += ["", "### Boost state frame", "", "A boost (status `vehicle` = "
            f"`{VEHICLE_BOOST}`) has no heating, aerodynamic-coefficient or body-rate fields; "
            "it adds:", ""] + table(BOOST_STATE_FIELDS)
    out += ["", "## Command (`cmd`)", "",
            f"Payload at most {MAX_PAYLOAD_BYTES} bytes. Ranges: "
            + ", ".join(f"{k} {a:g}..{b:g} deg" for k, (a, b) in COMMAND_RANGES_DEG.items())
            + f", rate 0 < r <= {RATE_MAX_DEG_S:g} deg/s. Unknown fields are rejected. Nothing a "
            "client sends is evaluated, imported or used as a path.", ""] + table(COMMAND_FIELDS)
    out += ["", "## Ack (`cmd` reply or `ack`)", ""] + table(ACK_FIELDS)
    out += ["", "## Control (`control`)", "", "| op | meaning |", "|---|---|"]
    out += [f"| `{k}` | {m} |" for k, m in CONTROL_OPS.items()]
    out += [""] + table(CONTROL_FIELDS)
    out += ["", "## Stats (`stats`, 1 Hz)", ""] + table(STATS_FIELDS)
    out += ["", "## Events (`events`)", ""] + table(EVENT_FIELDS)
    out += ["", "| kind | meaning |", "|---|---|"] + [f"| `{k}` | {m} |" for k, m in EVENT_KINDS.items()]
    out += ["", "## Status (`status`, queryable)", ""] + table(STATUS_FIELDS)
    out += ["", "## Limits", "", "What one client can make the server hold or do; beyond "
            "each, a rejection with a reason and a counter in `stats`. State is published with "
            "congestion control DROP, and events, acks and control replies go through a "
            "bounded outbox on their own thread, so a subscriber that does not read costs the "
            "loop nothing (it misses frames instead).", "",
            "| limit | value | what |", "|---|---|---|"]
    out += [f"| `{k}` | {v:,} | {m} |" if isinstance(v, int) else f"| `{k}` | {v:g} | {m} |"
            for k, (v, m) in LIMITS.items()]
    out += ["", "## Changes", ""] + [f"- schema version {v}: {what}" for v, what in WIRE_CHANGES]
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    print(protocol_markdown(), end="")
