# Two tiers and two maps (server/README.md "Maps", "Deployment"): nginx
# routes each call by its x-placerec-map metadata to the index server of
# its map (a and b, each with its database on a volume of its own), and the
# index servers send every frame's extraction to the stateless extractors,
# round robin over the addresses the name `extractor` resolves to. From the
# repository root:
#
#   docker compose -f docker/compose.yaml up --build --scale extractor=3
#   docker compose -f docker/compose.yaml exec index-a placerec stats --map a
#
# Robots and operators connect to nginx on 127.0.0.1:50050 and name their
# map: `placerec submit --server 127.0.0.1:50050 --map a ...`. The ports
# are published on the host's loopback only: this file serves plaintext
# (--insecure); server/README.md ("Docker") says how to add TLS and tokens.
#
# More extractors: `--scale extractor=N`. The index servers resolve
# `extractor` again when a connection to one ends; the extractors'
# --max-connection-age=60 ends each connection within a minute, so new
# replicas get frames within about a minute.

x-placerec-image: &placerec-image
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: placerec:latest
  # SIGTERM lets in-flight frames finish (--shutdown-grace, 10 s by default).
  stop_grace_period: 30s
  restart: unless-stopped

services:
  nginx:
    build:
      context: nginx
    image: placerec-nginx:latest
    volumes:
      - ./nginx/compose-routes.conf:/etc/placerec/routes.conf:ro
    ports:
      - "127.0.0.1:50050:50050"
    depends_on:
      - index-a
      - index-b
    restart: unless-stopped

  index-a:
    <<: *placerec-image
    command:
      - --maps=a
      - --db=/var/lib/placerec/placerec.db
      - --listen=0.0.0.0:50051
      - --metrics-listen=0.0.0.0:9464
      - --insecure
      - --extractors=dns:///extractor:50052
      - --workers=4
    volumes:
      - placerec-a:/var/lib/placerec
    depends_on:
      - extractor
    healthcheck:
      # SERVING only once map a's index has been rebuilt from its database.
      # (A string, run by /bin/sh: podman-compose 1.0.3 consumes a list's
      # "CMD" for the first replica of a service and fails the second.)
      test: placerec health --server 127.0.0.1:50051 --timeout 3
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 120s

  index-b:
    <<: *placerec-image
    command:
      - --maps=b
      - --db=/var/lib/placerec/placerec.db
      - --listen=0.0.0.0:50051
      - --metrics-listen=0.0.0.0:9464
      - --insecure
      - --extractors=dns:///extractor:50052
      - --workers=4
    volumes:
      - placerec-b:/var/lib/placerec
    depends_on:
      - extractor
    healthcheck:
      test: placerec health --server 127.0.0.1:50051 --timeout 3
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 120s

  extractor:
    <<: *placerec-image
    # Two by default; `docker compose up --scale extractor=N` overrides it.
    # (podman-compose 1.0.3 accepts --scale but ignores it: it reads only
    # deploy.replicas.)
    deploy:
      replicas: 2
    command:
      - --role=extractor
      - --listen=0.0.0.0:50052
      - --metrics-listen=0.0.0.0:9464
      - --insecure
      - --workers=2
      - --max-connection-age=60
    healthcheck:
      test: placerec health --server 127.0.0.1:50052 --timeout 3
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 30s

volumes:
  placerec-a:
  placerec-b:
