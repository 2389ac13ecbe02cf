"""CI's Docker stage: build the project's Dockerfile and check the image from the inside.

There is no Docker engine on CI's machine and no public registry to pull python:3.11-slim from,
but buildah with chroot isolation builds and runs images as root. So:

1. a local base equivalent to python:3.11-slim, made from Debian's own packages (debootstrap
   minbase bookworm + python3, python3-venv, ca-certificates), kept in buildah's storage under a
   tag keyed by its recipe, so it is made once per machine and recipe;
2. the README's `docker build` line, run as `buildah bud --isolation chroot --layers` with
   `--build-arg BASE=<that base>` (the layer cache makes an unchanged tree a no-op); pip inside
   the build reaches the index this machine's pip uses through build secrets (its CA bundle and
   index URLs), so no host path or setting is baked into the image;
3. inside the image, as its non-root user: every kernel loads from the cache the build filled;
   `udoftt run case1 --dt 1` prints the Table 5.1
   events, every golden session in tests/sessions replays exactly, the scenarios come from the
   installed package, and each of the README's `docker run` lines is started in a network
   namespace of its own and must answer `status` on the container's loopback with a listener on
   every port it publishes, and publish on the host's loopback only (safe defaults: only a
   Zenoh port listening with TLS may be published further).

Prints one line per step with its time; exits 1 when the image is broken.
"""
from __future__ import annotations

import fcntl
import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LOCK = "/var/tmp/udoftt-docker.lock"          # one Docker stage at a time on a machine

# The local stand-in for python:3.11-slim; any change here makes a new base (a new tag).
BASE_REPO = "localhost/udoftt-base"
SUITE = "bookworm"                             # Debian 12: python3 is 3.11, as in the public base
BASE_PACKAGES = ("python3", "python3-venv", "ca-certificates")
BASE_STRIP = ("var/cache/apt/archives/*.deb", "var/lib/apt/lists/*", "usr/share/doc/*",
              "usr/share/man/*", "usr/share/info/*")
BASE_ENV = {"LANG": "C.UTF-8",
            "PATH": "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"}

HOST_TOOLS = {"buildah": "buildah", "debootstrap": "debootstrap", "ip": "iproute2",
              "unshare": "util-linux"}
LAYER_CACHE_DAYS = 14                          # unused cached layers older than this are pruned
PROBE_TIMEOUT_S = 180                          # a demo starts a server, a console and a panel
CA_SECRET = "pip-ca.crt"                       # the names the Dockerfile's RUN --mount use
PIP_CONF_SECRET = "pip.conf"


def say(msg: str) -> None:
    print(f"docker: {msg}", flush=True)


class Failed(Exception):
    pass


# ---- the README's Docker lines ---------------------------------------------------------------

def readme_docker_lines(readme: str) -> list[list[str]]:
    """The commands of the first ```sh block under the README's "## Docker" heading, each split
    as a shell would (continuation lines joined, comments dropped)."""
    m = re.search(r"^## Docker\s*$.*?^```sh\s*$(.*?)^```", readme, re.M | re.S)
    if not m:
        raise Failed("README.md has no ```sh block under '## Docker'")
    text = m.group(1).replace("\\\n", " ")
    return [argv for argv in (shlex.split(line, comments=True) for line in text.splitlines()) if argv]


def parse_build(argv: list[str]) -> dict:
    """`docker build -t TAG [-f FILE] [--build-arg K=V] CONTEXT`."""
    if argv[:2] != ["docker", "build"]:
        raise Failed(f"not a docker build line: {shlex.join(argv)}")
    out = {"tag": None, "file": None, "build_args": [], "context": None}
    it = iter(argv[2:])
    for a in it:
        if a in ("-t", "--tag"):
            out["tag"] = next(it)
        elif a in ("-f", "--file"):
            out["file"] = next(it)
        elif a == "--build-arg":
            out["build_args"].append(next(it))
        elif a.startswith("-"):
            raise Failed(f"README docker build option {a!r} is not known to .ci/docker.py")
        else:
            out["context"] = a
    if not out["tag"] or not out["context"]:
        raise Failed(f"README docker build line needs -t TAG and a context: {shlex.join(argv)}")
    return out


