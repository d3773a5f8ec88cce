# Master and slave as two containers on one internal bridge network (docs/design.md#deployment,
# docs/compose.md): the two-host setup with fixed addresses, the same entry points and arguments
# as deploy/netns/run-pair.sh. `make compose-demo` (deploy/compose-demo.sh) runs all of it:
#
#   deploy/docker/engine.sh                                   # an engine and debian:bookworm
#   docker-compose -f deploy/docker/docker-compose.yml build
#   TELEOP_UID=$(id -u) TELEOP_GID=$(id -g) docker-compose -f deploy/docker/docker-compose.yml up
#   docker-compose -f deploy/docker/docker-compose.yml run --rm report
#   docker-compose -f deploy/docker/docker-compose.yml down
#
# Also with `docker compose` (v2): the file is the Compose Specification (no `version:`).
# Override files: docker-compose.rt.yml (a real-time budget for each service where the engine has
# one to give: SCHED_FIFO on cgroup v1 hosts with real-time group scheduling; docs/compose.md),
# docker-compose.secure.yml (DDS-Security).
#
# Outputs: OUT/RUN/run/master and OUT/RUN/run/slave (recording.mcap, metrics.json, side.json,
# packets_in.csv), OUT/RUN/report after `run report` (report.md, figures, merged metrics.json). Variables (all optional):
#   TELEOP_SCENARIO  a path under deploy/scenarios (default Case 1)
#   TELEOP_DOMAIN    the DDS domain (default 42)
#   TELEOP_UID, TELEOP_GID  the user the sides write their files as (default 0: root)
#   TELEOP_OUT_DIR   the host directory mounted as out/ (default the repository's out/)
#   TELEOP_RUN       the run's directory under it (default compose)
#   TELEOP_NET       the network's first three octets (default 172.28.77: .2 master, .3 slave)
#   TELEOP_EXTRA_ARGS  more arguments for both sides, e.g. "--duration 20"
#   TELEOP_MONITOR_PORT  the monitor's port on the host's 127.0.0.1 (default 8080; profile monitor)
#
# No `ulimits`: an engine that cannot raise RLIMIT_RTPRIO / RLIMIT_MEMLOCK (root without
# CAP_SYS_RESOURCE, as on the build machines) refuses to start a container that asks for more
# than its own hard limits. CAP_SYS_NICE and CAP_IPC_LOCK exempt the sides from both limits.

x-side: &side
  build:
    context: ../..
    dockerfile: deploy/docker/Dockerfile
  image: teleop:local
  working_dir: /opt/teleop
  volumes:
    - ${TELEOP_OUT_DIR:-../../out}:/opt/teleop/out
    - ../scenarios:/opt/teleop/deploy/scenarios:ro
  # SCHED_FIFO and mlockall for the 1 kHz control thread (a failure is only a warning).
  cap_add:
    - SYS_NICE
    - IPC_LOCK
  environment:
    TELEOP_UID: ${TELEOP_UID:-0}
    TELEOP_GID: ${TELEOP_GID:-0}
    TELEOP_EXTRA_ARGS: ${TELEOP_EXTRA_ARGS:-}
  stop_signal: SIGTERM
  stop_grace_period: 10s
  restart: "no"

services:
  master:
    <<: *side
    hostname: master
    command:
      - /opt/teleop/build/master/teleop-master
      - --scenario
      - ${TELEOP_SCENARIO:-deploy/scenarios/case1_free_motion.pbtxt}
      - --domain
      - "${TELEOP_DOMAIN:-42}"
      - --peer
      - ${TELEOP_NET:-172.28.77}.3
      - --interface
      - ${TELEOP_NET:-172.28.77}.2
      - --out
      - out/${TELEOP_RUN:-compose}/run/master
    networks:
      teleop:
        ipv4_address: ${TELEOP_NET:-172.28.77}.2

  slave:
    <<: *side
    hostname: slave
    command:
      - /opt/teleop/build/slave/teleop-slave
      - --scenario
      - ${TELEOP_SCENARIO:-deploy/scenarios/case1_free_motion.pbtxt}
      - --domain
      - "${TELEOP_DOMAIN:-42}"
      - --peer
      - ${TELEOP_NET:-172.28.77}.2
      - --interface
      - ${TELEOP_NET:-172.28.77}.3
      - --out
      - out/${TELEOP_RUN:-compose}/run/slave
    networks:
      teleop:
        ipv4_address: ${TELEOP_NET:-172.28.77}.3

  # teleop-monitor (docs/monitor.md), the live page of the run, with the profile `monitor`:
  #   docker-compose -f deploy/docker/docker-compose.yml --profile monitor up
  #   (or COMPOSE_PROFILES=monitor), then open http://127.0.0.1:${TELEOP_MONITOR_PORT:-8080}/
  # A read-only DDS participant at .4 on the pair's internal network (--interface: DDS stays
  # there). A container only on an internal network cannot publish a port, so it also joins
  # `monitor_web`, an ordinary bridge that carries nothing but the page; the port is published
  # on the host's loopback only (reach it from elsewhere with ssh -L, docs/monitor.md).
  monitor:
    build:
      context: ../..
      dockerfile: deploy/docker/Dockerfile
    image: teleop:local
    profiles: [monitor]
    hostname: monitor
    working_dir: /opt/teleop
    environment:
      TELEOP_UID: ${TELEOP_UID:-0}
      TELEOP_GID: ${TELEOP_GID:-0}
      TELEOP_EXTRA_ARGS: ""  # the sides' extra arguments (--duration ...) are not its own
    command:
      - /opt/teleop/build/common/tools/teleop-monitor
      - --domain
      - "${TELEOP_DOMAIN:-42}"
      - --peer
      - ${TELEOP_NET:-172.28.77}.2
      - --peer
      - ${TELEOP_NET:-172.28.77}.3
      - --interface
      - ${TELEOP_NET:-172.28.77}.4
      - --listen
      - 0.0.0.0:8080
    ports:
      - "127.0.0.1:${TELEOP_MONITOR_PORT:-8080}:8080"
    networks:
      teleop:
        ipv4_address: ${TELEOP_NET:-172.28.77}.4
      monitor_web: {}
    stop_signal: SIGTERM
    stop_grace_period: 5s
    restart: "no"

  # The merged report of a run (figures and report.md), not started by `up`:
  #   docker-compose -f deploy/docker/docker-compose.yml run --rm report
  report:
    image: teleop:local
    profiles: [report]
    working_dir: /opt/teleop
    network_mode: none
    volumes:
      - ${TELEOP_OUT_DIR:-../../out}:/opt/teleop/out
    environment:
      TELEOP_UID: ${TELEOP_UID:-0}
      TELEOP_GID: ${TELEOP_GID:-0}
    command:
      - teleop-report
      - out/${TELEOP_RUN:-compose}/run
      - --out
      - out/${TELEOP_RUN:-compose}/report
      - --title
      - master and slave in two containers (docker-compose)

networks:
  # The monitor's published page only (not internal: a port can be published from it).
  monitor_web:
    driver: bridge
  teleop:
    driver: bridge
    # The containers reach each other and nothing else: no gateway to the outside.
    internal: true
    ipam:
      driver: default
      config:
        - subnet: ${TELEOP_NET:-172.28.77}.0/24
