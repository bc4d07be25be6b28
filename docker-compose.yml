# The service and the bench twin. The twin's CAN hub listens on loopback only, so the API shares
# the twin's network namespace (network_mode: service:twin) and reaches it on 127.0.0.1; the API
# itself is published on the host's loopback only. On a lab network, put HTTPS in front.
#
#   docker compose up                      # SQLite in the `data` volume
#   docker compose --profile postgres up   # PostgreSQL instead (a lab with many benches)
services:
  twin:
    build: .
    command: ["trackbench", "twin", "--port", "29536"]
    ports:
      - "127.0.0.1:8000:8000"  # the API's port: it lives in this network namespace
    restart: unless-stopped

  api:
    build: .
    network_mode: "service:twin"
    depends_on: [twin]
    environment:
      TRACKBENCH_ENVIRONMENT: production
      TRACKBENCH_HOST: 0.0.0.0  # inside the namespace; the host sees 127.0.0.1:8000 only
      TRACKBENCH_COOKIE_SECURE: "true"  # browsers treat http://localhost as secure
      TRACKBENCH_BUS: interface=socketcand,host=127.0.0.1,port=29536,channel=trackbench0
      TRACKBENCH_DATA_DIR: /data
      TRACKBENCH_ADMIN_PASSWORD: ${TRACKBENCH_ADMIN_PASSWORD:?set a first admin password (12+ characters)}
      TRACKBENCH_DATABASE_URL: ${TRACKBENCH_DATABASE_URL:-}
    volumes:
      - data:/data
    restart: unless-stopped

  postgres:
    profiles: [postgres]
    image: postgres:16
    environment:
      POSTGRES_DB: trackbench
      POSTGRES_USER: trackbench
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}
    volumes:
      - pgdata:/var/lib/postgresql/data
    # with this profile set, also set for the api:
    # TRACKBENCH_DATABASE_URL=postgresql+psycopg://trackbench:$POSTGRES_PASSWORD@127.0.0.1:5432/trackbench
    network_mode: "service:twin"

volumes:
  data:
  pgdata:
