# One prism-server and N workers:  docker compose -f docker/compose.yaml up --scale worker=4
# Tokens come from the environment (or an .env file next to this file).
services:
  server:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: prism:latest
    command: ["prism-server", "--listen", "0.0.0.0:8080", "--db", "/var/lib/prism/db/prism.db"]
    environment:
      PRISM_SUBMIT_TOKEN: ${PRISM_SUBMIT_TOKEN:?set PRISM_SUBMIT_TOKEN}
      PRISM_WORKER_TOKEN: ${PRISM_WORKER_TOKEN:?set PRISM_WORKER_TOKEN}
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - prism-db:/var/lib/prism/db
    healthcheck:
      test: ["CMD", "curl", "-sf", "http://127.0.0.1:8080/healthz"]
      interval: 10s
      timeout: 3s
    stop_grace_period: 30s

  worker:
    image: prism:latest
    command: ["prism-worker", "--server", "http://server:8080", "--threads", "2",
              "--data-dir", "/var/lib/prism/data", "--models-dir", "/opt/prism/models"]
    environment:
      PRISM_WORKER_TOKEN: ${PRISM_WORKER_TOKEN:?set PRISM_WORKER_TOKEN}
    volumes:
      - prism-data:/var/lib/prism/data
    depends_on:
      server:
        condition: service_healthy
    deploy:
      replicas: 2
    stop_grace_period: 60s

volumes:
  prism-db:
  prism-data:
