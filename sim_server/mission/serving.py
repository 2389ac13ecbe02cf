"""What the drivers (run, serve, replay) need to fly a mission: its face and its core.

`face_of` gives a mission what the session header and the server read from a scenario (name,
title, source text, model options, step and frame rate) in the boost's face type
(sim_server.boost.serving.ServedBoost), with the mission's model options.
"""
from __future__ import annotations

from dataclasses import dataclass

from sim_server.boost.serving import ServedBoost
from sim_server.scenario.model import Integration


@dataclass(frozen=True)
class MissionModelOptions:
    """The planet every phase flies (docs/model/missions.md 1), for `status` and headers."""
    formulation: str = "mission"
    planet: str = "wgs84_j2"             # the glider phases' (docs/model/missions.md 1)
    atmosphere: str = "us76"
    rotation: bool = True


def face_of(ms) -> ServedBoost:
    """The face: a boost's face type (the same fields a driver reads), the mission's model."""
    return ServedBoost(ms.name, ms.title or ms.name, ms.source_text, ms.source_path,
                       Integration(dt_s=ms.dt_s, frame_rate_hz=ms.frame_rate_hz),
                       MissionModelOptions(planet=ms.planet.name,
                                           atmosphere=ms.planet.atmosphere), doc=ms.doc)


def served_mission(name_or_path: str, overrides=(), kernel_name: str | None = None):
    """(face, MissionSimulation) for a mission name or path; bad input raises
    MissionScenarioError (one line naming the file and the key)."""
    from sim_server.boost.scenario import BoostScenarioError
    from sim_server.mission.core import MissionSimulation
    from sim_server.mission.scenario import MissionScenarioError, load

    ms = load(name_or_path, overrides)
    try:
        sim = MissionSimulation(ms, kernel_name=kernel_name)
    except (BoostScenarioError, ValueError) as e:
        raise MissionScenarioError(f"{name_or_path}: phases[0].scenario: {e}") from None
    return face_of(ms), sim


def mission_from_document(doc: dict, source_text: str, source_path: str, origin: str,
                          kernel_name: str | None = None):
    """(face, MissionSimulation) from a parsed mission document (a session header's)."""
    from sim_server.mission.core import MissionSimulation
    from sim_server.mission.scenario import from_dict

    ms = from_dict(doc, origin, source_text=source_text, source_path=source_path)
    return face_of(ms), MissionSimulation(ms, kernel_name=kernel_name)