def parse_run(argv: list[str]) -> dict:
    """`docker run [--rm] [-it] [-p [IP:]HOST:CONTAINER]... IMAGE [COMMAND...]`."""
    if argv[:2] != ["docker", "run"]:
        raise Failed(f"not a docker run line: {shlex.join(argv)}")
    out = {"publish": [], "image": None, "command": [], "line": shlex.join(argv)}
    rest = argv[2:]
    while rest:
        a = rest.pop(0)
        if a in ("--rm", "-i", "-t", "-it", "-ti"):
            continue
        if a in ("-p", "--publish"):
            out["publish"].append(parse_publish(rest.pop(0)))
        elif a.startswith("-"):
            raise Failed(f"README docker run option {a!r} is not known to .ci/docker.py")
        else:
            out["image"], out["command"] = a, rest
            break
    if not out["image"]:
        raise Failed(f"README docker run line names no image: {out['line']}")
    return out


def parse_publish(spec: str) -> dict:
    """`-p [IP:]HOST:CONTAINER[/PROTO]` -> host IP ('' = all interfaces), host and container port."""
    spec = spec.split("/")[0]
    m = re.fullmatch(r"(?:(\[[^\]]*\]|[^:]*):)?(\d*):(\d+)", spec)
    if not m:
        raise Failed(f"README docker run -p {spec!r}: expected [IP:]HOST:CONTAINER")
    return {"host_ip": (m.group(1) or "").strip("[]"), "host_port": m.group(2),
            "container_port": int(m.group(3))}


def listen_endpoints(command: list[str]) -> list[str]:
    """The values of a command's --listen options."""
    return [command[i + 1] if a == "--listen" else a.split("=", 1)[1]
            for i, a in enumerate(command)
            if (a == "--listen" and i + 1 < len(command)) or a.startswith("--listen=")]


def loopback_only(publish: dict) -> bool:
    return publish["host_ip"] in ("127.0.0.1", "::1", "localhost")


def unsafe_publishes(run: dict, command: list[str]) -> list[dict]:
    """The `-p` of a README run line that reach beyond the host's loopback without TLS: only a
    Zenoh port the command listens on with tls/ (TLS and authentication) may; rerun's gRPC and
    web viewer ports are plain, so they never may."""
    tls_ports = {int(v.rsplit(":", 1)[1]) for v in listen_endpoints(command) if v.startswith("tls/")}
    return [p for p in run["publish"] if not loopback_only(p) and p["container_port"] not in tls_ports]


def zenoh_endpoint(command: list[str]) -> str | None:
    """Where to ask the command's server for status, on the container's loopback: the port of its
    first tcp --listen (None: udoftt's default endpoint, which the probe takes from the image)."""
    for value in listen_endpoints(command):
        if value.startswith("tcp/"):
            return "tcp/127.0.0.1:" + value.rsplit(":", 1)[1]
    return None


# ---- pip inside the build --------------------------------------------------------------------

def pip_settings() -> dict:
    """This machine's pip settings that a build can use: env (PIP_*) over `pip config list`.
    Local file indexes and find-links folders are host paths the build cannot see."""
    conf: dict[str, str] = {}
    try:
        listed = subprocess.run([sys.executable, "-m", "pip", "config", "list"], capture_output=True,
                                text=True, timeout=60).stdout
    except (OSError, subprocess.TimeoutExpired):
        listed = ""
    for line in listed.splitlines():
        key, _, value = line.partition("=")
        if key.startswith(("global.", "install.")) and value:
            conf.setdefault(key.split(".", 1)[1], value.strip("'\""))
    for name in ("cert", "index-url", "extra-index-url"):
        env = os.environ.get("PIP_" + name.upper().replace("-", "_"))
        if env:
            conf[name] = env
    def web(key):                      # file:// indexes are host paths the build cannot see
        return [u for u in conf.get(key, "").split() if u.startswith(("http://", "https://"))]
    ca = conf.get("cert") or "/etc/ssl/certs/ca-certificates.crt"
    return {"ca": ca if os.path.isfile(ca) else None, "index_url": next(iter(web("index-url")), None),
            "extra_index_urls": web("extra-index-url")}


