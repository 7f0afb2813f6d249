#!/usr/bin/env bash
# The Debian packages from a clean build, as a user gets them:
#   1. build the package preset (/usr prefix) and run cpack: mien-device,
#      mien-host (amd64 or the machine's architecture) and mien-data (all);
#   2. check each with dpkg-deb (fields, files, no build or source path in
#      the programs) and lintian (no error; warnings listed);
#   3. apt-get install -y ./*.deb, then from another folder, with no source
#      tree and no build tree in reach, the installed mien-device
#      --camera synth:smile --frames 30 into the installed mien-host
#      --listen ... --record ..., and check the recording;
#   4. an edited /etc/mien/device.toml survives a reinstall (a conffile);
#   5. apt-get purge: nothing left but the mien system user (Debian keeps
#      system users).
# Installs on this machine, so it needs root (or sudo) and refuses to touch
# a mien that was installed before it ran. Exit 77: skipped, with the reason.
#
#   bash tests/package/test_packages.sh [BUILD_DIR]   (default build/package)
set -euo pipefail
cd "$(dirname "$0")/../.."
src=$PWD
build=${1:-build/package}
t0=$(date +%s)
say() { echo "mien packages: $*"; }
fail() { echo "mien packages: FAILED: $*" >&2; exit 1; }

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
    sudo="sudo"
  else
    say "SKIPPED: installing the packages needs root or password-less sudo"
    exit 77
  fi
fi
pkgs=(mien-device mien-host mien-data)
for p in "${pkgs[@]}"; do
  if dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "installed"; then
    say "SKIPPED: $p is already installed here; this test installs and purges it, so it leaves yours alone"
    exit 77
  fi
done

# ---- 1. build --------------------------------------------------------------
cmake --preset package >/dev/null
cmake --build --preset package -j"$(nproc)"
rm -rf "$build/packages"
(cd "$build" && cpack --config CPackConfig.cmake >cpack.log 2>&1) || { cat "$build/cpack.log" >&2; fail "cpack"; }
arch=$(dpkg --print-architecture)
version=$(sed -n 's/^project(mien VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
dev=$build/packages/mien-device_${version}_${arch}.deb
host=$build/packages/mien-host_${version}_${arch}.deb
data=$build/packages/mien-data_${version}_all.deb
for f in "$dev" "$host" "$data"; do [ -f "$f" ] || fail "cpack made no $f"; done
say "built $(basename "$dev") $(basename "$host") $(basename "$data") ($(($(date +%s) - t0)) s)"

# ---- 2. dpkg-deb and lintian -------------------------------------------------
field() { dpkg-deb -f "$1" "$2"; }
[ "$(field "$data" Architecture)" = all ] || fail "mien-data is not Architecture: all"
[ "$(field "$dev" Architecture)" = "$arch" ] || fail "mien-device is not Architecture: $arch"
for f in "$dev" "$host"; do
  deps=$(field "$f" Depends)
  case "$deps" in *"mien-data (= $version)"*) ;; *) fail "$(basename "$f"): Depends lacks mien-data (= $version): $deps" ;; esac
  case "$deps" in *libc6*) ;; *) fail "$(basename "$f"): Depends has no shared-library dependencies (dpkg-shlibdeps): $deps" ;; esac
done
case "$(field "$dev" Depends)" in *libgl*|*libGL*|*osmesa*|*glfw*|*libegl*) fail "mien-device depends on a GL library: $(field "$dev" Depends)" ;; esac
contents() { dpkg-deb -c "$1" | awk '{print $6}' | sed 's|^\./|/|'; }
expect() {  # expect DEB PATH...: each path is in the package
  local deb=$1; shift
  local list; list=$(contents "$deb")
  for p in "$@"; do grep -qx "$p" <<<"$list" || fail "$(basename "$deb") has no $p"; done
}
expect "$dev" /usr/bin/mien-device /etc/mien/device.toml /lib/systemd/system/mien-device.service \
  /usr/share/doc/mien-device/copyright /usr/share/doc/mien-device/changelog.gz /usr/share/man/man1/mien-device.1.gz
expect "$host" /usr/bin/mien-host /usr/bin/mien-synth-clip /usr/bin/mien-kiosk /etc/mien/host.toml \
  /lib/systemd/system/mien-host.service /usr/share/doc/mien-host/copyright /usr/share/man/man1/mien-host.1.gz \
  /usr/share/man/man1/mien-synth-clip.1.gz /usr/share/man/man1/mien-kiosk.1.gz
expect "$data" /usr/share/mien/candide3.wfm /usr/share/mien/candide3_aus.txt \
  /usr/share/mien/candide3_landmarks.txt /usr/share/mien/states/state_model.bin \
  /usr/share/mien/models/landmarks68.mien /usr/share/mien/rig/arkit.txt /usr/share/mien/avatars/human.glb \
  /usr/share/mien/avatars/godette.vrm /usr/share/mien/scripts/smile.toml /usr/share/mien/samples/astronaut.png \
  /usr/share/doc/mien-data/copyright
for f in "$dev" "$host"; do
  [ "$(dpkg-deb -f "$f" Package)" ] || fail "no Package field"
  dpkg-deb --ctrl-tarfile "$f" | tar -xO ./conffiles | grep -qx "/etc/mien/$(dpkg-deb -f "$f" Package | sed 's/^mien-//').toml" ||
    fail "$(basename "$f"): its /etc/mien file is not a conffile"
