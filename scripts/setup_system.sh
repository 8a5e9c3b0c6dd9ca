#!/usr/bin/env bash
# Debian packages the project needs at run time, installed only when missing:
#  - libusb-1.0-0: open3d-cpu does not import without it;
#  - libosmesa6 and libegl1: offscreen MuJoCo rendering without a GPU (pose6daug.runtime picks EGL or OSMesa).
set -euo pipefail
need=()
for pkg in libusb-1.0-0 libosmesa6 libegl1 libgl1; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "installing Debian packages: ${need[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}"
fi
