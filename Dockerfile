# udoftt: the simulator server, consoles and panel in one image.
#   docker build -t udoftt .
#   docker run --rm -p 7447:7447 -p 9876:9876 -p 9090:9090 udoftt          # the demo
#   docker run --rm -p 7447:7447 udoftt udoftt serve case3 --listen tcp/0.0.0.0:7447
# Inside a container the services must bind all interfaces to be reachable through the
# published ports; outside one, udoftt binds loopback only by default.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    SDL_VIDEODRIVER=dummy \
    SDL_AUDIODRIVER=dummy

WORKDIR /src
COPY pyproject.toml README.md ./
COPY sim_server ./sim_server
COPY operator_console ./operator_console
COPY instruments ./instruments
COPY scenarios ./scenarios
# the same install step CI checks: a wheel of this tree, scenarios inside it
RUN pip install . && useradd --create-home udoftt

USER udoftt
WORKDIR /home/udoftt
# Zenoh, rerun gRPC, rerun web viewer
EXPOSE 7447 9876 9090
CMD ["udoftt", "demo", "--listen", "tcp/0.0.0.0:7447", "--web-bind", "0.0.0.0"]
