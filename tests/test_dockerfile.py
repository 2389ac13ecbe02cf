"""The Dockerfile and the README's Docker lines, as far as a test can check them without building:
the Dockerfile parses with Docker's own parser (the `dockerfile` package), takes its base as a
build argument defaulting to the public python:3.11-slim, installs into a venv with the same step
.ci/run checks, keeps no host setting, runs as a non-root user and runs `udoftt demo` by default;
the README's Docker block is read by CI's Docker stage (.ci/docker.py builds the image with buildah
and runs every one of those lines inside it) with nothing it would skip."""
import importlib.util
import os

import pytest

from conftest import REPO

dockerfile = pytest.importorskip("dockerfile")


def _ci_docker():
    spec = importlib.util.spec_from_file_location("ci_docker", os.path.join(REPO, ".ci", "docker.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _commands():
    cmds = dockerfile.parse_file(os.path.join(REPO, "Dockerfile"))
    by = {}
    for c in cmds:
        by.setdefault(c.cmd.upper(), []).append(c)
    return cmds, by


def test_dockerfile():
    cmds, by = _commands()
    # the base is a build argument declared before FROM, defaulting to the public image
    assert cmds[0].cmd.upper() == "ARG" and cmds[0].value == ("BASE=python:3.11-slim",)
    # a stage that extracts the dependency list, then the image, both on that base
    assert [c.value for c in by["FROM"]] == [("${BASE}", "AS", "dependencies"), ("${BASE}",)]
    assert any(c.flags == ("--from=dependencies",) for c in by["COPY"])
    copied = {v for c in by["COPY"] for v in c.value[:-1]}
    for needed in ("pyproject.toml", "sim_server", "operator_console", "instruments", "scenarios"):
        assert needed in copied, needed
        assert os.path.exists(os.path.join(REPO, needed))
    runs = [c.value[0] for c in by["RUN"]]
    # a venv first on PATH: Debian's python3 is externally managed, so no install into it
    assert any("python3 -m venv /opt/venv" in r for r in runs)
    env = " ".join(" ".join(c.value) for c in by["ENV"])
    assert "PATH /opt/venv/bin:$PATH" in env
    assert any(r.startswith("pip install -r dependencies.txt") for r in runs)
    assert any(r.startswith("pip install .") for r in runs)
    ports = {p for c in by["EXPOSE"] for p in c.value}
    assert ports == {"7447", "9876", "9090"}
    cmd = by["CMD"][-1]
    assert cmd.json and cmd.value[:2] == ("udoftt", "demo")
    # binding all interfaces in the container is a choice said out loud (docs/remote-operation.md)
    if any("0.0.0.0" in v for v in cmd.value):
        assert "--insecure" in cmd.value
    user = by["USER"][-1].value[0]
    assert user not in ("root", "0")
    assert any(f"useradd --create-home {user}" in r for r in runs)


def test_dockerfile_bakes_in_no_host_setting():
    """pip's CA bundle and index reach the build as optional secrets (the names CI's stage
    passes), never as a copied file, an ENV or a build argument a layer would keep."""
    ci = _ci_docker()
    cmds, by = _commands()
    pip_runs = [c for c in by["RUN"] if "pip install" in c.value[0]]
    assert len(pip_runs) == 2          # the dependencies' layer and udoftt's
    for c in pip_runs:
        mounts = [f for f in c.flags if f.startswith("--mount=")]
        assert f"--mount=type=secret,id={ci.PIP_CONF_SECRET},target=/etc/pip.conf" in mounts
        assert f"--mount=type=secret,id={ci.CA_SECRET}" in mounts
        assert not any("required" in m for m in mounts)    # a plain `docker build` needs none
    assert [c.value for c in by["ARG"]] == [("BASE=python:3.11-slim",)]
    text = open(os.path.join(REPO, "Dockerfile")).read()
    for host_only in ("/etc/ssl/certs", "/opt/pypi", "/opt/wheels", "/etc/xdg", "PIP_CERT",
                      "PIP_INDEX_URL", "PIP_FIND_LINKS"):
        assert host_only not in text, host_only


def test_readme_docker_block_is_what_ci_runs():
    ci = _ci_docker()
    lines = ci.readme_docker_lines(open(os.path.join(REPO, "README.md")).read())
    builds = [ci.parse_build(a) for a in lines if a[:2] == ["docker", "build"]]
    runs = [ci.parse_run(a) for a in lines if a[:2] == ["docker", "run"]]
    assert len(builds) == 1 and len(builds) + len(runs) == len(lines)
    assert builds[0]["context"] == "." and builds[0]["file"] is None
    assert runs and all(r["image"] == builds[0]["tag"] for r in runs)
    assert any(not r["command"] for r in runs)                 # the image's default CMD
    assert any(r["command"][:2] == ["udoftt", "serve"] for r in runs)   # the server only
    for r in runs:
        assert r["publish"], r["line"]
        assert not ci.unsafe_publishes(r, r["command"]), r["line"]      # safe by default
        assert not r["command"] or r["command"][0] == "udoftt", r["line"]


def test_ci_docker_parsers():
    ci = _ci_docker()
    assert ci.parse_publish("127.0.0.1:7447:7447") == {
        "host_ip": "127.0.0.1", "host_port": "7447", "container_port": 7447}
    assert ci.parse_publish("9090:9090/tcp")["host_ip"] == ""
    assert ci.parse_publish("[::1]:80:8080") == {"host_ip": "::1", "host_port": "80",
                                                 "container_port": 8080}
    assert ci.loopback_only(ci.parse_publish("127.0.0.1:7447:7447"))
    assert not ci.loopback_only(ci.parse_publish("7447:7447"))
    wide = ci.parse_run(["docker", "run", "-p", "7447:7447", "-p", "9090:9090", "img"])
    assert [p["container_port"] for p in ci.unsafe_publishes(wide, ["udoftt", "demo"])] == [7447, 9090]
    tls = ["udoftt", "demo", "--listen", "tls/0.0.0.0:7447"]
    assert [p["container_port"] for p in ci.unsafe_publishes(wide, tls)] == [9090]
    r = ci.parse_run(["docker", "run", "--rm", "-p", "7447:7447", "img", "udoftt", "serve", "case3",
                      "--listen", "tcp/0.0.0.0:7447"])
    assert r["image"] == "img" and r["command"][:2] == ["udoftt", "serve"]
    assert ci.zenoh_endpoint(r["command"]) == "tcp/127.0.0.1:7447"
    assert ci.zenoh_endpoint(["udoftt", "demo", "--listen=tcp/0.0.0.0:7450"]) == "tcp/127.0.0.1:7450"
    assert ci.zenoh_endpoint(["udoftt", "demo"]) is None
    # an option the stage does not understand fails it rather than being skipped
    with pytest.raises(ci.Failed, match="--network"):
        ci.parse_run(["docker", "run", "--network", "host", "img"])
    with pytest.raises(ci.Failed, match="--target"):
        ci.parse_build(["docker", "build", "--target", "x", "-t", "img", "."])
    block = "## Docker\n\n```sh\ndocker build -t a .   # c\ndocker run --rm \\\n    -p 1:1 a\n```\n"
    assert ci.readme_docker_lines(block) == [["docker", "build", "-t", "a", "."],
                                             ["docker", "run", "--rm", "-p", "1:1", "a"]]


def test_ci_docker_pip_secrets(tmp_path, monkeypatch):
    """The build's pip.conf comes from this machine's pip settings: an https index and the CA
    bundle (as the secret's in-build path); local file indexes, which a build cannot see, are
    left out."""
    ci = _ci_docker()
    ca = tmp_path / "ca.crt"
    ca.write_text("-----BEGIN CERTIFICATE-----\n")
    monkeypatch.setenv("PIP_CERT", str(ca))
    monkeypatch.setenv("PIP_INDEX_URL", "https://mirror.invalid/simple")
    monkeypatch.setenv("PIP_EXTRA_INDEX_URL", "file:///opt/local/simple https://extra.invalid/simple")
    args = ci.build_secrets(tmp_path)
    assert args == ["--secret", f"id=pip.conf,src={tmp_path / 'pip.conf'}",
                    "--secret", f"id=pip-ca.crt,src={ca}"]
    assert (tmp_path / "pip.conf").read_text().splitlines() == [
        "[global]", "cert = /run/secrets/pip-ca.crt", "index-url = https://mirror.invalid/simple",
        "extra-index-url = https://extra.invalid/simple"]
