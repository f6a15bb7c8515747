#!/usr/bin/env bash
# Installs PointDrape's build and test dependencies from Debian 12 packages.
# Idempotent: does nothing when everything is installed. Works as root or as
# a sudo-capable user.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config ccache git
  libtorch-dev libopenblas0-openmp
  libglfw3-dev libimgui-dev libgl-dev libegl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri
  libopencv-dev libtinygltf-dev libglm-dev nlohmann-json3-dev libcli11-dev zlib1g-dev
  libmatio-dev libnanoflann-dev libeigen3-dev libcgal-dev
  libgtest-dev libgmock-dev clang-14 libclang-rt-14-dev libomp-14-dev
  xvfb xauth fonts-dejavu-core shared-mime-info
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup-deps: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null; then SUDO="sudo"; else
      echo "setup-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1
    fi
  fi
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -q
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# libtorch goes through the generic BLAS alternative: make sure it is OpenBLAS
# (the netlib reference BLAS is 10-20x slower for the im2col convolutions).
blas=$(update-alternatives --query libblas.so.3-x86_64-linux-gnu 2>/dev/null | awk '/^Value:/{print $2}')
case "$blas" in
  *openblas*) ;;
  *)
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO update-alternatives --set libblas.so.3-x86_64-linux-gnu /usr/lib/x86_64-linux-gnu/openblas-openmp/libblas.so.3 || true
    $SUDO update-alternatives --set liblapack.so.3-x86_64-linux-gnu /usr/lib/x86_64-linux-gnu/openblas-openmp/liblapack.so.3 || true
    ;;
esac
# The Khronos glTF validator (tests of the .glb export; npm package gltf-validator) in a
# project-local folder. Debian's npm only where there is no node at all (a node from elsewhere,
# e.g. nodesource, brings its own npm and is left alone).
if ! command -v node >/dev/null; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends nodejs npm || true
fi
NPM_DIR="${XDG_CACHE_HOME:-$HOME/.cache}/pointdrape/npm"
if command -v node >/dev/null && command -v npm >/dev/null && [ ! -d "$NPM_DIR/node_modules/gltf-validator" ]; then
  echo "setup-deps: installing gltf-validator into $NPM_DIR"
  npm install --silent --no-audit --no-fund --prefix "$NPM_DIR" gltf-validator || echo "setup-deps: gltf-validator not installed (its test is skipped)" >&2
fi
echo "setup-deps: all dependencies present"
