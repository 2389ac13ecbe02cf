"""docs/protocol.md is generated from the schema module and must not drift from it."""
import os

from sim_server import schema

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_protocol_doc_is_current():
    with open(os.path.join(REPO, "docs", "protocol.md")) as f:
        assert f.read() == schema.protocol_markdown(), "run: python -m sim_server.schema > docs/protocol.md"


def test_state_frames_carry_exactly_the_schema_fields():
    from sim_server.scenario.loader import load_scenario
    from sim_server.simulation import Simulation

    out = Simulation(load_scenario("case3")).outputs()
    server_added = {"type", "v", "sim_id", "scenario", "wall_time_s", "speed", "every",
                    "run_state", "last_command"}
    assert set(out) | server_added == set(schema.STATE_FIELDS)
