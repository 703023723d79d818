# prism: build stage, then a slim runtime image with prism-server, prism-worker and the shipped models.
#   docker build -f docker/Dockerfile -t prism .
#   docker run --rm -p 8080:8080 -e PRISM_SUBMIT_TOKEN=... -e PRISM_WORKER_TOKEN=... prism \
#     prism-server --listen 0.0.0.0:8080 --db /var/lib/prism/prism.db
FROM debian:12 AS build
WORKDIR /src
COPY scripts/install-deps scripts/install-deps
RUN scripts/install-deps && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DPRISM_NATIVE=OFF -DPRISM_WITH_TRAINING=OFF \
      -DPRISM_BUILD_TESTS=OFF -DPRISM_BUILD_BENCHMARKS=OFF \
 && cmake --build /build -j"$(nproc)" --target prism-server prism-worker \
 && mkdir -p /src/models

FROM debian:12-slim AS runtime
# Runtime libraries of the two binaries (ldd); Mesa's EGL gives the Cube renderer a headless context.
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends \
      ca-certificates curl libcpp-httplib0.11 libspdlog1.10 libfmt9 libsqlite3-0 libssl3 libgsl27 \
      libhdf5-103-1 libbox2d2 libmujoco2.2.2 libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 \
      libegl1 libegl-mesa0 libgl1-mesa-dri libopenblas0-pthread \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --home-dir /var/lib/prism --create-home prism
COPY --from=build /build/server/prism-server /build/worker/prism-worker /usr/local/bin/
COPY --from=build /src/models /opt/prism/models
USER prism
WORKDIR /var/lib/prism
ENV PRISM_DB=/var/lib/prism/prism.db
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s CMD curl -sf http://127.0.0.1:8080/healthz || exit 1
CMD ["prism-server", "--listen", "127.0.0.1:8080"]