def build_secrets(work: Path) -> list[str]:
    """`buildah bud --secret` options: a pip.conf with this machine's index and CA bundle."""
    s = pip_settings()
    lines = ["[global]"]
    if s["ca"]:
        lines.append(f"cert = /run/secrets/{CA_SECRET}")
    if s["index_url"]:
        lines.append(f"index-url = {s['index_url']}")
    if s["extra_index_urls"]:
        lines.append("extra-index-url = " + " ".join(s["extra_index_urls"]))
    conf = work / "pip.conf"
    conf.write_text("\n".join(lines) + "\n")
    say(f"pip in the build: CA bundle {s['ca'] or '(the image’s own)'}, index "
        f"{' + '.join([s['index_url'] or 'PyPI', *s['extra_index_urls']])} "
        f"(as build secrets, not kept in the image)")
    out = ["--secret", f"id={PIP_CONF_SECRET},src={conf}"]
    if s["ca"]:
        out += ["--secret", f"id={CA_SECRET},src={s['ca']}"]
    return out


# ---- the local base --------------------------------------------------------------------------

def apt_mirror() -> str | None:
    """The Debian mirror this machine's apt uses (deb822 or one-line sources), else debootstrap's
    default."""
    for path in sorted(Path("/etc/apt/sources.list.d").glob("*.sources")):
        for stanza in path.read_text().split("\n\n"):
            fields = dict(re.findall(r"^(\w[\w-]*):\s*(.*)$", stanza, re.M))
            if SUITE in fields.get("Suites", "").split() and "main" in fields.get("Components", ""):
                return fields.get("URIs", "").split()[0] if fields.get("URIs") else None
    lists = [Path("/etc/apt/sources.list"), *Path("/etc/apt/sources.list.d").glob("*.list")]
    for path in lists:
        if path.is_file():
            for line in path.read_text().splitlines():
                m = re.match(r"deb\s+(?:\[[^\]]*\]\s+)?(\S+)\s+(\S+)\s", line)
                if m and m.group(2) == SUITE:
                    return m.group(1)
    return None


def base_recipe() -> dict:
    return {"suite": SUITE, "variant": "minbase", "packages": BASE_PACKAGES, "mirror": apt_mirror(),
            "strip": BASE_STRIP, "env": BASE_ENV}


def base_image(work: Path) -> str:
    recipe = base_recipe()
    key = hashlib.sha256(json.dumps(recipe, sort_keys=True).encode()).hexdigest()[:12]
    tag = f"{BASE_REPO}:{key}"
    if sh(["buildah", "inspect", "--type", "image", tag], check=False, quiet=True).returncode == 0:
        say(f"base {tag}: cached (recipe {key})")
        return tag
    t0 = time.monotonic()
    rootfs = work / "rootfs"
    say(f"base {tag}: debootstrap --variant=minbase {SUITE} + {', '.join(BASE_PACKAGES)}"
        f" from {recipe['mirror'] or 'debootstrap’s default mirror'}")
    sh(["debootstrap", "--variant=minbase", "--include=" + ",".join(BASE_PACKAGES), SUITE,
        str(rootfs), *([recipe["mirror"]] if recipe["mirror"] else [])], log=work / "debootstrap.log")
    for pattern in BASE_STRIP:
        for p in rootfs.glob(pattern):
            shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
    ctr = sh(["buildah", "from", "scratch"]).stdout.strip()
    try:
        mnt = sh(["buildah", "mount", ctr]).stdout.strip()
        sh(["cp", "-a", f"{rootfs}/.", mnt])
        sh(["buildah", "umount", ctr])
        sh(["buildah", "config", *[x for k, v in BASE_ENV.items() for x in ("--env", f"{k}={v}")],
            "--cmd", "/bin/bash", ctr])
        sh(["buildah", "commit", "-q", ctr, tag])
    finally:
        sh(["buildah", "rm", ctr], check=False, quiet=True)
    shutil.rmtree(rootfs)
    for old in sh(["buildah", "images", "--format", "{{.Name}}:{{.Tag}}"]).stdout.split():
        if old.startswith(BASE_REPO + ":") and old != tag:   # an older recipe's base
            sh(["buildah", "rmi", old], check=False, quiet=True)
    say(f"base {tag}: made in {time.monotonic() - t0:.0f} s, {image_size(tag)}")
    return tag


