#!/usr/bin/env bash
# Builds an aarch64 sysroot from Debian's arm64 packages, without touching the
# machine's own dpkg state: arm64 -dev packages are not co-installable with
# the amd64 ones (apt would remove libopencv-dev, libceres-dev, ...), so apt
# runs with a private, empty status file and arm64 as its only architecture,
# downloads the closure of what mien-device links, and `dpkg -x` unpacks each
# package into the sysroot.
#
#   tools/arm/make-sysroot.sh [SYSROOT]     default: build/arm64-sysroot
#
# A second run with the same package list is a no-op (the stamp file holds the
# list and the resolved versions); the downloaded .debs stay cached beside it.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(realpath -m "${1:-build/arm64-sysroot}")
state=$(realpath -m "$root/../arm64-apt")

# What mien-device (and its gtests) link, as arm64 packages.
packages=(
  libc6-dev libstdc++-12-dev
  libopencv-dev libdlib-dev libceres-dev
  libgpiod-dev libcamera-dev libtomlplusplus-dev libjpeg62-turbo-dev libsodium-dev
  libgtest-dev libgmock-dev
  # configure-time only: the top-level CMakeLists configures host/ too
  libglm-dev libosmesa6-dev libglfw3-dev libtinygltf-dev liblo-dev nlohmann-json3-dev
  libmeshoptimizer-dev
)

mkdir -p "$state"/{lists/partial,archives/partial,etc}
: >"$state/status"
apt_opts=(
  -o "APT::Architecture=arm64" -o "APT::Architectures::=arm64"
  -o "Dir::State::Lists=$state/lists" -o "Dir::State::status=$state/status"
  -o "Dir::Cache=$state" -o "Dir::Cache::archives=$state/archives"
  -o "Dir::Cache::pkgcache=" -o "Dir::Cache::srcpkgcache="
  -o "APT::Get::AllowUnauthenticated=false" -o "Debug::NoLocking=1"
  # The image's docker-clean hook would delete the downloaded .debs.
  -o "DPkg::Post-Invoke::="
)
stamp="$root/.mien-sysroot"

if ! ls "$state/lists" | grep -q '_Packages' || [ -n "${MIEN_SYSROOT_UPDATE:-}" ]; then
  echo "mien sysroot: apt-get update (arm64, private state in $state)"
  apt-get "${apt_opts[@]}" update -qq
fi

# The versions apt would pick now; unchanged list + versions = nothing to do.
want=$(apt-get "${apt_opts[@]}" install --download-only --no-install-recommends -s "${packages[@]}" |
  awk '/^Inst /{print $2, $3}' | tr -d '()[]' | sort)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  echo "mien sysroot: $root is up to date ($(echo "$want" | wc -l) packages)"
  exit 0
fi

echo "mien sysroot: downloading $(echo "$want" | wc -l) arm64 packages"
apt-get "${apt_opts[@]}" install --download-only --no-install-recommends -y -qq "${packages[@]}" >/dev/null

echo "mien sysroot: unpacking into $root"
rm -rf "$root"
mkdir -p "$root"
while read -r name version; do
  deb=$(ls "$state/archives/${name}_"*"_"{arm64,all}.deb 2>/dev/null | head -n1 || true)
  [ -n "$deb" ] || { echo "mien sysroot: no .deb for $name $version" >&2; exit 1; }
  dpkg -x "$deb" "$root"
done <<<"$want"

# dpkg -x runs no maintainer scripts, so the alternatives that normally
# provide these names are missing: point them at the reference BLAS/LAPACK
# (libblas3 and liblapack3 put the real files in blas/ and lapack/).
multi="$root/usr/lib/aarch64-linux-gnu"
for base in blas lapack; do
  [ -e "$multi/$base/lib$base.so.3" ] || { echo "mien sysroot: no $base/lib$base.so.3" >&2; exit 1; }
  ln -sfn "$base/lib$base.so.3" "$multi/lib$base.so.3"
  ln -sfn "$base/lib$base.so.3" "$multi/lib$base.so"
done
# Absolute symlinks inside the packages (e.g. /lib/ld-linux-aarch64.so.1 →
# /usr/lib/...) would point into the build machine; make them relative.
find "$root" -type l -lname '/*' | while read -r link; do
  target=$(readlink "$link")
  ln -sfn "$(realpath -m --relative-to="$(dirname "$link")" "$root$target")" "$link"
done
# Some CMake package files (dlib's, ...) name libraries by absolute paths
# (/usr/lib/aarch64-linux-gnu/libpng.so): put the sysroot in front of them
# (not in the "/usr move" check, which compares against the original path).
grep -rlE '[";]/usr/lib/aarch64-linux-gnu/' "$multi/cmake" "$root/usr/share" --include='*.cmake' 2>/dev/null |
  xargs -r sed -i -E "/_realOrig/!s#([\";])/usr/lib/aarch64-linux-gnu/#\1$root/usr/lib/aarch64-linux-gnu/#g"
# Debian 12 is merged-/usr: the packages ship /usr/lib, the loader looks in /lib.
for d in lib bin sbin; do
  [ -e "$root/$d" ] || ln -s "usr/$d" "$root/$d"
done
echo "$want" >"$stamp"
echo "mien sysroot: done, $(du -sh "$root" | cut -f1)"
