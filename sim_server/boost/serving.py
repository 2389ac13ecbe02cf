"""What the real-time server needs to fly a boost: the scenario's face and the core.

The server (sim_server/server/loop.py) reads a scenario's name, title, source text, model
options, integration step and frame rate; `ServedBoost` gives a BoostScenario that face, and
`BoostSimulation` is the stepping core with the same interface as the re-entry one.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from sim_server.boost.simulation import BoostSimulation
from sim_server.scenario.model import Integration


@dataclass(frozen=True)
class BoostModelOptions:
    """The model set of docs/model/boost.md (sections 2-3), for `status` and session headers."""
    formulation: str = "boost_6dof"
    shape: str = "oblate_earth"
    gravity: str = "j2_j6"
    atmosphere: str = "ussa62_isothermal_180k"
    rotation: bool = True


@dataclass(frozen=True)
class _NoGliderLimits:
    mach_floor: float | None = None      # the hypersonic-glider Mach floor does not apply


@dataclass(frozen=True)
class ServedBoost:
    name: str
    title: str
    source_text: str
    source_path: str
    integration: Integration
    model: BoostModelOptions = field(default_factory=BoostModelOptions)
    vehicle: _NoGliderLimits = field(default_factory=_NoGliderLimits)
    commands: tuple = ()
    doc: dict | None = None              # the parsed scenario file (session headers carry it)


def boost_from_document(doc: dict, source_text: str, source_path: str,
                        rate_hz: float | None = None, origin: str | None = None):
    """(scenario face, BoostScenario) from a parsed boost scenario document; raises
    BoostScenarioError on bad input and NotReachable for a target no azimuth reaches."""
    from sim_server.boost import scenario as bs

    scn = bs.from_dict(doc, origin or source_path)
    bs.check_feasible(scn)
    rate = rate_hz or 1.0 / scn.dt
    face = ServedBoost(scn.name, f"boost to a = {scn.a_ft:,.0f} ft, e = {scn.e:g}, "
                       f"i = {scn.inc_deg:g} deg from {scn.site}", source_text, source_path,
                       Integration(dt_s=scn.dt, frame_rate_hz=rate), doc=doc)
    return face, scn


def _read(name_or_path: str):
    """(path, text, parsed document) of a boost scenario file; BoostScenarioError if not TOML."""
    import tomllib

    from sim_server.boost.scenario import BoostScenarioError
    from sim_server.scenario.loader import resolve_scenario_path

    path = resolve_scenario_path(name_or_path)
    text = path.read_text()
    try:
        return path, text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise BoostScenarioError(f"{path}: {e}") from None


def boost_document(name_or_path: str) -> dict:
    """The parsed boost scenario file, without overrides."""
    return _read(name_or_path)[2]


def boost_scenario(name_or_path: str, overrides=(), rate_hz: float | None = None):
    """(scenario face, BoostScenario) of a boost scenario file with `--set KEY=VALUE`
    `overrides` on its document. Refused before launch when no launch azimuth reaches the
    target; bad input raises BoostScenarioError."""
    from sim_server.boost.scenario import BoostScenarioError
    from sim_server.scenario.set_items import apply_set_items

    path, text, doc = _read(name_or_path)
    try:
        doc = apply_set_items(doc, overrides)
    except ValueError as e:
        raise BoostScenarioError(str(e)) from None
    return boost_from_document(doc, text, str(path), rate_hz, origin=str(name_or_path))


def fly_to_end(sim: BoostSimulation):
    """Fly a fresh BoostSimulation in fast time to its end (no script, no recording); its
    BoostResult. The compiled kernel goes in one batch, the reference's flight bit for bit
    (tests/test_boost_kernel.py); under the python kernel, the reference `fly` itself.
    `udoftt run boostNN` and a boost campaign's runs (sim_server/montecarlo/boost_flight.py)."""
    if sim.kernel == "numba":
        while not sim.ended:
            sim.step_frames(1 << 30)
        return sim.flight.res
    from sim_server.boost import scenario as bs

    return bs.run(sim.scenario)


def served_boost(name_or_path: str, rate_hz: float | None = None, overrides=(),
                 kernel_name: str | None = None):
    """(scenario face, BoostSimulation) for `udoftt serve boostNN` (and `run boostNN --script`);
    `overrides`: `--set KEY=VALUE` items on the scenario document (see boost_scenario)."""
    face, scn = boost_scenario(name_or_path, overrides, rate_hz)
    return face, BoostSimulation(scn, frame_rate_hz=face.integration.frame_rate_hz,
                                 kernel_name=kernel_name)
