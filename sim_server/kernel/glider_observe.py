"""The production glider's observe function: the published quantities of the state now, in
sim_server.outputs.OBSERVED_FIELDS order, as one flat vector.

Plain Python so that one source is the reference (CPython, the outputs dict of
`Simulation.outputs`) and the compiled kernel (`sim_server.kernel.compile`): a served frame is
then observed in one compiled call, units converted there once, and packed from the vector
(sim_server.server.frame_codec) with no dict per frame. The same bits either way
(tests/test_observe_kernel.py).
"""
from __future__ import annotations

from sim_server.dynamics.production import production_raw, production_terms
from sim_server.kernel.frame_parts import Y
from sim_server.kernel.glider_frame import N_Y
from sim_server.outputs import derived_values


def glider_observe(t, y, cmd, prm, kc):
    """y: the 14-state; cmd: the commands in force; prm: production_params; kc:
    outputs.observe_constants. Returns the OBSERVED_FIELDS vector."""
    rates, aux = production_terms(t, y, cmd, prm)
    return derived_values(production_raw(t, y, rates, aux, prm), y[13], cmd, kc)


def observe_state(st, prm, kc, t, cmd):
    """glider_observe of the frame kernel's state vector (sim_server.kernel.frame_parts'
    layout): y read in place, so a served frame costs no copy out of the kernel."""
    return glider_observe(t, st[Y:Y + N_Y], cmd, prm, kc)