# ---- build and check -------------------------------------------------------------------------

def sh(argv, check=True, quiet=False, log: Path | None = None, timeout=1800):
    """Run a host command; with `log`, its output goes there and its tail is shown on failure."""
    if log:
        with open(log, "w") as f:
            r = subprocess.run(argv, stdout=f, stderr=subprocess.STDOUT, text=True, timeout=timeout)
        r.stdout = log.read_text()
    else:
        r = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    if check and r.returncode != 0:
        tail = "\n".join((r.stdout + (r.stderr or "")).splitlines()[-40:])
        raise Failed(f"{shlex.join(argv[:4])} ... exited {r.returncode}:\n{tail}")
    return r


def prune_layer_cache() -> None:
    """Remove untagged images (cached layers) made more than LAYER_CACHE_DAYS ago: a dependency
    change leaves a ~1 GB layer behind and machines are kept for a while; a layer still in use
    is simply rebuilt once (about a minute)."""
    old = sh(["buildah", "images", "-q", "--all", "--filter", "dangling=true",
              "--filter", f"until={24 * LAYER_CACHE_DAYS}h"]).stdout.split()
    removed = [i for i in old if sh(["buildah", "rmi", i], check=False, quiet=True).returncode == 0]
    if removed:
        say(f"pruned {len(removed)} cached image(s) older than {LAYER_CACHE_DAYS} days")


def image_size(ref: str) -> str:
    return sh(["buildah", "images", "--format", "{{.Size}}", ref]).stdout.strip()


def in_container(ctr: str, argv: list[str], volumes=(), timeout=600):
    """Run argv inside the working container `ctr` as the image's user, in a network namespace
    of its own (its loopback is the container's; nothing reaches the host's ports)."""
    run = ["buildah", "run", "--isolation", "chroot"]
    for v in volumes:
        run += ["-v", v]
    return subprocess.run(["unshare", "--net", "sh", "-c", 'ip link set lo up && exec "$@"', "sh",
                           *run, ctr, "--", *argv],
                          capture_output=True, text=True, timeout=timeout)


class Checks:
    def __init__(self):
        self.failed: list[str] = []

    def check(self, what: str, ok: bool, detail: str = "", t0: float | None = None) -> None:
        took = f" ({time.monotonic() - t0:.1f} s)" if t0 is not None else ""
        say(f"{'ok' if ok else 'FAILED'}  {what}{took}")
        if detail and (not ok or os.environ.get("UDOFTT_DOCKER_VERBOSE")):
            print("  " + detail.rstrip().replace("\n", "\n  "), flush=True)
        if not ok:
            self.failed.append(what)


