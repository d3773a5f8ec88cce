# Two stages (docs/design.md#deployment, docs/compose.md), Debian 12 both:
#   build    compilers, headers, fastddsgen and its JRE (deploy/bootstrap.sh --only build), and
#            the build of teleop-master, teleop-slave and the tools (no tests);
#   runtime  only what those need at run time: the Fast DDS and protobuf libraries, gnuplot for
#            teleop-report's figures, the binaries, the scenarios and the profiles.
# Build context: the repository root (.dockerignore there keeps build/, out/ and .git out):
#   docker build -f deploy/docker/Dockerfile -t teleop:local .
# Layer order for the cache: the package layer depends only on deploy/bootstrap.sh, the build
# only on the sources it compiles; scenarios, profiles and the entry point come last.
# debian:bookworm where no registry is reachable: deploy/docker/engine.sh makes it locally.
FROM debian:bookworm AS build
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /opt/teleop
COPY deploy/bootstrap.sh deploy/bootstrap.sh
RUN bash deploy/bootstrap.sh --only build && rm -rf /var/lib/apt/lists/*
COPY CMakeLists.txt ./
COPY cmake cmake
COPY idl idl
COPY netem netem
COPY common common
COPY master master
COPY slave slave
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DTELEOP_BUILD_TESTS=OFF \
      -DTELEOP_BUILD_BENCH=OFF >/dev/null \
 && cmake --build build -j"$(nproc)" --target teleop-master teleop-slave teleop-report \
      teleop-sim teleop-bounds teleop-compare teleop-monitor \
 && mkdir -p /opt/dist/master /opt/dist/slave /opt/dist/common/tools \
 && cp build/master/teleop-master /opt/dist/master/ \
 && cp build/slave/teleop-slave /opt/dist/slave/ \
 && cp build/common/tools/teleop-report build/common/tools/teleop-sim \
       build/common/tools/teleop-bounds build/common/tools/teleop-compare \
       build/common/tools/teleop-monitor /opt/dist/common/tools/ \
 && strip --strip-unneeded /opt/dist/master/* /opt/dist/slave/* /opt/dist/common/tools/*

FROM debian:bookworm AS runtime
ENV DEBIAN_FRONTEND=noninteractive
# libfastrtps2.9 brings libfastcdr1, libfoonathan-memory, libtinyxml2 and libssl3.
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends libfastrtps2.9 libprotobuf32 gnuplot-nox \
      >/dev/null \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb
WORKDIR /opt/teleop
# The same paths as a host build (build/master/teleop-master, ...), and on PATH.
COPY --from=build /opt/dist/ build/
RUN for b in build/master/teleop-master build/slave/teleop-slave build/common/tools/*; do \
      if ldd "$b" | grep 'not found'; then echo "$b: a library is missing" >&2; exit 1; fi; \
      ln -s "/opt/teleop/$b" "/usr/local/bin/$(basename "$b")"; \
    done \
 && mkdir -p out && chmod 1777 out
COPY deploy/profiles deploy/profiles
COPY deploy/scenarios deploy/scenarios
COPY deploy/docker/entrypoint.sh /usr/local/bin/teleop-entrypoint
# Outputs go under /opt/teleop/out (docker-compose.yml mounts a host directory there).
VOLUME ["/opt/teleop/out"]
# The sides talk Fast DDS over UDPv4 with unicast discovery (--peer): the RTPS well-known ports
# of domain D are 7400 + 250 D + {0, 1, 10 + 2 p, 11 + 2 p} for participant p (not published:
# the two containers share a bridge network).
STOPSIGNAL SIGTERM
ENTRYPOINT ["teleop-entrypoint"]
CMD ["teleop-master", "--help"]
