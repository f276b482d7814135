#!/usr/bin/env bash
# Installs what smadrive needs from Debian/Ubuntu packages, only if missing.
# Runs apt-get as root, or through sudo when run as a normal user.
set -euo pipefail

pkgs=(build-essential cmake pkg-config libcmocka-dev libeigen3-dev
      python3 python3-numpy python3-matplotlib python3-yaml python3-can python3-canmatrix
      python3-tk python3-argcomplete xvfb xauth
      gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
      cppcheck clang-tidy clang libclang-rt-14-dev
      qemu-system-x86 can-utils busybox-static cpio xz-utils iproute2 util-linux
      binutils libunicorn-dev)
# python3-tk is smactl scope's window (matplotlib TkAgg), xvfb and xauth
# run it headless in the tests (xvfb-run), python3-argcomplete completes
# smactl's options in bash (docs/smactl_api.md).
# The last lines: tests/socketcan (docs/socketcan.md). qemu-system-x86 boots
# tools/vm's VM where the kernel has no vcan; busybox-static, cpio, xz-utils
# and binutils (readelf) build its initramfs and kernel; can-utils (candump,
# cansend, cangen) are the clients on the bus; iproute2 makes native vcans;
# util-linux has flock (one cache build at a time). The VM's kernel is not
# installed: tools/vm/prepare.sh downloads Debian's linux-image package into
# a cache with apt-get download (the reason is in that script).
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -eq 0 ]; then
  echo "setup: all packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
if [ "$(id -u)" -eq 0 ]; then SUDO=(); else SUDO=(sudo); fi
"${SUDO[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
