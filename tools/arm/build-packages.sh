#!/usr/bin/env bash
# The arm64 Debian packages (mien-device, mien-host) from the aarch64 cross
# build against Debian's arm64 packages (tools/arm/make-sysroot.sh), with
# their Depends from those packages' shlibs files (tools/arm/deb_depends.py),
# checked with dpkg-deb and lintian, and run under qemu-user: the packaged
# arm64 mien-device, unpacked with mien-data (architecture all, from the
# build machine's package build), tracks the same frames as the amd64
# package's mien-device and records byte for byte the same.
#
#   tools/arm/build-packages.sh      (packages in build/aarch64-package/packages)
#
# About 6 minutes cold on 2 cores; the sysroot and both builds are cached.
set -euo pipefail
cd "$(dirname "$0")/../.."
jobs=${MIEN_JOBS:-$(nproc)}
t0=$(date +%s)
stamp() { echo "mien arm packages: $* ($(($(date +%s) - t0)) s)"; }
fail() { echo "mien arm packages: FAILED: $*" >&2; exit 1; }

bash tools/arm/make-sysroot.sh
sysroot=$(realpath build/arm64-sysroot)
archives=$(realpath build/arm64-apt/archives)

# The amd64 package build: mien-data, and the reference device.
cmake --preset package >/dev/null
cmake --build --preset package -j"$jobs"
cmake --build build/package -j"$jobs" --target mien-make-sequence
(cd build/package && cpack --config CPackConfig.cmake >cpack.log 2>&1) || { cat build/package/cpack.log >&2; fail "amd64 cpack"; }
stamp "amd64 packages built"

build=build/aarch64-package
cmake --preset aarch64-package >/dev/null
cmake --build --preset aarch64-package -j"$jobs"
stamp "aarch64 mien-device, mien-host, mien-synth-clip built"
dev_deps=$(python3 tools/arm/deb_depends.py --archives "$archives" "$build/firmware/app/mien-device")
host_deps=$(python3 tools/arm/deb_depends.py --archives "$archives" "$build/host/mien-host" "$build/tools/mien-synth-clip")
cmake --preset aarch64-package -DMIEN_DEB_LIB_DEPENDS_DEVICE="$dev_deps" -DMIEN_DEB_LIB_DEPENDS_HOST="$host_deps" >/dev/null
rm -rf "$build/packages"
(cd "$build" && cpack --config CPackConfig.cmake >cpack.log 2>&1) || { cat "$build/cpack.log" >&2; fail "arm64 cpack"; }
version=$(sed -n 's/^project(mien VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
dev=$build/packages/mien-device_${version}_arm64.deb
host=$build/packages/mien-host_${version}_arm64.deb
data=build/package/packages/mien-data_${version}_all.deb
for f in "$dev" "$host" "$data"; do [ -f "$f" ] || fail "no $f"; done
stamp "arm64 packages built"

# dpkg-deb: fields, and every program an AArch64 ELF file.
x=$(mktemp -d)
trap 'rm -rf "$x"' EXIT
for f in "$dev" "$host"; do
  [ "$(dpkg-deb -f "$f" Architecture)" = arm64 ] || fail "$(basename "$f") is not Architecture: arm64"
  case "$(dpkg-deb -f "$f" Depends)" in *"libc6 ("*) ;; *) fail "$(basename "$f"): no library Depends" ;; esac
  dpkg-deb -x "$f" "$x"
done
case "$(dpkg-deb -f "$dev" Depends)" in *libgl*|*osmesa*|*glfw*|*libegl*) fail "arm64 mien-device depends on GL" ;; esac
for b in "$x"/usr/bin/mien-device "$x"/usr/bin/mien-host "$x"/usr/bin/mien-synth-clip; do
  readelf -h "$b" | grep -q "Machine:.*AArch64" || fail "$(basename "$b") is not an AArch64 program"
done
out=$(lintian --no-tag-display-limit "$dev" "$host" 2>&1 || true)
grep -q '^E:' <<<"$out" && { echo "$out" >&2; fail "lintian reports errors"; }
stamp "dpkg-deb and lintian: no errors, $(grep -c '^W:' <<<"$out" || true) warnings"

# Under qemu: the packaged arm64 device against the packaged amd64 one.
dpkg-deb -x "$data" "$x"
amd=$(mktemp -d)
dpkg-deb -x build/package/packages/mien-device_${version}_$(dpkg --print-architecture).deb "$amd"
dpkg-deb -x "$data" "$amd"
frames=30
build/package/tools/mien-make-sequence --image config/samples/astronaut.png --out "$x/frames" \
  --frames "$frames" --size 640x480 --shift 6 >/dev/null
"$amd/usr/bin/mien-device" --camera "file:$x/frames" --record "$x/amd64.jsonl" --quiet
qemu-aarch64-static -L "$sysroot" "$x/usr/bin/mien-device" --camera "file:$x/frames" --record "$x/arm64.jsonl" --quiet
rm -rf "$amd"
[ "$(wc -l <"$x/arm64.jsonl")" -eq "$frames" ] || fail "the arm64 device recorded $(wc -l <"$x/arm64.jsonl") of $frames frames"
cmp -s "$x/amd64.jsonl" "$x/arm64.jsonl" || fail "the arm64 package's device records differently from the amd64 one's"
stamp "the packaged arm64 mien-device under qemu recorded the same $frames frames as the amd64 one, byte for byte"
for f in "$dev" "$host"; do
  echo "  $(basename "$f"): installed size $(dpkg-deb -f "$f" Installed-Size) KiB"
done
