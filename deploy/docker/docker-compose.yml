# Master and slave as two containers on one bridge network (DESIGN.md section 11): the two-host
# setup with fixed addresses, running the same entry points with the same arguments as
# deploy/netns/run-pair.sh (which CI runs, since no Docker engine runs there; CI only checks this
# file with `docker-compose -f deploy/docker/docker-compose.yml config`).
#
#   docker-compose -f deploy/docker/docker-compose.yml up --build
#   TELEOP_SCENARIO=deploy/scenarios/case2_human_operator.pbtxt docker-compose -f ... up
#   build/common/tools/teleop-report out/compose --out out/compose-report
#
# Outputs: the repository's out/compose/master and out/compose/slave (recording.pb, metrics.json,
# side.json, packets_in.csv). Variables: TELEOP_SCENARIO (a path inside the repository, default
# Case 1), TELEOP_DOMAIN (DDS domain, default 42).
version: "3.8"

x-side: &side
  build:
    context: ../..
    dockerfile: deploy/docker/Dockerfile
  image: teleop:local
  working_dir: /opt/teleop
  volumes:
    - ../../out:/opt/teleop/out
  # SCHED_FIFO and mlockall for the 1 kHz control thread (a failure is only a warning).
  cap_add:
    - SYS_NICE
    - IPC_LOCK
  ulimits:
    rtprio: 99
    memlock: -1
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
      - 172.28.77.3
      - --interface
      - 172.28.77.2
      - --out
      - out/compose/master
    networks:
      teleop:
        ipv4_address: 172.28.77.2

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
      - 172.28.77.2
      - --interface
      - 172.28.77.3
      - --out
      - out/compose/slave
    networks:
      teleop:
        ipv4_address: 172.28.77.3

networks:
  teleop:
    driver: bridge
    ipam:
      driver: default
      config:
        - subnet: 172.28.77.0/24
