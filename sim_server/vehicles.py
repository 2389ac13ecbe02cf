"""The vehicle registry: everything that differs between the vehicles the product flies, in
one table, so the commands, the server, replay and the panel ask the registry instead of
testing "is this a boost?".

Each vehicle names how to recognise its scenario document and its session header, how to run
it in fast time (`udoftt run`), how to serve it (`udoftt serve`), how to rebuild its scenario
and stepping core (sim_server/core.py) from a session header, its guidance modes, whether the
glider's h-V limit events apply, and its panel. Implementations are named as "module:function"
and imported when used, so the registry imports no vehicle and no vehicle imports another.
"""
from __future__ import annotations

import importlib
import tomllib
from dataclasses import dataclass

from sim_server import schema


def _resolve(ref: str):
    module, attr = ref.split(":")
    return getattr(importlib.import_module(module), attr)


@dataclass(frozen=True)
class Vehicle:
    id: str                       # the status's and the session header's `vehicle`
    label: str
    guidance_modes: tuple
    document_kind: str | None     # the scenario document's [scenario] kind (None: the default)
    glider_limits: bool           # heating / qbar / load-factor / Mach-floor events apply
    run: str                      # (args) -> exit code: `udoftt run` for this vehicle
    serve: str                    # (args, speed) -> exit code: `udoftt serve` for this vehicle
    from_session: str             # (session, doc) -> (scenario face, core)
    panel_for_session: str        # (source, records, **kw) -> panel
    panel_live: str               # (source, **kw) -> panel
    panel_scenario_from_header: str   # (session header, origin) -> the panel's scenario
    panel_scenario_for_status: str    # (a live server's status, --scenario) -> its scenario

    def recognises(self, doc) -> bool:
        kind = doc.get("scenario", {}).get("kind") if isinstance(doc, dict) else None
        kind = kind if isinstance(kind, str) else None
        return kind == self.document_kind

    def call(self, what: str, *args, **kw):
        return _resolve(getattr(self, what))(*args, **kw)


GLIDER = Vehicle(
    id=schema.VEHICLE_GLIDER, label="re-entry glider (NAVTRADEVCEN 801A; NESC rigid body)",
    guidance_modes=schema.GUIDANCE_MODES, document_kind=None, glider_limits=True,
    run="sim_server.cli.run_cmd:run_glider", serve="sim_server.cli.serve_cmd:serve_glider",
    from_session="sim_server.replay:glider_from_session",
    panel_for_session="instruments.panel:glider_panel_for_session",
    panel_live="instruments.panel:glider_panel_live",
    panel_scenario_from_header="instruments.source:scenario_from_session_header",
    panel_scenario_for_status="instruments.source:glider_scenario_for_status")

BOOST = Vehicle(
    id=schema.VEHICLE_BOOST, label="boost to orbit (Martinsen 1968)",
    guidance_modes=schema.BOOST_GUIDANCE_MODES, document_kind="boost", glider_limits=False,
    run="sim_server.cli.boost_run:run_boost_args", serve="sim_server.cli.serve_cmd:serve_boost",
    from_session="sim_server.replay:boost_from_session",
    panel_for_session="instruments.boost_panel:from_source",
    panel_live="instruments.boost_panel:live",
    panel_scenario_from_header="instruments.source:boost_scenario_from_session_header",
    panel_scenario_for_status="instruments.source:boost_scenario_for_status")

MISSION = Vehicle(
    id=schema.VEHICLE_MISSION, label="mission: boost, orbit, de-orbit, re-entry (docs/model/missions.md)",
    guidance_modes=schema.GUIDANCE_MODES + ("auto",), document_kind="mission",
    glider_limits=False,
    run="sim_server.cli.mission_run:run_mission_args", serve="sim_server.cli.serve_cmd:serve_mission",
    from_session="sim_server.replay:mission_from_session",
    panel_for_session="instruments.mission_panel:for_session",
    panel_live="instruments.mission_panel:live",
    panel_scenario_from_header="instruments.mission_panel:scenario_from_header",
    panel_scenario_for_status="instruments.mission_panel:scenario_for_status")

VEHICLES = (GLIDER, BOOST, MISSION)


def by_id(vehicle_id: str | None) -> Vehicle | None:
    for v in VEHICLES:
        if v.id == vehicle_id:
            return v
    return None


def for_document(doc) -> Vehicle:
    for v in VEHICLES:
        if v.document_kind is not None and v.recognises(doc):
            return v
    return GLIDER


def for_scenario(name_or_path: str) -> Vehicle:
    """The vehicle of a shipped scenario name or a .toml path; one that cannot be read is the
    glider's, whose loader reports what is wrong with it (file, key, did you mean)."""
    from sim_server.scenario.loader import ScenarioError, resolve_scenario_path

    try:
        path = resolve_scenario_path(name_or_path)
        with open(path, "rb") as fh:
            return for_document(tomllib.load(fh))
    except (ScenarioError, OSError, tomllib.TOMLDecodeError):
        return GLIDER


def for_header(header: dict) -> Vehicle:
    """The vehicle a session flew: its header says so (newer files); else its scenario
    document does."""
    from sim_server.session.format import SessionError

    v = header.get("vehicle")
    if v:
        found = by_id(str(v))
        if found is None:
            raise SessionError(f"vehicle {v!r}: this build flies "
                               f"{', '.join(x.id for x in VEHICLES)}")
        return found
    return for_document(header.get("scenario_doc"))
