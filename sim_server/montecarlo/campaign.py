"""Driving a campaign: draw every run's values (here, from the seed and the run index), hand
the runs in chunks to a `concurrent.futures` executor, a local process pool or a dask.distributed
cluster's (`Client(address).get_executor()`): one code path for both, and the same bits from
either, because each run is a pure function of its `--set` items.

The campaign folder keeps `campaign.json` (what was asked) and `runs.jsonl` (one line per
finished run, flushed as it arrives): Ctrl-C loses no finished run, and `--resume` flies only
the runs not yet in it.
"""
from __future__ import annotations

import json
import math
import os
import signal
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass

from sim_server.montecarlo.flight import fly_runs

NOMINAL = -1                 # the nominal run's index in runs.jsonl
# a chunk's most runs: a worker returns (and the progress bar and Ctrl-C see) every chunk,
# a fraction of a second of Case III runs at dt 0.1 s
MAX_CHUNK = 16


@dataclass(frozen=True)
class Campaign:
    scenario: str
    runs: int
    seed: int
    dispersions_path: str
    dispersions_text: str
    base_items: tuple[str, ...]        # --dt and its frame rate, as `udoftt run` sets them
    sample_every_s: float = 1.0
    trace_every_s: float = 10.0

    def to_json(self) -> dict:
        d = asdict(self)
        d["base_items"] = list(self.base_items)
        return d


class CampaignMismatch(Exception):
    pass


def _ignore_sigint() -> None:
    # Ctrl-C belongs to the driver, which stops handing out runs; workers finish theirs
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def local_executor(workers: int):
    return ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)


def dask_executor(address: str):
    """(executor, close, workers) for a dask.distributed scheduler (workers: its threads
    now, for the chunk sizes); ImportError without the extra."""
    from dask.distributed import Client

    client = Client(address, timeout="20s")
    return client.get_executor(), client.close, max(1, sum(client.nthreads().values()))


