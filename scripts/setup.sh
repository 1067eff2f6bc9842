#!/usr/bin/env bash
# Installs the Debian packages the project needs (only the missing ones) and builds it.
#   scripts/setup.sh [--build-dir DIR] [--type Release|Debug|RelWithDebInfo] [--sanitize] [--no-build]
# Runs as root on Debian 12 (apt-get); as another user, missing packages are reported instead.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="$ROOT/build/release"
BUILD_TYPE=Release
SANITIZE=OFF
DO_BUILD=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) BUILD_DIR="$2"; shift 2 ;;
    --type) BUILD_TYPE="$2"; shift 2 ;;
    --sanitize) SANITIZE=ON; shift ;;
    --no-build) DO_BUILD=0; shift ;;
    *) echo "setup.sh: unknown option $1" >&2; exit 2 ;;
  esac
done

# Build tools and libraries (all from Debian 12 main).
PACKAGES=(
  g++ cmake ninja-build pkg-config git clang-format
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools glslang-tools
  libglm-dev libtinygltf-dev libtinyobjloader-dev libembree-dev libmeshoptimizer-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev libstb-dev libxxhash-dev
  libglfw3-dev xvfb xauth xdotool
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [[ ${#missing[@]} -gt 0 ]]; then
  if [[ $(id -u) -ne 0 ]]; then
    echo "setup.sh: missing Debian packages (run as root to install): ${missing[*]}" >&2
    exit 1
  fi
  echo "setup.sh: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if [[ $DO_BUILD -eq 1 ]]; then
  cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE" \
        -DCOAB_SANITIZE="$SANITIZE" -DCOAB_WERROR=ON >/dev/null
  ninja -C "$BUILD_DIR" -j "$(nproc)" | grep -v '^\[' || true
  test -x "$BUILD_DIR/host/coabstract"
fi
