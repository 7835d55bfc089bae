# covplan image: covplan-server with its converter covplan-convert, covplan (CLI) and covplan-robot.
#
#   podman build -f docker/Dockerfile -t covplan:dev .              (or docker build)
#   --build-arg BASE_IMAGE=localhost/covplan-base:bookworm           where no registry is reached
#   --build-arg RUN_TESTS=1                                           build and run the tests too
#
# Build stage: Debian 12 with the project's own scripts/install-deps.sh (Debian packages, then
# web-ifc and three from npm), Release build with Ninja, `cmake --install` into /out. Runtime stage: the
# same base with only the shared libraries the binaries link (ldd + dpkg in the build stage, so
# the list never goes stale), Node.js and the IFC reader (share/covplan/ifc/, found by the
# binaries from bin/), the DejaVu fonts the storey maps' text is set in, a non-root user and
# /data.
ARG BASE_IMAGE=debian:bookworm-slim

FROM ${BASE_IMAGE} AS build
ARG RUN_TESTS=0
ENV DEBIAN_FRONTEND=noninteractive
COPY scripts/install-deps.sh /src/scripts/install-deps.sh
RUN COVPLAN_DEPS_BROWSER=$RUN_TESTS bash /src/scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
WORKDIR /src
# Again with the checkout in place: web-ifc (the IFC reader) from the context's node_modules
# when it is there at the locked version (docker/build-local.sh puts it there), else npm ci.
RUN COVPLAN_DEPS_BROWSER=$RUN_TESTS bash scripts/install-deps.sh && rm -rf build \
 && if [ "$RUN_TESTS" = 1 ]; then tests=ON; else tests=OFF; fi \
 && cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCOVPLAN_BUILD_TESTS=$tests -DCOVPLAN_BUILD_BENCH=OFF \
 && cmake --build build \
 && if [ "$RUN_TESTS" = 1 ]; then ctest --test-dir build --output-on-failure -j"$(nproc)"; fi
# The programs and what they read at run time, as CMake's install rules lay them out.
RUN cmake --install build --prefix /out \
 && test -f /out/share/covplan/ifc/node_modules/web-ifc/package.json \
 && test -f /out/share/covplan/viewer/three/build/three.module.js \
 && bash docker/runtime-packages.sh /out/bin/* > /out/runtime-packages.txt \
 && echo nodejs >> /out/runtime-packages.txt \
 && echo fonts-dejavu-core >> /out/runtime-packages.txt \
 && echo "runtime packages: $(tr '\n' ' ' < /out/runtime-packages.txt)"

FROM ${BASE_IMAGE} AS runtime
ENV DEBIAN_FRONTEND=noninteractive
COPY --from=build /out/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update -qq \
 && xargs -a /tmp/runtime-packages.txt apt-get install -y -qq --no-install-recommends >/dev/null \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin covplan \
 && mkdir -p /data && chown covplan:covplan /data
COPY --from=build /out/bin/ /usr/local/bin/
COPY --from=build /out/share/covplan/ /usr/local/share/covplan/
RUN ! ldd /usr/local/bin/covplan* | grep "not found"
USER covplan
VOLUME ["/data"]
# 50051: gRPC (ModelService, PlanningService, ExecutionService, grpc.health.v1); 9090: metrics.
EXPOSE 50051 9090
HEALTHCHECK --interval=10s --timeout=5s --start-period=10s --retries=3 \
  CMD ["covplan", "health", "--server", "127.0.0.1:50051", "--timeout", "3"]
# The server's settings come from the environment (COVPLAN_SERVER_<FLAG>), so Kubernetes
# ConfigMaps and compose files set them without repeating the command line.
ENV COVPLAN_SERVER_LISTEN=0.0.0.0:50051 \
    COVPLAN_SERVER_DATA_DIR=/data \
    COVPLAN_SERVER_METRICS_LISTEN=0.0.0.0:9090 \
    COVPLAN_SERVER_LOG_FORMAT=json
ENTRYPOINT ["covplan-server"]
