#!/usr/bin/env bash
# The whole test suite: installs what is missing, then
#   1. host release build, every test (unit, fuzz-corpus replay, end-to-end),
#      and the Python client installed with pip into a venv under build/;
#   2. the core cross-compiled for aarch64, its tests run under qemu-user
#      (MIEN_ARM_DEVICE=1 adds the whole mien-device for aarch64, see docs/board.md,
#      and the arm64 packages, docs/packaging.md);
#   3. the core and its tests under AddressSanitizer + UBSan;
#   4. a short libFuzzer session on every parser (clang);
#   5. the Debian packages: built with cpack, checked with dpkg-deb and
#      lintian, installed with apt-get, run from the installed files alone,
#      and purged (as root; skipped, with the reason, otherwise).
# Tests that need absent hardware or data are reported as skipped (exit 77).
set -euo pipefail
cd "$(dirname "$0")/../.."
bash tools/setup/install-deps.sh
jobs=$(nproc)
step() { echo; echo "=== mien test: $* ==="; }

step "host release build"
cmake --preset release >/dev/null
cmake --build --preset release -j"$jobs"
ctest --preset release -j"$jobs"

step "Python client: pip install into a venv under build/"
# The client is pure Python; its unit tests already ran above from the source
# tree (python_client.unit). This checks that it installs and imports as a
# package. Offline (PyPI unreachable for setuptools), it is skipped, not failed.
venv=build/py-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
if "$venv/bin/pip" install -q --disable-pip-version-check --timeout 20 ./clients/python; then
  (cd build && "$PWD/py-venv/bin/python" -c "import mien_client, sys; print('mien_client', mien_client.__file__)" &&
     "$PWD/py-venv/bin/mien-listen" --help >/dev/null)
else
  echo "mien test: SKIPPED the client install check: pip could not reach PyPI"
fi

if [ "$(uname -m)" != "aarch64" ]; then
  step "aarch64 cross build, tests under qemu-user"
  cmake --preset aarch64 >/dev/null
  cmake --build --preset aarch64 -j"$jobs"
  ctest --preset aarch64 -j"$jobs"
fi

if [ -n "${MIEN_ARM_DEVICE:-}" ] && [ "$(uname -m)" != "aarch64" ]; then
  # Opt-in (about 5 min cold, 1 min warm; sysroot cached under build/): the whole
  # mien-device for aarch64, run under qemu, packets compared with x86.
  step "aarch64 mien-device against a Debian arm64 sysroot, under qemu-user"
  MIEN_X86_BUILD=build/release MIEN_JOBS="$jobs" bash tools/arm/build-device.sh
  step "arm64 Debian packages from the cross build, run under qemu-user"
  MIEN_JOBS="$jobs" bash tools/arm/build-packages.sh
fi

step "core under AddressSanitizer + UBSan"
cmake --preset asan-core >/dev/null
cmake --build --preset asan-core -j"$jobs"
ctest --preset asan-core -j"$jobs"

step "libFuzzer, ${MIEN_FUZZ_SECONDS:-20} s per parser"
cmake --preset fuzz -DMIEN_FUZZ_SECONDS="${MIEN_FUZZ_SECONDS:-20}" >/dev/null
cmake --build --preset fuzz -j"$jobs"
ctest --preset fuzz

step "Debian packages: build, lintian, apt-get install, run, purge"
rc=0
bash tests/package/test_packages.sh || rc=$?
if [ "$rc" -eq 77 ]; then
  echo "mien test: SKIPPED the package check (reason above)"
elif [ "$rc" -ne 0 ]; then
  exit "$rc"
fi
echo
echo "mien test: all stages passed"
