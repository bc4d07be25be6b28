# A lab of benches in containers (issue 17): the service on PostgreSQL, and one bench agent
# beside its twin. On real benches the agent runs on each bench's own PC instead (docs/deploy.md:
# systemd, real-time scheduling, an isolated CPU for the loop). Checked by `make test`
# (tests/test_deploy.py: `docker-compose config`); no Docker engine runs on the build machines.
#
#   cp your.crt certs/service.crt; cp your.key certs/service.key; cp your-ca.crt certs/ca.crt
#   export POSTGRES_PASSWORD=… TRACKBENCH_ADMIN_PASSWORD=… TRACKBENCH_PUBLIC_ORIGIN=https://lab:8443
#   docker compose up -d postgres service
#   # as admin: POST /api/v1/tokens {"name": "bench-lab-1", "role": "bench"}; then
#   export TRACKBENCH_AGENT_TOKEN=<its token>; docker compose up -d agent
services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_DB: trackbench
      POSTGRES_USER: trackbench
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "trackbench", "-d", "trackbench"]
      interval: 5s
      retries: 12
    restart: unless-stopped

  service:
    build: .
    # no bench of its own: every bench is an agent's
    command: ["trackbench", "serve", "--benches", "0"]
    depends_on:
      postgres:
        condition: service_healthy
    environment:
      TRACKBENCH_ENVIRONMENT: production
      TRACKBENCH_HOST: 0.0.0.0
      TRACKBENCH_COOKIE_SECURE: "true"
      TRACKBENCH_TLS_CERTFILE: /certs/service.crt
      TRACKBENCH_TLS_KEYFILE: /certs/service.key
      TRACKBENCH_PUBLIC_ORIGINS: '["${TRACKBENCH_PUBLIC_ORIGIN:?set TRACKBENCH_PUBLIC_ORIGIN, e.g. https://lab:8443}"]'
      TRACKBENCH_DATABASE_URL: postgresql+psycopg://trackbench:${POSTGRES_PASSWORD}@postgres:5432/trackbench
      TRACKBENCH_ADMIN_PASSWORD: ${TRACKBENCH_ADMIN_PASSWORD:?set a first admin password (12+ characters)}
      TRACKBENCH_DATA_DIR: /data
    volumes:
      - data:/data
      - ./certs:/certs:ro
    ports:
      - "8443:8000"
    restart: unless-stopped

  agent:
    build: .
    # the bench agent with its embedded twin (no --bus); a real bench names its CAN adapter:
    # --bus interface=socketcan,channel=can0 (and network_mode: host, devices for the adapter)
    command: ["trackbench", "agent", "--service", "https://service:8000", "--spool-dir", "/spool"]
    depends_on: [service]
    environment:
      TRACKBENCH_AGENT_TOKEN: ${TRACKBENCH_AGENT_TOKEN:?set the bench token an admin made}
      SSL_CERT_FILE: /certs/ca.crt  # the lab's CA signed the service's certificate
    volumes:
      - spool:/spool  # runs not yet delivered survive a restart of the container
      - ./certs:/certs:ro
    restart: unless-stopped

volumes:
  data:
  pgdata:
  spool:
