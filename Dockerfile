# Multi-stage build of the release binary; slim runtime, non-root.
# The base images are build arguments only so that a machine without
# Docker Hub can stand in its own builds of them (tools/reliability/
# container.py does); the defaults are the official images.
ARG BUILD_IMAGE=rust:1-slim-bookworm
ARG RUNTIME_IMAGE=debian:bookworm-slim

FROM ${BUILD_IMAGE} AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock build.rs ./
COPY src ./src
COPY benches ./benches
COPY assets ./assets
RUN cargo build --release --locked --bin headneck

FROM ${RUNTIME_IMAGE}
# The group by number too: useradd --user-group would give a system
# group outside 10001 (system gids stop at 999).
RUN groupadd --system --gid 10001 headneck \
    && useradd --system --uid 10001 --gid 10001 --no-create-home headneck \
    && mkdir -p /data && chown 10001:10001 /data
COPY --from=build /src/target/release/headneck /usr/local/bin/headneck
# Numeric, so that Kubernetes' runAsNonRoot can verify it.
USER 10001:10001
ENV HEADNECK_ADDR=0.0.0.0:8080 \
    HEADNECK_DATA_DIR=/data \
    HEADNECK_LOG_FORMAT=json
VOLUME ["/data"]
EXPOSE 8080
# Healthy means alive (GET /healthz), which it is from the first moment,
# also while it waits --database-wait-s for its database: it serves once
# GET /readyz answers 200. The start period covers the process's start.
HEALTHCHECK --interval=15s --timeout=6s --start-period=70s --retries=3 \
    CMD ["headneck", "healthcheck"]
ENTRYPOINT ["headneck"]
CMD ["serve"]