def check_image(image: str, runs: list[dict], containers: list[str]) -> list[str]:
    c = Checks()
    config = json.loads(sh(["buildah", "inspect", "--type", "image", image]).stdout)["OCIv1"]["config"]
    user = config.get("User", "")
    c.check(f"the image's user is {user!r}, not root", user not in ("", "root", "0") and
            not user.startswith(("0:", "root:")))

    ctr = sh(["buildah", "from", image]).stdout.strip()
    containers.append(ctr)
    t0 = time.monotonic()
    r = in_container(ctr, ["sh", "-c", "id -u; id -un"])
    ids = r.stdout.split()
    c.check(f"processes run as {ids[1] if len(ids) > 1 else '?'} (uid {ids[0] if ids else '?'})",
            r.returncode == 0 and len(ids) == 2 and ids[0] != "0" and ids[1] == user,
            r.stdout + r.stderr, t0)

    # the build compiled every kernel (python -m sim_server.kernel.warm): warming again in the
    # container loads each from the cache and saves nothing (numba's cache log)
    t0 = time.monotonic()
    r = in_container(ctr, ["env", "NUMBA_DEBUG_CACHE=1", "python", "-m", "sim_server.kernel.warm"])
    c.check("every kernel was compiled at build time (warming again loads all, compiles none)",
            r.returncode == 0 and "data loaded from" in r.stdout and "data saved to" not in r.stdout,
            r.stdout[-3000:] + r.stderr, t0)

    t0 = time.monotonic()
    r = in_container(ctr, ["udoftt", "run", "case1", "--dt", "1"])
    events = ("first minimum", "first maximum", "end (crossing)")
    c.check("`udoftt run case1 --dt 1` prints the Table 5.1 events",
            r.returncode == 0 and all(e in r.stdout for e in events), r.stdout + r.stderr, t0)
    if r.returncode == 0:
        print("  " + "\n  ".join(r.stdout.rstrip().splitlines()[-5:]), flush=True)

    golden = sorted((ROOT / "tests" / "sessions").glob("*.msgpack"))
    t0 = time.monotonic()
    r = in_container(ctr, ["sh", "-c", 'for f in "$@"; do udoftt replay "$f" --verify || exit 1; done',
                           "sh", *[f"/golden/{g.name}" for g in golden]],
                     volumes=[f"{ROOT / 'tests' / 'sessions'}:/golden:ro"])
    c.check(f"`udoftt replay --verify` of the {len(golden)} golden sessions",
            r.returncode == 0 and r.stdout.count("re-flown exactly") == len(golden) and golden,
            r.stdout + r.stderr, t0)

    t0 = time.monotonic()
    shipped = sorted(str(p.relative_to(ROOT / "scenarios")) for p in (ROOT / "scenarios").rglob("*")
                     if p.is_file())
    r = in_container(ctr, ["python", "-c", "from sim_server.scenario.loader import shipped_scenarios_dir\n"
                           "import os; d = shipped_scenarios_dir(); print(d)\n"
                           "print('\\n'.join(sorted(os.path.relpath(os.path.join(r, f), d) "
                           "for r, _, fs in os.walk(d) for f in fs)))"])
    lines = r.stdout.split()
    where, found = (lines[0], lines[1:]) if lines else ("?", [])
    missing = sorted(set(shipped) - set(found))
    c.check(f"the {len(shipped)} scenario files are in the installed package ({where})",
            r.returncode == 0 and where.startswith("/opt/venv/") and "site-packages" in where
            and not missing, (f"missing: {missing}\n" if missing else "") + r.stderr, t0)

    for run in runs:
        command = run["command"] or config.get("Cmd") or []
        unsafe = unsafe_publishes(run, command)
        c.check(f"README `{run['line']}` publishes on the host's loopback only (or a TLS port)",
                not unsafe, f"published beyond loopback: {unsafe}")
        ep = zenoh_endpoint(command)
        ctr = sh(["buildah", "from", image]).stdout.strip()
        containers.append(ctr)
        t0 = time.monotonic()
        probe = ["python", "/ci/docker_probe.py", *(["--zenoh", ep] if ep else []),
                 "--timeout", str(PROBE_TIMEOUT_S)]
        for p in run["publish"]:
            probe += ["--port", str(p["container_port"])]
        r = in_container(ctr, [*probe, "--", *command], volumes=[f"{ROOT / '.ci'}:/ci:ro"],
                         timeout=PROBE_TIMEOUT_S + 120)
        c.check(f"README `{run['line']}`: `{shlex.join(command)}` answers status on the "
                f"container's loopback, a listener on each published port", r.returncode == 0,
                r.stdout + r.stderr, t0)
        if r.returncode == 0:
            print(r.stdout.rstrip(), flush=True)
    return c.failed


def main() -> int:
    t_stage = time.monotonic()
    missing = sorted({pkg for tool, pkg in HOST_TOOLS.items() if not shutil.which(tool)})
    if missing:
        say(f"installing {' '.join(missing)} (Debian packages)")
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        subprocess.run(["apt-get", "update", "-qq"], check=True, env=env)
        subprocess.run(["apt-get", "install", "-y", "-qq", *missing], check=True, env=env,
                       stdout=subprocess.DEVNULL)
    lock = open(LOCK, "w")
    fcntl.flock(lock, fcntl.LOCK_EX)
    containers: list[str] = []
    work = Path(tempfile.mkdtemp(prefix="udoftt-docker.", dir="/var/tmp"))
    try:
        lines = readme_docker_lines((ROOT / "README.md").read_text())
        builds = [parse_build(a) for a in lines if a[:2] == ["docker", "build"]]
        runs = [parse_run(a) for a in lines if a[:2] == ["docker", "run"]]
        others = [shlex.join(a) for a in lines if a[:2] not in (["docker", "build"], ["docker", "run"])]
        if len(builds) != 1 or not runs or others:
            raise Failed(f"README's Docker block: expected one `docker build` and `docker run` lines "
                         f"only (builds {len(builds)}, runs {len(runs)}, others {others})")
        build = builds[0]
        wrong = [r["line"] for r in runs if r["image"] != build["tag"]]
        if wrong:
            raise Failed(f"README docker run lines not on the built image {build['tag']!r}: {wrong}")

        t0 = time.monotonic()
        base = base_image(work)
        t_base = time.monotonic() - t0

        t0 = time.monotonic()
        argv = ["buildah", "bud", "--isolation", "chroot", "--layers", "--build-arg", f"BASE={base}",
                *[x for a in build["build_args"] for x in ("--build-arg", a)], *build_secrets(work),
                "-t", build["tag"], *(["-f", build["file"]] if build["file"] else []), build["context"]]
        say(f"README `docker build -t {build['tag']} {build['context']}` as: {shlex.join(argv)}")
        cwd = os.getcwd()
        os.chdir(ROOT)
        try:
            log = sh(argv, log=work / "build.log").stdout
        finally:
            os.chdir(cwd)
        steps = len(re.findall(r"^(?:\[\d+/\d+\] )?STEP \d+/", log, re.M))   # [stage] STEP n/N
        cached = len(re.findall(r"^--> Using cache", log, re.M))
        t_build = time.monotonic() - t0
        image = "localhost/" + build["tag"] if "/" not in build["tag"] else build["tag"]
        say(f"built {image} in {t_build:.0f} s ({cached} of {steps} steps from the layer cache), "
            f"image {image_size(image)}, base {image_size(base)}")
        prune_layer_cache()

        t0 = time.monotonic()
        failed = check_image(image, runs, containers)
        t_checks = time.monotonic() - t0
    except Failed as e:
        say(f"FAILED  {e}")
        return 1
    finally:
        for ctr in containers:
            sh(["buildah", "rm", ctr], check=False, quiet=True)
        shutil.rmtree(work, ignore_errors=True)
    say(f"stage {time.monotonic() - t_stage:.0f} s: base {t_base:.0f} s, build {t_build:.0f} s, "
        f"checks {t_checks:.0f} s")
    if failed:
        say(f"FAILED  {len(failed)} check(s): {'; '.join(failed)}")
        return 1
    say("image ok")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
