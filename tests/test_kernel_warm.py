"""`python -m sim_server.kernel.warm`: the Dockerfile's build step that compiles every kernel."""
import subprocess
import sys

import pytest

from sim_server.kernel import warm


def run_warm(*args):
    return subprocess.run([sys.executable, "-m", "sim_server.kernel.warm", *args],
                          capture_output=True, text=True, timeout=600)


def test_warmers_cover_every_compiled_kernel_module():
    # every kernel module with a compiled frame has a warmer that a first start would run
    names = " ".join(warm.WARMERS)
    for word in ("glider", "rigid", "report12", "boost", "point-mass", "campaign"):
        assert word in names


def test_unknown_kernel_word_is_one_line_and_exit_2():
    r = run_warm("--only", "hovercraft")
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "hovercraft" in r.stderr and "boost (boost01)" in r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.slow
def test_warm_compiles_one_kernel_into_the_cache():
    pytest.importorskip("numba")
    r = run_warm("--only", "report12")
    assert r.returncode == 0, r.stderr
    assert "warm: report12 (s5):" in r.stdout and "warm: 1 kernels in" in r.stdout
