# Local setups of mmplan (docs/deploy.md). Run from the repository root:
#
#   PostgreSQL (default services: mmplan + postgres). The postgres service creates the
#   database mmplan owned by the role mmplan; mmplan migrates it at start-up.
#     docker compose -f deploy/docker-compose.yml up --build
#
#   SQLite, one node (profile "sqlite"; naming the service starts only it):
#     docker compose -f deploy/docker-compose.yml --profile sqlite up --build mmplan-sqlite
#
# Both publish on the host's loopback only. Inside the container mmplan listens on 0.0.0.0, so
# it needs a token: MMPLAN_TOKENS holds the local-development token `mmplan-local-token`
# (role admin), e.g. curl -H 'Authorization: Bearer mmplan-local-token' localhost:8080/v1/jobs.
# Replace it (`mmplan token hash`) before publishing the port anywhere else.
name: mmplan

services:
  postgres:
    image: postgres:16-bookworm
    environment:
      POSTGRES_USER: mmplan
      # Local development only.
      POSTGRES_PASSWORD: mmplan-local
      POSTGRES_DB: mmplan
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U mmplan -d mmplan"]
      interval: 5s
      timeout: 3s
      retries: 12
      start_period: 10s
    volumes:
      - postgres-data:/var/lib/postgresql/data
    restart: unless-stopped

  mmplan:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: mmplan:0.1.0
    depends_on:
      postgres:
        condition: service_healthy
    environment:
      # sslmode=disable: the compose network is local (see docs/deploy.md for TLS).
      DATABASE_URL: postgres://mmplan:mmplan-local@postgres:5432/mmplan?sslmode=disable
      MMPLAN_LOG_FORMAT: json
      # Local development only: the sha256 of `mmplan-local-token`.
      MMPLAN_TOKENS: local:admin:bc4b1d1437444ec7de796b1efc51a4aa343dd6f9498320c0b861024208bce319
    ports:
      - "127.0.0.1:8080:8080"
    # Longer than MMPLAN_DRAIN_SECONDS (15 s): running jobs drain before the SIGKILL.
    stop_grace_period: 30s
    restart: unless-stopped

  mmplan-sqlite:
    profiles: ["sqlite"]
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: mmplan:0.1.0
    environment:
      DATABASE_URL: sqlite:///var/lib/mmplan/mmplan.db
      MMPLAN_LOG_FORMAT: json
      MMPLAN_TOKENS: local:admin:bc4b1d1437444ec7de796b1efc51a4aa343dd6f9498320c0b861024208bce319
    volumes:
      - mmplan-data:/var/lib/mmplan
    ports:
      - "127.0.0.1:8081:8080"
    stop_grace_period: 30s
    restart: unless-stopped

volumes:
  postgres-data:
  mmplan-data:
