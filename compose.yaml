# PostgreSQL + one API node + N workers on one Docker host:
#
#   export ACCRETE_TOKEN=$(openssl rand -hex 16) GIT_COMMIT=$(git rev-parse --short=7 HEAD)
#   docker compose up -d --build --scale worker=4
#   curl -s -X POST localhost:8080/api/v1/sweeps -H "Authorization: Bearer $ACCRETE_TOKEN" \
#        -H 'content-type: application/json' -d @api/examples/sweep.json
#
# The API node computes nothing (`--workers 0`); each `worker` replica is one `accrete work`
# process (its container id is its node id). `docker compose stop worker` sends SIGTERM:
# running runs give their claims back at once and other replicas take them.

x-accrete-env: &accrete-env
  ACCRETE_DATABASE_URL: postgres://accrete:${POSTGRES_PASSWORD:-accrete}@db:5432/accrete
  RUST_LOG: info,sqlx=warn

services:
  db:
    image: postgres:16
    environment:
      POSTGRES_USER: accrete
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-accrete}
      POSTGRES_DB: accrete
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U accrete -d accrete"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  api:
    build:
      context: .
      args:
        GIT_COMMIT: ${GIT_COMMIT:-unknown}
    image: accrete:latest
    command: ["serve", "--workers", "0"]
    environment:
      <<: *accrete-env
      ACCRETE_BIND: 0.0.0.0:8080
      ACCRETE_NODE_ID: api
      ACCRETE_TOKEN: ${ACCRETE_TOKEN:?set ACCRETE_TOKEN to the API token}
    ports:
      - "127.0.0.1:8080:8080"
    depends_on:
      db:
        condition: service_healthy
    restart: unless-stopped
    stop_grace_period: 40s

  worker:
    image: accrete:latest
    command: ["work"]
    environment:
      <<: *accrete-env
      ACCRETE_WORKERS: "1"
      # ACCRETE_THREADS_PER_RUN: "4"     # default: the container's cores / workers
    depends_on:
      db:
        condition: service_healthy
      api:
        condition: service_started
    # `accrete work` has no HTTP listener: the image's /healthz check does not apply.
    healthcheck:
      disable: true
    deploy:
      replicas: 2
      resources:
        limits:
          cpus: "2"
          memory: 4g
    restart: unless-stopped
    stop_grace_period: 40s

volumes:
  pgdata:
