# udoftt: the simulator server, consoles and panel in one image.
# Build and run it as README.md's "Docker" section says (CI runs those lines: .ci/docker.py).
# Inside a container the services must bind all interfaces to be reachable through the
# published ports; outside one, udoftt binds loopback only by default. The README's run lines
# publish the ports on the host's 127.0.0.1: the demo's bus has no TLS and no authentication
# (docs/remote-operation.md sets up a secured room).
#
# The base is any image with Python >= 3.11 and its venv module: by default the public
# python:3.11-slim; CI builds this same file on a Debian bookworm base made from Debian's own
# packages (`--build-arg BASE=...`).
ARG BASE=python:3.11-slim

# The dependency list alone, out of pyproject.toml: the layer that installs it is then reused
# until the list itself changes (not at every edit of pyproject.toml).
FROM ${BASE} AS dependencies
COPY pyproject.toml /
RUN python3 -c "import tomllib; print('\n'.join(tomllib.load(open('/pyproject.toml', 'rb'))['project']['dependencies']))" > /dependencies.txt

FROM ${BASE}

# A venv in /opt/venv, first on PATH: Debian's own python3 is externally managed (PEP 668),
# python:3.11-slim's is not; a venv installs the same way on both and leaves the system alone.
ENV PYTHONDONTWRITEBYTECODE=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PATH=/opt/venv/bin:$PATH \
    SDL_VIDEODRIVER=dummy \
    SDL_AUDIODRIVER=dummy
RUN python3 -m venv /opt/venv && useradd --create-home udoftt

# pip's settings for a build behind a proxy or with a private index come as optional build
# secrets, never kept in a layer: `pip.conf` (a pip configuration file) and `pip-ca.crt` (a CA
# bundle, which that file can name as /run/secrets/pip-ca.crt). Without them pip uses PyPI.
WORKDIR /src
# The dependencies first, in a layer of their own: a change to the sources reinstalls only udoftt.
COPY --from=dependencies /dependencies.txt ./
RUN --mount=type=secret,id=pip.conf,target=/etc/pip.conf \
    --mount=type=secret,id=pip-ca.crt \
    pip install -r dependencies.txt

COPY pyproject.toml README.md ./
COPY sim_server ./sim_server
COPY operator_console ./operator_console
COPY instruments ./instruments
COPY scenarios ./scenarios
# the same install step CI checks: a wheel of this tree, scenarios inside it
RUN --mount=type=secret,id=pip.conf,target=/etc/pip.conf \
    --mount=type=secret,id=pip-ca.crt \
    pip install . && rm -rf /src

USER udoftt
WORKDIR /home/udoftt
# numba compiles each kernel at its first use into the user's cache, taking 15-60 s each
# (docs/kernel.md, "The on-disk cache"): every one of them here, once, so that every vehicle
# and the demo's panel predictor start compiled in a container
RUN python -m sim_server.kernel.warm
# Zenoh, rerun gRPC, rerun web viewer
EXPOSE 7447 9876 9090
# --insecure: udoftt refuses to listen beyond loopback without TLS and authentication; inside
# the container 0.0.0.0 is the only way to reach the published port, and the README's run lines
# publish it on the host's loopback only
CMD ["udoftt", "demo", "--listen", "tcp/0.0.0.0:7447", "--web-bind", "0.0.0.0", "--insecure"]
