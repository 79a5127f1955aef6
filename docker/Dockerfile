# tagsight in a container: built in a full Rust image, run in a slim Debian one as a non-root
# user, with the database on a volume. Build from the repository root:
#   docker build -f docker/Dockerfile -t tagsight .

# The toolchain the project is built and tested with; the crate's MSRV is older.
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY migrations ./migrations
COPY static ./static
COPY benches ./benches
RUN cargo build --release --locked --bin tagsight

FROM debian:bookworm-slim
# A fixed uid, so the volume's ownership is the same on every host.
RUN useradd --system --uid 10001 --user-group --home-dir /var/lib/tagsight --create-home tagsight
COPY --from=build /src/target/release/tagsight /usr/local/bin/tagsight
# The pages are served from the path the build saw (the crate's directory), so they go there.
COPY --from=build /src/static /src/static
USER 10001:10001
ENV TAGSIGHT_BIND=0.0.0.0:8080 \
    TAGSIGHT_DATABASE=/var/lib/tagsight/tagsight.db \
    TAGSIGHT_URL=http://127.0.0.1:8080
VOLUME ["/var/lib/tagsight"]
WORKDIR /var/lib/tagsight
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=10s --retries=3 \
    CMD ["tagsight", "healthcheck"]
ENTRYPOINT ["tagsight"]
CMD ["serve"]
