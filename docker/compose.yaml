# The placerec server with its database on a named volume, checked through
# the gRPC health service. From the repository root:
#
#   docker compose -f docker/compose.yaml up --build
#   docker compose -f docker/compose.yaml exec placerec placerec stats
#
# The ports are published on the host's loopback only: this file serves
# plaintext (--insecure). server/README.md ("Docker") says how to add TLS
# and tokens before exposing it further.
services:
  placerec:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: placerec:latest
    command:
      - --db=/var/lib/placerec/placerec.db
      - --listen=0.0.0.0:50051
      - --metrics-listen=0.0.0.0:9464
      - --insecure
      - --workers=2
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:9464:9464"
    volumes:
      - placerec-data:/var/lib/placerec
    healthcheck:
      # SERVING only once the index has been rebuilt from the database.
      test: ["CMD", "placerec", "health", "--server", "127.0.0.1:50051", "--timeout", "3"]
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 120s
    # SIGTERM lets in-flight frames finish (--shutdown-grace, 10 s by default).
    stop_grace_period: 30s
    restart: unless-stopped

volumes:
  placerec-data:
