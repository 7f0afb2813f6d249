#!/usr/bin/env bash
# The default demo: sets everything up, then runs the emulated camera
# (synth:demo, config/scripts/demo.toml: eight seconds of the bundled human
# face making expressions) through mien-device, streams one packet per frame
# over UDP on loopback into mien-host, which draws the avatar next to the
# camera's frames and records the stream. Needs no camera, no network and
# no data outside the repository.
# Usage: bash tools/setup/demo.sh [VIDEO]   (any video file instead of the emulated camera)
# Outputs in build/demo/ (MIEN_DEMO_OUT changes it): side_by_side.avi,
# avatars.avi (the same with the bundled VRM character beside it),
# host.jsonl, device.jsonl, and for the emulated camera input.avi + truth.jsonl.
# MIEN_DEMO_BIN=DIR runs the binaries of an existing build tree and skips set-up.
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${MIEN_DEMO_BIN:-}
if [ -z "$bin" ]; then
  bash tools/setup/build.sh
  bin=build/release
fi
out=${MIEN_DEMO_OUT:-build/demo}
port=${MIEN_DEMO_PORT:-39600}
mkdir -p "$out"
rm -f "$out"/{side_by_side.avi,avatars.avi,host.jsonl,device.jsonl,input.avi,truth.jsonl,host.log,vrm.log}

video="${1:-}"
if [ -z "$video" ]; then
  camera=synth:demo
  input=$out/input.avi
  # The same frames the device will render, as a video for the side-by-side
  # view, and the script's ground truth in the recording format.
  "$bin/tools/mien-synth-clip" --script demo --video "$input" --truth "$out/truth.jsonl"
  until_done=(--frames "$(wc -l < "$out/truth.jsonl")")
else
  [ -f "$video" ] || { echo "mien demo: no such video: $video" >&2; exit 1; }
  camera="file:$video"
  input=$video
  until_done=()
fi

"$bin/host/mien-host" --listen "udp:127.0.0.1:$port" --record "$out/host.jsonl" \
    --render "video:$out/side_by_side.avi" --side-by-side "$input" \
    "${until_done[@]}" --idle-exit 3 --timeout 600 2>"$out/host.log" &
host_pid=$!
trap 'kill $host_pid 2>/dev/null || true' EXIT
# Start the camera once the host listens (it says so after opening its output).
for _ in $(seq 100); do
  grep -q "listening on" "$out/host.log" 2>/dev/null && break
  kill -0 $host_pid 2>/dev/null || { cat "$out/host.log" >&2; exit 1; }
  sleep 0.1
done
"$bin/firmware/app/mien-device" --camera "$camera" --send "udp:127.0.0.1:$port" \
    --record "$out/device.jsonl" --realtime
wait $host_pid
trap - EXIT
cat "$out/host.log" >&2
# The bundled VRM character (config/avatars/godette.vrm, CREDITS.md) from the
# same stream: the host's recording replayed, drawn beside side_by_side.avi.
if ! "$bin/host/mien-host" --replay "$out/host.jsonl" --speed max \
    --avatar config/avatars/godette.vrm --render "video:$out/avatars.avi" \
    --side-by-side "$out/side_by_side.avi" 2>"$out/vrm.log"; then
  cat "$out/vrm.log" >&2
  exit 1
fi

echo
echo "mien demo: outputs in $out/"
echo "  side_by_side.avi  the camera's frames (left) and the avatar drawn from the stream (right)"
echo "  avatars.avi       the same with the bundled VRM character (Godette, CC BY 3.0: CREDITS.md) on the right"
echo "  host.jsonl        the coefficient stream as mien-host received it ($(wc -l < "$out/host.jsonl") frames)"
echo "  device.jsonl      the device's own copy"
if [ -z "$video" ]; then
  echo "  input.avi         the emulated camera's clip; truth.jsonl its ground truth (AUs, states, pose)"
  python3 - "$out/truth.jsonl" "$out/host.jsonl" <<'EOF'
import json, sys
truth = {r["seq"]: r for r in map(json.loads, open(sys.argv[1]))}
got = [r for r in map(json.loads, open(sys.argv[2])) if r["face"] and r["seq"] in truth]
if got:
    err = sum(abs(r["au"][k] - truth[r["seq"]]["au"][k]) for r in got for k in r["au"])
    print(f"  AU error against the ground truth: {err / (11 * len(got)):.3f} mean absolute "
          f"over {len(got)} frames with a face")
EOF
fi
