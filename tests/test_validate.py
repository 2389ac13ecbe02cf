"""The command/control validator against random payloads (hypothesis) and known cases."""
import math

import msgpack
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim_server import schema
from sim_server.server.validate import Command, Rejected, parse_command, parse_control

scalars = st.one_of(st.none(), st.booleans(), st.integers(-2**63, 2**64 - 1),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=40),
                    st.binary(max_size=40))
values = st.recursive(scalars, lambda c: st.lists(c, max_size=5) | st.dictionaries(st.text(max_size=8), c, max_size=5),
                      max_leaves=12)
field_names = st.sampled_from(sorted(schema.COMMAND_FIELDS) + ["x", "", "kind "])
near_commands = st.fixed_dictionaries(
    {"v": st.sampled_from([1, 1, 1, 0, 2, "1", True]),
     "kind": st.sampled_from(list(schema.COMMAND_KINDS) + ["flaps", "", 3])},
    optional={"op": st.sampled_from(list(schema.COMMAND_OPS) + ["hold", None]),
              "value_deg": st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-1000, 1000), st.text(max_size=3)),
              "rate_deg_s": st.one_of(st.floats(allow_nan=True), st.integers(-5, 50)),
              "mode": st.sampled_from(list(schema.GUIDANCE_MODES) + ["auto", 1]),
              "id": st.one_of(st.text(max_size=200), st.integers(-2**63, 2**63 - 1)),
              "origin": st.one_of(st.text(max_size=80), st.none()),
              "at_frame": st.one_of(st.integers(-5, 10**6), st.floats(), st.booleans()),
              "at_sim_time_s": st.one_of(st.floats(allow_nan=True), st.integers(-5, 10**6))})
payloads = st.one_of(
    st.binary(max_size=200),
    values.map(lambda v: msgpack.packb(v, use_bin_type=True)),
    st.dictionaries(field_names, values, max_size=8).map(lambda d: msgpack.packb(d, use_bin_type=True)),
    near_commands.map(lambda d: msgpack.packb(d, use_bin_type=True)),
)


def _check_accepted(c: Command):
    assert c.kind in schema.COMMAND_KINDS
    assert math.isfinite(c.value_deg) and math.isfinite(c.rate_deg_s)
    if c.kind in schema.COMMAND_RANGES_DEG and c.op != "step":
        lo, hi = schema.COMMAND_RANGES_DEG[c.kind]
        assert lo <= c.value_deg <= hi
    if c.op == "ramp":
        assert 0 < c.rate_deg_s <= schema.RATE_MAX_DEG_S


@settings(max_examples=2000, deadline=None, suppress_health_check=list(HealthCheck))
@given(payloads)
def test_validator_never_raises_anything_but_rejected(buf):
    try:
        c = parse_command(buf)
    except Rejected as e:
        msg = str(e)
        assert msg and "\n" not in msg and len(msg) < 400
    else:
        _check_accepted(c)
    try:
        parse_control(buf)
    except Rejected as e:
        assert str(e)


def test_good_and_bad_examples():
    ok = parse_command(msgpack.packb({"v": 1, "id": "a", "origin": "pilot", "kind": "bank",
                                      "op": "ramp", "value_deg": -30.0, "rate_deg_s": 5}))
    assert (ok.kind, ok.op, ok.value_deg, ok.rate_deg_s, ok.origin) == ("bank", "ramp", -30.0, 5.0, "pilot")
    assert parse_command(msgpack.packb({"v": 1, "kind": "mode", "mode": "gamma_hold"})).mode == "gamma_hold"
    assert parse_command(msgpack.packb({"v": 1, "kind": "abort"})).kind == "abort"
    cases = {
        b"": "empty",
        b"\x00" * 70_000: "exceeds",
        msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": True}): "expected a number",
        msgpack.packb({"v": 1, "kind": "alpha", "op": "set", "value_deg": 51}): "outside -10..50",
        msgpack.packb({"v": 1, "kind": "beta", "op": "step", "value_deg": 41}): "larger than the range",
        msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": 1, "rate_deg_s": 1}): "only for op = ramp",
        msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": 1, "at_frame": 1, "at_sim_time_s": 1}): "at most one of",
        msgpack.packb({"v": 1, "kind": "bank", "op": "set", "value_deg": 1, "id": "a b;rm"}): "bank.id",
        msgpack.packb({1: 2}): "not a valid msgpack",
    }
    for buf, reason in cases.items():
        try:
            parse_command(buf)
        except Rejected as e:
            assert reason in str(e), (reason, str(e))
        else:
            raise AssertionError(f"accepted {buf[:30]!r}")
    assert parse_control(msgpack.packb({"v": 1, "op": "speed", "value": "max"})).speed is None
    assert parse_control(msgpack.packb({"v": 1, "op": "step", "n": 10})).n == 10
    for d, reason in (({"v": 1, "op": "speed", "value": 1000}, "outside 0.1..100"),
                      ({"v": 1, "op": "step", "n": 0}, "step.n"),
                      ({"v": 1, "op": "restore", "snapshot_id": "../../etc"}, "restore.snapshot_id"),
                      ({"v": 1, "op": "reset", "n": 3}, "not used")):
        try:
            parse_control(msgpack.packb(d))
        except Rejected as e:
            assert reason in str(e), (reason, str(e))
        else:
            raise AssertionError(d)
