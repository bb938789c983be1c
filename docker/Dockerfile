# placerec in two stages: the build stage runs the same scripts CI runs
# (scripts/setup.sh, scripts/build.sh) on Debian 12; the runtime stage holds
# only placerec-server, placerec and placerec-load and the shared libraries
# listed in scripts/runtime-packages.txt. Build from the repository root:
#
#   docker build -f docker/Dockerfile -t placerec .
#
# (docker/Dockerfile.dockerignore keeps local build folders out of the context.)

FROM debian:bookworm AS build
WORKDIR /src
COPY . .
# The tests need the shared photos, which are not in the image: CI runs them.
RUN bash scripts/setup.sh && bash scripts/build.sh -DPLACEREC_BUILD_TESTS=OFF

FROM debian:bookworm AS runtime
COPY scripts/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && grep -v '^[[:space:]]*\(#\|$\)' /tmp/runtime-packages.txt \
    | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/placerec --create-home --shell /usr/sbin/nologin placerec
COPY --from=build /src/build/bin/placerec-server /src/build/bin/placerec /src/build/bin/placerec-load /usr/local/bin/
USER placerec
WORKDIR /var/lib/placerec
VOLUME /var/lib/placerec
EXPOSE 50051 9464
ENTRYPOINT ["placerec-server"]
CMD ["--db", "/var/lib/placerec/placerec.db", "--listen", "0.0.0.0:50051", "--metrics-listen", "0.0.0.0:9464"]
