#!/usr/bin/env bash
# Installs the Debian 12 packages DeepAAT builds and runs with. Idempotent.
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
PACKAGES=(
  build-essential cmake pkg-config ccache git
  colmap
  libtorch-dev
  libceres-dev libeigen3-dev
  libopencv-dev
  libgeographiclib-dev
  libflann-dev
  libsqlite3-dev sqlite3
  libexiv2-dev
  libgtest-dev
  libcli11-dev nlohmann-json3-dev
  libtcmalloc-minimal4 libgoogle-perftools-dev
  libopenblas0-pthread libopenblas-pthread-dev
  xvfb
  time jq bc
  imagemagick libimage-exiftool-perl
)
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
