"""The compiled observe function and the state-frame codec (docs/protocol.md, Changes):
the published quantities of the production glider in one compiled call give the same bits as
the reference outputs dict, and the codec's bytes are exactly msgpack's bytes of that dict, so
every reader (console, panel, replay, sessions) decodes the same map as before."""
import struct
from dataclasses import replace

import msgpack

from sim_server.outputs import OBSERVED_FIELDS, outputs_dict
from sim_server.schema import HEATING_LIMIT_BTU_FT2_S, LOAD_FACTOR_LIMIT_G, QBAR_LIMIT_PSF
from sim_server.scenario.loader import load_scenario
from sim_server.scenario.model import StopConditions
from sim_server.server.frame_codec import TAIL_KEYS
from sim_server.server.loop import Server
from sim_server.simulation import Simulation


def _bits(x):
    if isinstance(x, list):
        return [_bits(v) for v in x]
    return struct.pack("<d", x) if isinstance(x, float) else x


def _reference(sim):
    """The outputs dict the reference path builds (derivative's dict, derived_outputs)."""
    out = sim.outputs_at(sim.t_s, sim.y, sim.cmd.as_tuple())
    out.update(frame=sim.frame, epoch=sim.epoch, guidance_mode=sim.cmd.guidance_mode)
    return out


def _limit_bits(rec):
    """The served frame's limit bits for a decoded frame: bit i while value i > limit i, the
    server's Python compare (sim_server/server/loop.py, _check_limits)."""
    return sum(1 << i for i, (k, lim) in enumerate(zip(
        ("heat_btu_ft2_s", "qbar_psf", "load_factor_g"),
        (HEATING_LIMIT_BTU_FT2_S, QBAR_LIMIT_PSF, LOAD_FACTOR_LIMIT_G))) if rec[k] > lim)


def _case3(seconds):
    sc = load_scenario("case3")
    return replace(sc, stop=StopConditions(altitude_below_ft=100_000.0, time_s=seconds))


def test_compiled_observe_gives_the_reference_bits_through_case3():
    """Case III to 400 s (the entry, the first minimum, the 185 s bank step and a ramp added
    here): every 25th frame, and every frame around the step, observed in the compiled kernel
    equals the reference dict bit for bit, field by field in the declared order."""
    sim = Simulation(_case3(400.0), "numba")
    assert sim.kernel == "numba" and sim.observed_fields == OBSERVED_FIELDS
    from sim_server.commands import PendingCommand
    import math
    sim.schedule_command(30_000, PendingCommand("alpha", "ramp", math.radians(20.0),
                                                math.radians(2.0), "", "t-ramp", "test"))
    checked = 0
    while True:
        if sim.frame % 25 == 0 or 18_400 <= sim.frame <= 18_600 or 29_990 <= sim.frame <= 30_600:
            got, want = sim.outputs(), _reference(sim)
            assert list(got) == list(want), "the declared order is the reference dict's order"
            for k in want:
                assert _bits(got[k]) == _bits(want[k]), f"frame {sim.frame}: {k} {got[k]!r} != {want[k]!r}"
            checked += 1
        if not sim.step_frame():
            break
    assert sim.t_s >= 399.99 and checked > 2_000


def test_the_codec_packs_exactly_the_reference_dicts_bytes(tmp_path):
    """A Server's state frame from the observe vector equals msgpack of the reference dict in
    the order the dict path packs it (only the wall time differs between two packings, so the
    test fixes it)."""
    sc = load_scenario("case3")
    srv = Server(sc, None, sim=Simulation(sc, "numba"), record=False, log=lambda *a: None)
    assert srv._codec is not None
    sim = srv.sim
    for _ in range(3):
        for _ in range(777):
            sim.step_frame()
        limits, packed = srv._observe_and_pack()
        rec = msgpack.unpackb(packed)
        want = srv._pack_state(_reference(sim))
        fixed = msgpack.unpackb(want)
        fixed["wall_time_s"] = rec["wall_time_s"]
        assert packed == msgpack.packb(fixed, use_bin_type=True)
        assert list(rec)[:4] == ["type", "v", "sim_id", "scenario"]
        assert limits == _limit_bits(rec)       # the compiled served frame's compare
        # the codec's own packing of the observe vector (no served frame): the same bytes
        slow = tuple(rec[k] for k in TAIL_KEYS[1:3] + TAIL_KEYS[4:])
        assert srv._codec.pack(list(sim.observe()), sim.frame, rec["wall_time_s"], slow) == packed
    assert outputs_dict(sim.observe())["t_s"] == sim.t_s


