# A local covplan stack: the server with its data in a named volume, gRPC and metrics on
# 127.0.0.1 only.
#   podman-compose -f docker/compose.yaml up -d      (or: docker compose -f docker/compose.yaml up -d)
#   covplan health --server 127.0.0.1:50051
# Where no registry is reachable, build the image first with docker/build-local.sh; compose then
# uses localhost/covplan:dev as it is.
services:
  covplan:
    image: localhost/covplan:dev
    build:
      context: ..
      dockerfile: docker/Dockerfile
      args:
        BASE_IMAGE: ${BASE_IMAGE:-debian:bookworm-slim}
    environment:  # the image sets the listen addresses, /data and JSON logs
      COVPLAN_SERVER_WORKERS: ${COVPLAN_WORKERS:-2}
    ports:
      - "127.0.0.1:${COVPLAN_GRPC_PORT:-50051}:50051"
      - "127.0.0.1:${COVPLAN_METRICS_PORT:-9090}:9090"
    volumes:
      - covplan-data:/data
    ulimits:
      nofile: {soft: 16384, hard: 16384}
      nproc: {soft: 16384, hard: 16384}
    stop_grace_period: 15s
    restart: unless-stopped

volumes:
  covplan-data: {}