done
# A relocatable install: no source or build path compiled into a program.
x=$(mktemp -d)
trap 'rm -rf "$x"' EXIT
dpkg-deb -x "$dev" "$x" && dpkg-deb -x "$host" "$x"
for b in "$x"/usr/bin/*; do
  if grep -aqF -e "$src" -e "$(realpath "$build")" "$b"; then
    fail "$(basename "$b") holds a path of this tree: $(grep -aoF -e "$src" "$b" | head -1)"
  fi
done
if command -v lintian >/dev/null; then
  out=$(lintian --no-tag-display-limit "$dev" "$host" "$data" 2>&1 || true)
  if grep -q '^E:' <<<"$out"; then
    echo "$out" >&2
    fail "lintian reports errors"
  fi
  say "lintian: no errors; $(grep -c '^W:' <<<"$out" || true) warnings:"
  grep '^W:' <<<"$out" | sed 's/^/  /' || true
else
  fail "lintian is not installed (tools/setup/install-deps.sh installs it)"
fi

# ---- 3. install and run ------------------------------------------------------
t_install=$(date +%s%N)
export DEBIAN_FRONTEND=noninteractive
quiet() {  # quiet CMD...: its output only if it fails
  local log; log=$(mktemp)
  "$@" >"$log" 2>&1 || { cat "$log" >&2; rm -f "$log"; return 1; }
  rm -f "$log"
}
quiet $sudo apt-get install -y "$(realpath "$dev")" "$(realpath "$host")" "$(realpath "$data")"
install_ms=$(( ($(date +%s%N) - t_install) / 1000000 ))
purge() {
  $sudo apt-get purge -y -qq "${pkgs[@]}" >/dev/null 2>&1 || true
}
trap 'purge; rm -rf "$x"' EXIT
getent passwd mien >/dev/null || fail "the packages made no mien user"
[ "$(stat -c %U /var/lib/mien)" = mien ] || fail "/var/lib/mien is not the mien user's"
if command -v systemd-analyze >/dev/null; then
  v=$(systemd-analyze verify /lib/systemd/system/mien-device.service /lib/systemd/system/mien-host.service 2>&1 || true)
  [ -z "$v" ] || fail "systemd-analyze verify: $v"
fi
run=$(mktemp -d)
port=$(python3 -c 'import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
# No source tree, no build tree, a bare environment: the programs find their
# data under /usr/share/mien and mien-synth-clip beside them.
(cd "$run" && env -i PATH=/usr/bin:/bin HOME="$run" mien-host --listen "udp:127.0.0.1:$port" \
   --record "$run/host.jsonl" --frames 30 --idle-exit 5 --timeout 120 2>"$run/host.log") &
host_pid=$!
for _ in $(seq 100); do grep -q "listening on" "$run/host.log" 2>/dev/null && break; sleep 0.1; done
(cd "$run" && env -i PATH=/usr/bin:/bin HOME="$run" mien-device --camera synth:smile --frames 30 \
   --send "udp:127.0.0.1:$port" 2>"$run/device.log") &
dev_pid=$!
for _ in $(seq 600); do [ -s "$run/host.jsonl" ] && break; sleep 0.01; done
first_ms=$(( ($(date +%s%N) - t_install) / 1000000 ))
wait "$dev_pid" || { cat "$run/device.log" >&2; fail "installed mien-device failed"; }
wait "$host_pid" || { cat "$run/host.log" >&2; fail "installed mien-host failed"; }
python3 - "$run/host.jsonl" <<'PY' || fail "the recording is not 30 tracked frames"
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
assert len(rows) == 30, len(rows)
assert sum(r["face"] for r in rows) >= 28, [r["face"] for r in rows]
assert all(len(r["au"]) == 11 for r in rows)
print(f"mien packages: the installed programs: 30 frames recorded, {sum(r['face'] for r in rows)} with a face")
PY
grep -q "synth:/usr/share/mien/scripts/smile.toml" "$run/device.log" ||
  fail "mien-device did not read the installed script: $(head -1 "$run/device.log")"
rm -rf "$run"

# ---- 4. the config survives a reinstall ---------------------------------------
echo "# edited by test_packages.sh" | $sudo tee -a /etc/mien/device.toml >/dev/null
quiet $sudo apt-get install -y --reinstall "$(realpath "$dev")"
tail -1 /etc/mien/device.toml | grep -q "edited by test_packages.sh" || fail "the edited /etc/mien/device.toml was replaced"

# ---- 5. purge ---------------------------------------------------------------
quiet $sudo apt-get purge -y "${pkgs[@]}"
trap 'rm -rf "$x"' EXIT
for p in /usr/bin/mien-device /usr/bin/mien-host /usr/bin/mien-synth-clip /usr/bin/mien-kiosk /usr/share/mien \
  /etc/mien /var/lib/mien /lib/systemd/system/mien-device.service /lib/systemd/system/mien-host.service \
  /usr/share/doc/mien-device /usr/share/doc/mien-host /usr/share/doc/mien-data; do
  [ ! -e "$p" ] || fail "$p is left after apt-get purge"
done
for p in "${pkgs[@]}"; do
  ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "installed" || fail "$p still installed"
done
size() { dpkg-deb -f "$1" Installed-Size; }
say "installed sizes: mien-device $(size "$dev") KiB, mien-host $(size "$host") KiB, mien-data $(size "$data") KiB"
say "apt-get install of the three packages: $install_ms ms; from its start to the first frame recorded: $first_ms ms"
say "passed ($(($(date +%s) - t0)) s)"
