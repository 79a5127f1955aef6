# tagsight with its database volume. The first `docker compose up` creates an admin token
# before the server starts (a server bound beyond loopback refuses to start without one) and
# prints it once: read it with `docker compose logs bootstrap`. Later runs find the marker on
# the volume and create none.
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

volumes:
  tagsight-data:
