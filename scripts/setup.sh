#!/usr/bin/env bash
# Idempotent set-up of everything Lagoon needs on a fresh Debian 12 machine:
# system packages (Vulkan/lavapipe, OpenCV, clang for bindgen) and a Python
# virtual environment at .venv holding the pinned ONNX Runtime whose
# libonnxruntime.so Lagoon loads at run time, and the pinned pycocotools and
# PyYAML that the dataset tests check the COCO and YOLO files with, and the
# official mcap reader the mission test reads mission.mcap with, Foxglove's
# official protobuf schemas and a WebSocket client (scripts/interop/*.py); then the `lagoon` Python package (python/, built
# with the pinned maturin from this checkout, with the pinned gymnasium,
# pytest and torch its tests use: torch from PyPI brings its CUDA libraries,
# about 3 GB, unused on a CPU), and the pinned Ray that scripts/ray_sweep.py runs
# shards on. Safe to run any number of times.
set -euo pipefail

repo_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ort_version=1.31.1
python_packages=(
  "onnxruntime==$ort_version"
  "numpy==2.4.6"
  "pycocotools==2.0.11"
  "PyYAML==6.0.3"
  "mcap==1.6.0"
  # scripts/interop/foxglove_*.py: the Foxglove logs against the official schemas, and a
  # client of the live WebSocket server.
  "mcap-protobuf-support==0.6.0"
  "foxglove-schemas-protobuf==0.4.0"
  "jsonschema==4.26.0"
  "websocket-client==1.9.2"
  "maturin==1.16.0"
  "gymnasium==1.4.0"
  "pytest==9.2.0"
  "torch==2.15.0"
  "ray==2.60.0"
  "rosbags==0.11.9"
  # hydro/bem.py: the BEM coefficients (hydro/CARD.md); the tables' tests need numpy only.
  "capytaine==3.0.0"
  "scipy==1.17.1"
  "pandas==2.3.3"
  "xarray==2026.9.0"
)
apt_packages=(
  build-essential pkg-config clang libclang-dev
  mesa-vulkan-drivers libvulkan1 libegl1 libgl1-mesa-dri
  libopencv-dev
  python3 python3-venv python3-pip
  fonts-dejavu-core
  # roslibrust's HTTP client (the ROS 1 bridge) links OpenSSL.
  libssl-dev
  # The ROS 1 bridge's tests: a real roscore and rospy nodes with the standard messages;
  # genpy generates the vision_msgs classes Debian does not ship.
  ros-core python3-rospy python3-std-msgs python3-geometry-msgs python3-sensor-msgs
  python3-nav-msgs python3-tf2-msgs python3-rosgraph-msgs python3-genpy python3-genmsg
)

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

missing=()
for pkg in "${apt_packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing apt packages: ${missing[*]}"
  as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo not found; install the Rust toolchain (https://rustup.rs) first" >&2
  exit 1
fi

venv="$repo_root/.venv"
# Exit status 0 only when every pinned package is installed at its version.
have_pinned() {
  "$venv/bin/python" - "${python_packages[@]}" <<'EOF' 2>/dev/null
import sys
from importlib.metadata import version
sys.exit(any(version(n) != v for n, v in (p.split("==") for p in sys.argv[1:])))
EOF
}
if ! have_pinned; then
  echo "setup: installing ${python_packages[*]} into $venv"
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "${python_packages[@]}"
  have_pinned || { echo "setup: $venv does not hold ${python_packages[*]}" >&2; exit 1; }
fi
# The lagoon package, rebuilt from this checkout every time (an incremental release build
# in cargo's target directory, CARGO_TARGET_DIR or target/, which `cargo test --release`
# shares) and installed into the venv; `import lagoon` then runs this tree's code.
wheels=$(mktemp -d)
trap 'rm -rf "$wheels"' EXIT
"$venv/bin/maturin" build --quiet --release --auditwheel skip \
  --interpreter "$venv/bin/python" -m "$repo_root/python/Cargo.toml" -o "$wheels"
"$venv/bin/pip" install --quiet --disable-pip-version-check --force-reinstall --no-deps \
  "$wheels"/lagoon-*.whl
echo "setup: ok (${python_packages[*]} and the lagoon package in $venv)"
