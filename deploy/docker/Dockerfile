# One image for both sides (DESIGN.md section 11): Debian 12, the project's bootstrap (the Debian
# packages of DESIGN.md section 3, installed with apt-get; nothing else is downloaded), the build.
# Build context: the repository root (docker-compose.yml beside this file sets it), e.g.
#   docker build -f deploy/docker/Dockerfile -t teleop:local .
# Run one side (the same entry points and arguments as deploy/netns/run-pair.sh):
#   docker run --rm teleop:local teleop-master --scenario deploy/scenarios/case1_free_motion.pbtxt \
#       --peer SLAVE_IP --interface MY_IP --domain 42 --out out/compose/master
FROM debian:bookworm

ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /opt/teleop

# The bootstrap alone first, so that the package layer is cached across source changes.
COPY deploy/bootstrap.sh deploy/bootstrap.sh
RUN bash deploy/bootstrap.sh && rm -rf /var/lib/apt/lists/*

# The sources only (not build/, out/ or .git of the build context): the top level is fixed by
# the design card (DESIGN.md section 2). tests/ is left out: the tests are not built here.
COPY CMakeLists.txt Makefile README.md ./
COPY cmake cmake
COPY idl idl
COPY common common
COPY netem netem
COPY master master
COPY slave slave
COPY deploy deploy

RUN cmake -S . -B build -DTELEOP_BUILD_TESTS=OFF \
 && cmake --build build -j"$(nproc)" \
 && ln -s /opt/teleop/build/master/teleop-master /usr/local/bin/teleop-master \
 && ln -s /opt/teleop/build/slave/teleop-slave /usr/local/bin/teleop-slave \
 && for t in teleop-sim teleop-report teleop-bounds teleop-compare; do \
      if [ -x "build/common/tools/$t" ]; then ln -s "/opt/teleop/build/common/tools/$t" "/usr/local/bin/$t"; fi; \
    done \
 && mkdir -p out

# Outputs go under /opt/teleop/out (docker-compose.yml mounts the repository's out/ there).
VOLUME ["/opt/teleop/out"]
# The sides talk Fast DDS over UDPv4 with unicast discovery (--peer): the RTPS well-known ports
# of domain D are 7400 + 250 D + {0, 1, 10 + 2 p, 11 + 2 p} for participant p (not published:
# the two containers share a bridge network).
STOPSIGNAL SIGTERM
CMD ["teleop-master", "--help"]