def test_compiled_observe_on_the_ellipsoid_gives_the_reference_bits(tmp_path):
    """Case II's entry on the WGS-84 planet with J2 (geodetic latitude, the exact earth-fixed
    position): every 100th frame of the first 200 s, compiled against the reference dict."""
    text = load_scenario("case2").source_text
    keep = [ln for ln in text.splitlines()
            if not ln.startswith(("shape =", "radius =", "rotation_rate =", "gravity =",
                                  "atmosphere =", "name ="))]
    out = "\n".join(keep).replace("[scenario]", '[scenario]\nname = "entry_wgs84"')
    out = out.replace('formulation = "production"', 'formulation = "production"\nplanet = "wgs84_j2"')
    p = tmp_path / "entry_wgs84.toml"
    p.write_text(out)
    sim = Simulation(load_scenario(str(p)), "numba")
    assert sim.observed_fields == OBSERVED_FIELDS
    while sim.frame <= 20_000:
        if sim.frame % 100 == 0:
            got, want = sim.outputs(), _reference(sim)
            assert {k: _bits(v) for k, v in got.items()} == {k: _bits(v) for k, v in want.items()}
        assert sim.step_frame()


def test_served_frames_observed_in_the_kernel_pack_the_reference_bytes(tmp_path):
    """The served frame (sim_server/kernel/served_frame.py): serve's per-frame path steps,
    observes and writes the floats' bytes in one compiled call. Every frame of Case III's
    first 30 s, through a ramp (the kernel moves the command), a command applied between
    frames (observed again after it), a snapshot restored (the state pushed back) and a
    gamma_hold guidance stretch (the bank set by Python every frame), packs exactly the bytes
    of the reference dict of a python-kernel core flown alongside."""
    import math

    from sim_server.commands import PendingCommand
    sc = _case3(30.0)
    srv = Server(sc, None, sim=Simulation(sc, "numba"), record=False, log=lambda *a: None)
    assert srv._fused, "the compiled glider observes inside its served frame"
    sim, ref = srv.sim, Simulation(sc, "python")
    for s in (sim, ref):
        s.schedule_command(300, PendingCommand("alpha", "ramp", math.radians(20.0),
                                               math.radians(2.0), "", "t-ramp", "test"))
    snap = None
    fused = 0
    for f in range(3_000):
        if f == 1_000:
            for s in (sim, ref):
                s.apply_command("bank", "set", 0.5)
        if f == 1_500:
            snap = (sim.snapshot(), ref.snapshot())
        if f == 2_000:
            sim.restore(snap[0]), ref.restore(snap[1])
        if f == 2_200:
            for s in (sim, ref):
                s.apply_command("mode", mode="gamma_hold")
        if f == 2_600:
            for s in (sim, ref):
                s.apply_command("mode", mode="manual")
        fused += sim._obs_ready
        limits, packed = srv._observe_and_pack()
        rec = msgpack.unpackb(packed)
        want = msgpack.unpackb(srv._pack_state(_reference(ref)))
        want["wall_time_s"] = rec["wall_time_s"]
        assert packed == msgpack.packb(want, use_bin_type=True), f"frame {f}"
        assert limits == _limit_bits(rec)
        assert sim.step_frame() and ref.step_frame()
    assert fused > 2_000, "most frames were observed by the served frame itself"


def test_the_served_frames_limit_bits_follow_each_value_across_its_limit():
    """The served frame compares the h-V limits itself (bit i: value i > limit i). Case III's
    first 40 s stay below the real limits, so the test sets each limit to what its value is
    20 s in: every bit is clear, then set, and matches Python's compare on every frame."""
    from sim_server.kernel import served_frame

    sc = _case3(40.0)
    srv = Server(sc, None, sim=Simulation(sc, "numba"), record=False, log=lambda *a: None)
    sim = srv.sim
    for _ in range(2_000):
        sim.step_frame()
    mid = msgpack.unpackb(srv._observe_and_pack()[1])
    keys = ("heat_btu_ft2_s", "qbar_psf", "load_factor_g")
    limits = [mid[k] for k in keys]
    served_frame.set_limits(sim._c, srv._limit_index, limits)
    sim.reset(new_epoch=False)
    seen = set()
    for f in range(3_900):
        bits, packed = srv._observe_and_pack()
        rec = msgpack.unpackb(packed)
        assert bits == sum(1 << i for i, (k, lim) in enumerate(zip(keys, limits))
                           if rec[k] > lim), f"frame {f}"
        seen.add(bits)
        assert sim.step_frame()
    assert 0 in seen and any(b & 1 for b in seen) and any(b & 2 for b in seen), seen
