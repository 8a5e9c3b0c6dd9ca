#!/usr/bin/env bash
# Debian packages the project needs, installed (as root) only when missing:
#  - libusb-1.0-0: open3d-cpu does not import without it;
#  - libosmesa6, libegl1, libgl1: offscreen MuJoCo rendering without a GPU (pose6daug.core.runtime picks EGL or OSMesa);
#  - slurm-wlm and munge: tests/test_slurm.py submits the workflow to a Slurm it starts on localhost.
# Not root: prints what to install and goes on (the tests that need a missing package fail or skip and say why).
set -euo pipefail
need=()
for pkg in libusb-1.0-0 libosmesa6 libegl1 libgl1 slurm-wlm munge; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need+=("$pkg")
done
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null 2>&1; then
  echo "setup_system.sh: not installing (needs root and apt-get) the missing Debian packages: ${need[*]}"
  echo "  as root: apt-get install --no-install-recommends ${need[*]}"
  exit 0
fi
echo "installing Debian packages: ${need[*]}"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}"; } >"$log" 2>&1; then
  cat "$log" >&2
  exit 1
fi
