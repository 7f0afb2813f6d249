#!/usr/bin/env bash
# Installs every Debian package mien needs to build, run and test (Debian 12,
# x86-64 or arm64). Safe to run again: apt skips what is already there.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git python3 python3-venv
  clang libclang-rt-14-dev libfuzzer-14-dev
  # firmware app and drivers
  libopencv-dev opencv-data libdlib-dev libdlib-data libceres-dev
  libgpiod-dev libcamera-dev libtomlplusplus-dev libjpeg62-turbo-dev libsodium-dev
  # host (nlohmann-json: the recording reader, host/replay; meshoptimizer: glTF
  # files with EXT_meshopt_compression)
  libglm-dev libosmesa6-dev libglfw3-dev libtinygltf-dev liblo-dev nlohmann-json3-dev
  libmeshoptimizer-dev
  # tests and benchmarks (xvfb: the window renderer's test without a screen)
  libgtest-dev libgmock-dev libbenchmark-dev valgrind xvfb
  # the face-state tools' convention tests (tests/tools)
  python3-numpy python3-scipy python3-pil
  # the Debian packages' check (tests/package): dpkg-shlibdeps, lintian, adduser
  dpkg-dev lintian adduser
)
# Cross-building the core for aarch64 and running it under qemu only makes
# sense on a machine that is not already aarch64.
if [ "$(uname -m)" != "aarch64" ]; then
  packages+=(g++-aarch64-linux-gnu qemu-user-static)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "mien: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "mien: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
echo "mien: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
