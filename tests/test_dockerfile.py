"""The Dockerfile, checked as far as this machine allows (no Docker engine here): it parses
with Docker's own parser (the `dockerfile` package), copies what the wheel needs, installs with
the same step .ci/run checks, exposes the three ports and runs `udoftt demo` by default."""
import os

import pytest

from conftest import REPO

dockerfile = pytest.importorskip("dockerfile")


def test_dockerfile():
    cmds = dockerfile.parse_file(os.path.join(REPO, "Dockerfile"))
    by = {}
    for c in cmds:
        by.setdefault(c.cmd.upper(), []).append(c)
    assert by["FROM"][0].value[0].startswith("python:3.11")
    copied = {c.value[0] for c in by["COPY"]}
    for needed in ("pyproject.toml", "sim_server", "operator_console", "instruments", "scenarios"):
        assert needed in copied, needed
        assert os.path.exists(os.path.join(REPO, needed))
    assert any("pip install ." in c.original for c in by["RUN"])
    ports = {p for c in by["EXPOSE"] for p in c.value}
    assert ports == {"7447", "9876", "9090"}
    cmd = by["CMD"][-1]
    assert cmd.json and cmd.value[:2] == ("udoftt", "demo")
    assert by["USER"][0].value[0] != "root"
