# syntax=docker/dockerfile:1
#
# mmplan service image. Build from the repository root (the build context must be the root so
# that Cargo.toml, Cargo.lock, src/ and migrations/ are in it; `.dockerignore` at the root keeps
# target/ and databases out):
#
#   docker build -f docker/Dockerfile -t mmplan:0.1.0 .
#   docker run --rm -p 8080:8080 -v mmplan-data:/var/lib/mmplan mmplan:0.1.0
#
# See docs/deploy.md. tests/deploy_manifests.rs checks this file (user, volume, health check,
# ports, pinned images, environment variables) without a Docker engine.

############################ builder ############################
FROM rust:1.95-bookworm AS builder
WORKDIR /src

# Dependency layer: build every dependency against stub targets, so that this layer is rebuilt
# only when Cargo.toml or Cargo.lock change, not on every source edit. Cargo checks that the
# library, the binary and the [[bench]] files exist, hence the stubs. (The test-only
# `demo-server` example under tests/ is neither copied nor built: `cargo build` skips examples,
# and cargo accepts a missing example whose path is declared.)
COPY Cargo.toml Cargo.lock ./
RUN mkdir -p src benches/load benches/service \
 && echo 'fn main() {}' > src/main.rs \
 && touch src/lib.rs \
 && echo 'fn main() {}' > benches/model.rs \
 && echo 'fn main() {}' > benches/optimizer.rs \
 && echo 'fn main() {}' > benches/service/main.rs \
 && echo 'fn main() {}' > benches/cases.rs \
 && echo 'fn main() {}' > benches/layouts.rs \
 && echo 'fn main() {}' > benches/takt.rs \
 && echo 'fn main() {}' > benches/order.rs \
 && echo 'fn main() {}' > benches/quality.rs \
 && echo 'fn main() {}' > benches/load/main.rs \
 && cargo build --release --locked \
 && rm -rf src benches \
    target/release/mmplan target/release/deps/mmplan-* target/release/deps/libmmplan-* \
    target/release/.fingerprint/mmplan-*

# The crate itself. `migrations/` is embedded at compile time (sqlx::migrate!).
COPY src ./src
COPY benches ./benches
COPY migrations ./migrations
RUN touch src/main.rs src/lib.rs \
 && cargo build --release --locked \
 && strip --strip-debug target/release/mmplan \
 && target/release/mmplan --version

############################ runtime ############################
FROM debian:bookworm-slim AS runtime

# ca-certificates for TLS to an external database; no curl: the health check uses bash's
# /dev/tcp (docker/healthcheck.sh).
RUN apt-get update \
 && apt-get install -y --no-install-recommends ca-certificates \
 && rm -rf /var/lib/apt/lists/*

# Non-root user; its home is the data directory that holds the SQLite file.
RUN groupadd --system --gid 10001 mmplan \
 && useradd --system --uid 10001 --gid 10001 --no-create-home \
      --home-dir /var/lib/mmplan --shell /usr/sbin/nologin mmplan \
 && mkdir -p /var/lib/mmplan \
 && chown 10001:10001 /var/lib/mmplan \
 && chmod 0750 /var/lib/mmplan

COPY --from=builder /src/target/release/mmplan /usr/local/bin/mmplan
COPY docker/healthcheck.sh /usr/local/bin/mmplan-healthcheck
RUN chmod 0755 /usr/local/bin/mmplan-healthcheck

# Every variable here is an option of `mmplan serve` (see `mmplan serve --help`).
ENV MMPLAN_LISTEN=0.0.0.0:8080 \
    DATABASE_URL=sqlite:///var/lib/mmplan/mmplan.db

# The SQLite database with its -wal and -shm files.
VOLUME ["/var/lib/mmplan"]
WORKDIR /var/lib/mmplan
USER 10001:10001
EXPOSE 8080

# GET /livez on the port of MMPLAN_LISTEN; exit 0 on HTTP 200.
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
  CMD ["/usr/local/bin/mmplan-healthcheck"]

# SIGTERM (docker stop) drains: /readyz fails, new jobs get 503, running jobs get
# MMPLAN_DRAIN_SECONDS (15 s) and are then re-queued. Give `docker stop` at least 30 s (-t 30).
STOPSIGNAL SIGTERM
ENTRYPOINT ["mmplan"]
CMD ["serve"]
