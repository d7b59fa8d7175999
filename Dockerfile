# syntax=docker/dockerfile:1
# accrete: the sweep service and its workers in one small image.
#
#   docker build --build-arg GIT_COMMIT="$(git rev-parse --short=7 HEAD)" -t accrete .
#   docker run --rm -p 8080:8080 -v accrete-data:/var/lib/accrete accrete          # API + 1 worker, SQLite
#   docker run --rm -e ACCRETE_DATABASE_URL=postgres://... accrete work             # a worker only
#
# The entry point is the `accrete` binary; the default command is `serve` (HTTP API and
# workers). `work` runs workers only (no HTTP listener: the health check then only asks
# whether the process is `work`).

FROM rust:1-slim-bookworm AS build
WORKDIR /src
# The commit goes into every result's code version (there is no .git in the context).
ARG GIT_COMMIT=unknown
ENV ACCRETE_GIT_COMMIT=${GIT_COMMIT}
COPY . .
# No debug info in the image's binary (the release profile keeps line tables for local
# profiling).
ENV CARGO_PROFILE_RELEASE_DEBUG=false CARGO_PROFILE_RELEASE_STRIP=debuginfo
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    cargo build --release --locked --bin accrete \
 && install -m 0755 target/release/accrete /usr/local/bin/accrete

FROM debian:bookworm-slim AS runtime
# curl only for the health check; the binary itself needs nothing beyond glibc (no TLS:
# put the database on a private network or behind a TLS proxy).
RUN apt-get update \
 && apt-get install -y --no-install-recommends curl=7.88.* \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/accrete --create-home accrete
COPY --from=build /usr/local/bin/accrete /usr/local/bin/accrete
USER 10001:10001
WORKDIR /var/lib/accrete
VOLUME ["/var/lib/accrete"]
ENV ACCRETE_BIND=0.0.0.0:8080 \
    ACCRETE_DATABASE_URL=sqlite:///var/lib/accrete/accrete.db
EXPOSE 8080
# `accrete work` listens on nothing: it is healthy while it runs (PID 1 is the binary).
HEALTHCHECK --interval=15s --timeout=3s --start-period=10s --retries=3 \
  CMD ["sh", "-c", "tr '\\0' ' ' < /proc/1/cmdline | grep -q ' work' || exec curl --fail --silent --show-error --max-time 2 http://127.0.0.1:8080/healthz"]
# SIGTERM (docker stop) gives running claims back; allow it the grace period
# (`docker stop -t 40`, stop_grace_period in compose).
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/accrete"]
CMD ["serve"]
