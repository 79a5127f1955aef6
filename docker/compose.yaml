# tagsight with its database volume. The first `docker compose up` creates an admin token
# before the server starts (a server bound beyond loopback refuses to start without one) and
# prints it once: read it with `docker compose logs bootstrap`. Later runs find the marker on
# the volume and create none.
#
# The `scaled` profile is a cluster instead: two tagsight instances on one PostgreSQL database,
# sharing sites through NATS JetStream (each site runs on one instance at a time; either answers
# for every site, on ports 8081 and 8082). `docker compose --profile scaled up tagsight-1
# tagsight-2`; its admin token is in `docker compose logs bootstrap-scaled`.
name: tagsight

services:
  bootstrap:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: tagsight:latest
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        test -e /var/lib/tagsight/.bootstrapped
        || { tagsight token create --database /var/lib/tagsight/tagsight.db --role admin --name bootstrap
        && touch /var/lib/tagsight/.bootstrapped; }
    volumes:
      - tagsight-data:/var/lib/tagsight
    restart: "no"

  tagsight:
    image: tagsight:latest
    depends_on:
      bootstrap:
        condition: service_completed_successfully
    command: ["serve", "--bind", "0.0.0.0:8080", "--database", "/var/lib/tagsight/tagsight.db"]
    ports:
      - "8080:8080"
    volumes:
      - tagsight-data:/var/lib/tagsight
    restart: unless-stopped

  postgres:
    image: postgres:16
    profiles: ["scaled"]
    environment:
      POSTGRES_USER: tagsight
      POSTGRES_PASSWORD: tagsight
      POSTGRES_DB: tagsight
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "tagsight", "-d", "tagsight"]
      interval: 2s
      timeout: 5s
      retries: 30
    restart: unless-stopped

  nats:
    image: nats:2.10
    profiles: ["scaled"]
    command: ["-js", "-sd", "/data"]
    volumes:
      - nats-data:/data
    restart: unless-stopped

  bootstrap-scaled:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: tagsight:latest
    profiles: ["scaled"]
    depends_on:
      postgres:
        condition: service_healthy
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        tagsight token list --database postgres://tagsight:tagsight@postgres:5432/tagsight | grep -q ' bootstrap '
        || tagsight token create --database postgres://tagsight:tagsight@postgres:5432/tagsight --role admin --name bootstrap
    restart: "no"

  tagsight-1:
    image: tagsight:latest
    profiles: ["scaled"]
    depends_on:
      bootstrap-scaled:
        condition: service_completed_successfully
      nats:
        condition: service_started
    command: ["serve", "--bind", "0.0.0.0:8080", "--database", "postgres://tagsight:tagsight@postgres:5432/tagsight", "--nats-url", "nats://nats:4222"]
    ports:
      - "8081:8080"
    restart: unless-stopped

  tagsight-2:
    image: tagsight:latest
    profiles: ["scaled"]
    depends_on:
      bootstrap-scaled:
        condition: service_completed_successfully
      nats:
        condition: service_started
    command: ["serve", "--bind", "0.0.0.0:8080", "--database", "postgres://tagsight:tagsight@postgres:5432/tagsight", "--nats-url", "nats://nats:4222"]
    ports:
      - "8082:8080"
    restart: unless-stopped

volumes:
  tagsight-data:
  postgres-data:
  nats-data:
