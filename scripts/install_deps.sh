#!/usr/bin/env bash
# Installs the Debian 12 packages DeepAAT builds and runs with. Idempotent.
#   scripts/install_deps.sh            everything (training included)
#   scripts/install_deps.sh --runtime  all but libtorch (~1 GB): enough to build
#       with -DDEEPAAT_WITH_TORCH=OFF and run mapper/predict/simulate/...
#       (not `deepaat train` / `convert_weights`)
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
RUNTIME_ONLY=0
case "${1:-}" in
  "") ;;
  --runtime) RUNTIME_ONLY=1 ;;
  *) echo "usage: $0 [--runtime]" >&2; exit 2 ;;
esac
TRAINING_PACKAGES=(libtorch-dev)
PACKAGES=(
  build-essential cmake pkg-config ccache git clang-format
  colmap
  libceres-dev libgoogle-glog-dev libeigen3-dev
  libopencv-dev
  libgeographiclib-dev
  libflann-dev
  libsqlite3-dev sqlite3
  libexiv2-dev
  libgtest-dev
  libcli11-dev nlohmann-json3-dev
  libtcmalloc-minimal4 libgoogle-perftools-dev
  libopenblas0-pthread libopenblas-pthread-dev
  libssl-dev
  xvfb
  time jq bc
  imagemagick libimage-exiftool-perl
)
if [ "$RUNTIME_ONLY" -eq 0 ]; then PACKAGES+=("${TRAINING_PACKAGES[@]}"); fi
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "install_deps: installing ${missing[*]}"
$SUDO apt-get update
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