def chunk_sizes(n: int, workers: int, most: int = MAX_CHUNK) -> list[int]:
    """Guided self-scheduling: each chunk a quarter of the runs left per worker, at most
    `most`, at least 1, so the chunks shrink towards the end and the workers finish together
    (the last chunk is one run); few tasks, so little IPC and little work in the driver."""
    sizes = []
    left = n
    while left > 0:
        k = max(1, min(most, -(-left // (4 * max(1, workers)))))
        sizes.append(k)
        left -= k
    return sizes


def run_items(campaign: Campaign, dispersions, index: int) -> tuple[list[float], list[str]]:
    """The dispersed values and the `--set` items of run `index` (the nominal: none)."""
    if index == NOMINAL:
        return [], list(campaign.base_items)
    values = dispersions.draw(campaign.seed, index)
    return values, list(campaign.base_items) + dispersions.set_items(values)


def read_runs(path: str) -> dict[int, dict]:
    """Finished runs of a campaign folder's runs.jsonl (a torn last line is ignored)."""
    done: dict[int, dict] = {}
    try:
        with open(path) as fh:
            for line in fh:
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue
                done[rec["index"]] = rec
    except FileNotFoundError:
        pass
    return done


def prepare_folder(out_dir: str, campaign: Campaign, resume: bool) -> dict[int, dict]:
    """Create (or, with resume, check and reopen) the campaign folder; its finished runs."""
    cfg_path = os.path.join(out_dir, "campaign.json")
    runs_path = os.path.join(out_dir, "runs.jsonl")
    if resume:
        try:
            with open(cfg_path) as fh:
                old = json.load(fh)
        except (OSError, json.JSONDecodeError):
            raise CampaignMismatch(f"{cfg_path}: no campaign to resume") from None
        new = campaign.to_json()
        for k, v in new.items():
            if old.get(k) != v and k != "runs":
                raise CampaignMismatch(f"{cfg_path}: {k} differs from this command's "
                                       f"({old.get(k)!r} there); resume the same campaign")
        done = read_runs(runs_path)
    else:
        if os.path.exists(runs_path):
            raise CampaignMismatch(f"{out_dir}: already holds a campaign (add --resume to "
                                   "continue it, or choose another --out)")
        os.makedirs(out_dir, exist_ok=True)
        done = {}
    with open(cfg_path, "w") as fh:
        json.dump(campaign.to_json(), fh, indent=1)
    return done


class Progress:
    """`  37/1000 runs  12.3 runs/s  ETA 1:18` on a terminal's stderr; silent otherwise."""

    def __init__(self, total: int, done: int, stream=sys.stderr):
        self.total, self.start_done, self.done = total, done, done
        self.t0 = time.monotonic()
        self.stream = stream
        self.on = hasattr(stream, "isatty") and stream.isatty()
        self.last = 0.0

    def update(self, done: int, force: bool = False) -> None:
        self.done = done
        if not self.on:
            return
        now = time.monotonic()
        if not force and now - self.last < 0.2:
            return
        self.last = now
        rate = (done - self.start_done) / max(now - self.t0, 1e-9)
        left = self.total - done
        eta = f"{int(left / rate) // 60}:{int(left / rate) % 60:02d}" if rate > 0 else "--:--"
        width = 30
        fill = int(width * done / max(self.total, 1))
        self.stream.write(f"\r[{'#' * fill}{'.' * (width - fill)}] {done}/{self.total} runs  "
                          f"{rate:.2f} runs/s  ETA {eta} ")
        self.stream.flush()

    def close(self) -> None:
        if self.on:
            self.update(self.done, force=True)
            self.stream.write("\n")
            self.stream.flush()


def fly_campaign(campaign: Campaign, dispersions, executor, out_dir: str,
                 done: dict[int, dict], progress: Progress | None = None,
                 stop_note=None, kernel: str | None = None, workers: int | None = None) -> bool:
    """Fly the nominal and every run not in `done` on `executor`, in chunks of runs
    (chunk_sizes for `workers`, default this machine's CPUs), appending each finished run to
    runs.jsonl and to `done`. A worker returns each run as its runs.jsonl line
    (flight.fly_runs), so the driver only writes lines. Returns False when interrupted
    (Ctrl-C): the chunks in flight are finished and kept, the others are not started (a second
    Ctrl-C drops them)."""
    # Ctrl-C is counted, not raised: a KeyboardInterrupt between writing a chunk's lines and
    # keeping its records would leave runs.jsonl and the table disagreeing (seen in a test)
    sigints: list[int] = []
    try:
        old_handler = signal.signal(signal.SIGINT, lambda signum, _frame: sigints.append(signum))
    except ValueError:                  # not the main thread: Ctrl-C is not ours to take
        old_handler = None
    try:
        todo = [i for i in [NOMINAL] + list(range(campaign.runs)) if i not in done]
        runs_path = os.path.join(out_dir, "runs.jsonl")
        pending = {}
        at = 0
        for k in chunk_sizes(len(todo), workers or os.cpu_count() or 1):
            runs = []
            for i in todo[at:at + k]:
                values, items = run_items(campaign, dispersions, i)
                runs.append((i, values, items))
            at += k
            f = executor.submit(fly_runs, campaign.scenario, runs, campaign.sample_every_s,
                                campaign.trace_every_s, kernel)
            pending[f] = len(runs)
        n_done = sum(1 for i in done if i != NOMINAL)
        completed = True
        with open(runs_path, "a") as fh:
            def record(f) -> None:
                nonlocal n_done
                del pending[f]
                if f.cancelled():
                    return
                lines = f.result()
                fh.write("".join(line + "\n" for _i, line in lines))
                fh.flush()
                for i, line in lines:
                    done[i] = json.loads(line)
                    if i != NOMINAL:
                        n_done += 1
                if progress is not None:
                    progress.update(n_done)

            def drain(until_sigints: int) -> None:
                # the timeout only looks at the Ctrl-C count now and then
                while pending and len(sigints) < until_sigints:
                    finished, _ = wait(list(pending), timeout=0.2,
                                       return_when=FIRST_COMPLETED)
                    for f in finished:
                        record(f)

            drain(1)
            if pending:                 # Ctrl-C with runs left
                completed = False
                for f in list(pending):
                    if f.cancel():
                        del pending[f]
                if stop_note is not None:
                    stop_note(sum(pending.values()))
                drain(2)            # a second Ctrl-C drops the chunks still in flight
    finally:
        if old_handler is not None:
            signal.signal(signal.SIGINT, old_handler)
    return completed


def drop_workers(executor) -> None:
    """After a second Ctrl-C: end a local pool's worker processes now (they ignore SIGINT)."""
    for p in list(getattr(executor, "_processes", {}).values() or ()):
        if p.is_alive():
            p.terminate()
    executor.shutdown(wait=False, cancel_futures=True)


def finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
