# Lagoon in a container: `lagoon` with lavapipe (Mesa's CPU Vulkan) for rendering, or the
# host's GPU through the NVIDIA container toolkit (its Vulkan driver is mounted when
# NVIDIA_DRIVER_CAPABILITIES includes graphics), ONNX Runtime for the detector and Ray for
# scripts/ray_sweep.py. Build from the repository root:
#   docker build -f deploy/Dockerfile -t lagoon .
#   docker run --rm lagoon lagoon dataset --frames 100 --seed 1 --out /tmp/d
# The repository sits at /opt/lagoon in both stages: `lagoon` finds its assets, models and
# the venv's ONNX Runtime by the path it was built at.
FROM rust:1-bookworm AS build
RUN apt-get update \
 && apt-get install -y --no-install-recommends clang libclang-dev libopencv-dev pkg-config \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/lagoon
COPY . .
RUN cargo build --release --locked --bin lagoon

FROM debian:bookworm-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      mesa-vulkan-drivers libvulkan1 libegl1 libgl1-mesa-dri \
      libopencv-core406 libopencv-imgproc406 \
      python3 python3-venv fonts-dejavu-core ca-certificates \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/lagoon
COPY . .
COPY --from=build /opt/lagoon/target/release/lagoon /usr/local/bin/lagoon
# ONNX Runtime and Ray at the versions scripts/setup.sh pins; the build fails if a library
# `lagoon` links is missing.
RUN python3 -m venv .venv \
 && ort=$(sed -n 's/^ort_version=//p' scripts/setup.sh) \
 && ray=$(grep -o '"ray==[^"]*"' scripts/setup.sh | tr -d '"') \
 && .venv/bin/pip install --no-cache-dir "onnxruntime==$ort" "$ray" \
 && if ldd /usr/local/bin/lagoon | grep 'not found'; then exit 1; fi
ENV NVIDIA_DRIVER_CAPABILITIES=compute,utility,graphics
CMD ["lagoon", "--help"]
