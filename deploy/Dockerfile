# Ashlar on Debian 12 with Mesa lavapipe (Vulkan on the CPU): runs anywhere, no GPU needed.
#   docker build -f deploy/Dockerfile -t ashlar:lavapipe .
#   docker run --rm -v "$PWD/out:/out" ashlar:lavapipe harness /work/tests/suite.toml --out /out
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
# The setup script installs the Vulkan and shaderc packages and merges shaderc's archives.
RUN bash scripts/setup.sh && cargo build --release -p ashlar-cli

FROM debian:bookworm-slim
RUN apt-get update \
    && apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1 ca-certificates \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/ashlar /usr/local/bin/ashlar
# Scenes, suites, goldens and assets, so that the image can run the shipped suite as is.
COPY --from=build /src/scenes /work/scenes
COPY --from=build /src/assets /work/assets
COPY --from=build /src/tests/suite.toml /work/tests/suite.toml
COPY --from=build /src/tests/golden /work/tests/golden
WORKDIR /work
ENTRYPOINT ["ashlar"]
CMD ["info"]
