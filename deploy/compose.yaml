# A course: N rplab replicas (each with --workers processes) behind Caddy, one Redis for the classroom.
#
#   cd deploy && cp course.env.example course.env    # then set RPLAB_SITE and RPLAB_CLASSROOM_SECRET
#   docker compose --env-file course.env up -d --build
#
# On several machines: run this file's rplab service on each (RPLAB_REDIS pointing at one Redis the
# machines share), and list every machine's address as an upstream in the Caddyfile.
name: rplab

services:
  redis:
    image: redis:7-alpine
    # The classroom's state is live only: nothing to persist.
    command: ["redis-server", "--save", "", "--appendonly", "no"]
    restart: unless-stopped
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 2s
      retries: 5

  rplab:
    build: ..
    image: rplab:latest
    command:
      - "--host=0.0.0.0"
      - "--port=8000"
      - "--workers=${RPLAB_WORKERS:-2}"
      - "--classroom"
      - "--redis=${RPLAB_REDIS:-redis://redis:6379}"
      - "--public-url=https://${RPLAB_SITE:-localhost}"
      - "--max-connections=${RPLAB_MAX_CONNECTIONS:-600}"
    environment:
      # Every replica must know the same presenter's secret.
      RPLAB_CLASSROOM_SECRET: "${RPLAB_CLASSROOM_SECRET:?set RPLAB_CLASSROOM_SECRET in course.env}"
      # Trust X-Forwarded-For/-Proto from the proxy: students' own addresses (per-address caps) and
      # https (Secure cookie). Only the proxy reaches this network; no port is published.
      FORWARDED_ALLOW_IPS: "*"
    deploy:
      replicas: ${RPLAB_REPLICAS:-2}
    depends_on:
      redis:
        condition: service_healthy
    restart: unless-stopped

  proxy:
    image: caddy:2
    ports:
      - "80:80"
      - "443:443"
    environment:
      RPLAB_SITE: "${RPLAB_SITE:-localhost}"
    volumes:
      - ./Caddyfile:/etc/caddy/Caddyfile:ro
      - caddy-data:/data  # certificates
    depends_on:
      - rplab
    restart: unless-stopped

volumes:
  caddy-data: {}
