"""One Monte Carlo run (a boost's: sim_server/montecarlo/boost_flight.py): load the scenario
with the run's `--set` items, fly it in fast time through the public core (Simulation, so
whichever stepping kernel the core has is the one flown), and reduce it to its outcome. The
production glider's samples are taken inside its frame loop
(sim_server/kernel/glider_campaign.py): a run is a few kernel calls. A worker process parses
the scenario once and flies all its runs on one core, rebound to each run's Scenario
(Simulation.rebind: the bits of a core built for that run).

This is the function a worker runs (a process-pool worker or a dask worker): arguments and
result are plain data, and nothing here depends on which worker or in which order.
"""
from __future__ import annotations

# outcome fields measured on the sample grid (every `sample_every_s` of sim time, the start and
# the end: the same samples `udoftt run --out x.csv --every S` writes), in the order of
# Simulation.peak_sample's values after t, alt and v_rel
PEAKS = (("max_heat_btu_ft2_s", "heat_btu_ft2_s"), ("max_qbar_psf", "qbar_psf"),
         ("max_load_g", "load_factor_g"))


def fly_run(scenario: str, items: list[str], index: int, sample_every_s: float = 1.0,
            trace_every_s: float = 10.0, kernel: str | None = None) -> dict:
    """Run `index`'s outcome; a run that raises is returned with its reason, not raised.
    `kernel`: "python" or "numba" (None: the worker process's default, sim_server.kernel);
    both give the same bits."""
    try:
        from sim_server import vehicles

        if _vehicle(scenario) is vehicles.BOOST:
            from sim_server.montecarlo.boost_flight import fly_boost
            return {"index": index, **fly_boost(scenario, items, kernel)}
        return {"index": index, **_fly(scenario, items, sample_every_s, trace_every_s, kernel)}
    except Exception as e:                       # noqa: BLE001 - recorded, the campaign goes on
        reason = getattr(e, "message", None) or str(e)
        return {"index": index, "error": f"{type(e).__name__}: {' '.join(reason.split())}"}


def fly_runs(scenario: str, runs, sample_every_s: float = 1.0, trace_every_s: float = 10.0,
             kernel: str | None = None) -> list[tuple[int, str]]:
    """A chunk of a campaign's runs, `runs` = [(index, dispersed values, --set items), ...],
    each flown by fly_run: [(index, its runs.jsonl line), ...]. The line (the outcome, then
    the values and the items) is written here, in the worker, so the driver's work per run is
    to append it."""
    import json

    out = []
    for index, values, items in runs:
        rec = fly_run(scenario, items, index, sample_every_s, trace_every_s, kernel)
        rec.update(values=values, set=items)
        out.append((index, json.dumps(rec)))
    return out


_sources: dict = {}          # this worker's parsed scenarios (loader.ScenarioSource), by name
_cores: dict = {}            # this worker's glider core, by (scenario, kernel): rebound per run
_vehicles: dict = {}         # the vehicle of a scenario, by name: (its file, stamp, vehicle)


def _vehicle(scenario: str):
    """vehicles.for_scenario, read once per worker process (again when the file changes)."""
    from sim_server import vehicles
    from sim_server.scenario.loader import ScenarioError, file_stamp, resolve_scenario_path

    hit = _vehicles.get(scenario)
    if hit is not None and file_stamp(hit[0]) == hit[1]:
        return hit[2]
    v = vehicles.for_scenario(scenario)
    try:
        path = resolve_scenario_path(scenario)
    except ScenarioError:
        return v
    _vehicles[scenario] = (path, file_stamp(path), v)
    return v


def _scenario(scenario: str, items: list[str]):
    """The run's Scenario: the scenario file is read and parsed once per worker process, and
    each run applies its own --set items to a fresh copy (load_scenario's result, bit for bit);
    read again when one of its files changes (a long-lived dask worker between campaigns)."""
    from sim_server.scenario.loader import ScenarioSource

    src = _sources.get(scenario)
    if src is None or not src.unchanged():
        src = _sources[scenario] = ScenarioSource(scenario)
    return src.load(items)


def _core(scenario: str, items: list[str], kernel: str | None):
    """The run's core at its start: this worker's core rebound to the run's Scenario
    (Simulation.rebind: the same bits as a core built for it, without compiling, looking up
    or allocating again), or a new one the first time. A run whose Scenario is refused raises
    here (its recorded error) before the core is touched; a rebind that raises drops the
    core, and the next run builds one."""
    from sim_server.simulation import Simulation

    sc = _scenario(scenario, items)
    key = (scenario, kernel)
    sim = _cores.pop(key, None)
    if sim is None or not sim.rebind(sc):
        sim = Simulation(sc, kernel_name=kernel)
    _cores[key] = sim             # kept only once rebound or built whole
    return sim


def _fly(scenario, items, sample_every_s, trace_every_s, kernel, sample_in_kernel=True) -> dict:
    """`sample_in_kernel`: the production glider's samples are taken inside its compiled frame
    loop (sim_server/kernel/glider_campaign.py); False samples every boundary from Python
    through fast_time.fly, the reference the test compares it with (the other formulations
    always do)."""
    import numpy as np

    from sim_server import fast_time
    from sim_server import kernel as kernels
    from sim_server.kernel import glider_campaign as gc

    sim = _core(scenario, items, kernel)
    smp = np.array([sample_every_s, sample_every_s, 0.0, trace_every_s, 0.0])
    peaks = np.full(gc.N_PEAKS, -np.inf)
    # a trace point needs t >= the next trace time, which then moves on by trace_every_s:
    # at most one per trace_every_s of the flight, plus the start and the end
    cap = int(sim.end_time_s() / trace_every_s) + 3
    trace_v, trace_h = np.empty(cap), np.empty(cap)

    def sample(s, ended=False):
        gc.take_sample(*s.peak_sample(), ended, smp, peaks, trace_v, trace_h)

    if sample_in_kernel and sim.observed_fields is not None:
        frames = gc.campaign_frames if sim.kernel == "python" else \
            kernels.compile(gc.campaign_frames)
        sim.step_with(frames, sim.steps_per_frame, smp, peaks, trace_v, trace_h)
        sample(sim)
        while True:
            # to the next boundary where Python has work (a command due, an event, the end);
            # the samples between are taken in the kernel
            sim.step_frames(1 << 40)
            if sim.ended:
                break
            if sim.t_s >= smp[gc.S_NEXT] - 1e-9:
                sample(sim)
                gc.next_sample_after(smp, sim.t_s)
        sample(sim, True)
    else:
        def sample_py(s):
            sample(s, s.ended)
        fast_time.fly(sim, sample=sample_py, every_s=sample_every_s)
    n = int(smp[gc.S_N_TRACE])
    end = sim.end_crossing if sim.end_crossing is not None else sim.outputs()
    first_min = sim.event("first_altitude_minimum")
    return {
        "end_reason": sim.end_reason,
        "end_lat_deg": end["lat_deg"], "end_lon_deg": end["lon_deg"],
        "end_heading_deg": end["heading_deg"], "end_alt_ft": end["alt_ft"],
        "end_v_rel_ft_s": end["v_rel_ft_s"],
        "flight_time_s": end["t_s"],
        "total_heat_btu_ft2": end["heat_load_btu_ft2"],
        **{name: float(v) for (name, _key), v in zip(PEAKS, peaks)},
        "first_min_alt_ft": first_min.data["alt_ft"] if first_min else None,
        "first_min_t_s": first_min.t_s if first_min else None,
        "steps": sim.step_index,
        "trace": [trace_v[:n].tolist(), trace_h[:n].tolist()],
    }
