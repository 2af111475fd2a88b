#!/usr/bin/env bash
# Idempotent set-up of everything Lagoon needs on a fresh Debian 12 machine:
# system packages (Vulkan/lavapipe, OpenCV, clang for bindgen) and a Python
# virtual environment at .venv holding the pinned ONNX Runtime whose
# libonnxruntime.so Lagoon loads at run time. Safe to run any number of times.
set -euo pipefail

repo_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
ort_version=1.31.1
apt_packages=(
  build-essential pkg-config clang libclang-dev
  mesa-vulkan-drivers libvulkan1 libegl1 libgl1-mesa-dri
  libopencv-dev
  python3 python3-venv python3-pip
  fonts-dejavu-core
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
if ! "$venv/bin/python" -c "import onnxruntime, sys; sys.exit(onnxruntime.__version__ != '$ort_version')" 2>/dev/null; then
  echo "setup: creating $venv with onnxruntime==$ort_version"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "onnxruntime==$ort_version"
fi
echo "setup: ok (ONNX Runtime $ort_version in $venv)"
