#!/usr/bin/env python3
"""End-to-end: the astronaut photo, played as an image sequence with small
shifts, goes through mien-device, over real UDP on loopback, into
mien-host --record. Checks that every frame arrived once and in order, that
the face was found, and that the AUs and pose are finite and in range."""

import argparse
import math
import os
import shutil
import subprocess
import sys

from e2e_common import free_udp_port, read_lines

FRAMES = 30
AU_RANGES = {"LBV": (-1, 1), "RBV": (-1, 1), "LBI": (0, 1), "RBI": (0, 1),
             "LEC": (0, 1), "REC": (0, 1), "DCH": (-1, 1), "CLV": (0, 1),
             "CJV": (0, 1), "LCV": (-1, 1), "RCV": (-1, 1)}
STATES = ["brow_frown", "eye_closed_left", "eye_closed_right", "mouth_emotion",
          "mouth_shape", "mouth_closed", "asymmetry"]


def check_frame(rec, where):
    errors = []
    for key in ("seq", "t_us", "face", "states", "au", "pose"):
        if key not in rec:
            errors.append(f"{where}: missing key {key}")
    if errors:
        return errors
    if set(rec["au"]) != set(AU_RANGES):
        errors.append(f"{where}: AU keys {sorted(rec['au'])}")
    for name, (lo, hi) in AU_RANGES.items():
        v = rec["au"].get(name)
        if not isinstance(v, (int, float)) or not math.isfinite(v) or not lo - 1e-4 <= v <= hi + 1e-4:
            errors.append(f"{where}: AU {name}={v} outside [{lo}, {hi}]")
    for k in ("rx", "ry", "rz", "tx", "ty", "tz"):
        v = rec["pose"].get(k)
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            errors.append(f"{where}: pose {k}={v}")
    if set(rec["states"]) != set(STATES):
        errors.append(f"{where}: state keys {sorted(rec['states'])}")
    return errors


def main():
    ap = argparse.ArgumentParser()
    for a in ("--device", "--host", "--make-sequence", "--image", "--work"):
        ap.add_argument(a, required=True)
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    frames_dir = os.path.join(args.work, "frames")
    subprocess.run([args.make_sequence, "--image", args.image, "--out", frames_dir,
                    "--frames", str(FRAMES), "--size", "640x480", "--shift", "8"], check=True)

    host_rec = os.path.join(args.work, "host.jsonl")
    dev_rec = os.path.join(args.work, "device.jsonl")
    for attempt in range(5):
        port = free_udp_port()
        host = subprocess.Popen([args.host, "--listen", f"udp:127.0.0.1:{port}", "--record", host_rec,
                                 "--frames", str(FRAMES), "--timeout", "120"],
                                stderr=subprocess.PIPE, text=True)
        # The host says it is listening once the socket is bound; if the port
        # was taken meanwhile it says why and exits, and another is tried.
        first = host.stderr.readline()
        if "listening on" in first:
            print(first.strip())
            break
        host.wait()
        print("host exited early:", (first + host.stderr.read()).strip(), file=sys.stderr)
    else:
        print("FAIL: could not start mien-host", file=sys.stderr)
        return 1

    dev = subprocess.run([args.device, "--camera", f"file:{frames_dir}", "--send",
                          f"udp:127.0.0.1:{port}", "--record", dev_rec],
                         capture_output=True, text=True, timeout=240)
    print(dev.stderr.strip())
    try:
        _, host_err = host.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        host.kill()
        _, host_err = host.communicate()
    print(host_err.strip())

    errors = []
    if dev.returncode != 0:
        errors.append(f"mien-device exited {dev.returncode}")
    if host.returncode != 0:
        errors.append(f"mien-host exited {host.returncode}")
    got = read_lines(host_rec) if os.path.exists(host_rec) else []
    sent = read_lines(dev_rec) if os.path.exists(dev_rec) else []
    if len(sent) != FRAMES:
        errors.append(f"device recorded {len(sent)} frames, expected {FRAMES}")
    if [r.get("seq") for r in got] != list(range(FRAMES)):
        errors.append(f"host got sequence {[r.get('seq') for r in got]}, expected 0..{FRAMES - 1}")
    for i, rec in enumerate(got):
        errors += check_frame(rec, f"host frame {i}")
    faces = sum(1 for r in got if r.get("face"))
    if faces != FRAMES:
        errors.append(f"face found in {faces} of {len(got)} frames")
    # What arrived is what was sent (same fields, same fixed-point values).
    for a, b in zip(sent, got):
        if a != b:
            errors.append(f"seq {a.get('seq')}: host line differs from device line")
            break
    # The photo is still: the expression must not jump between frames.
    for name in AU_RANGES:
        vals = [r["au"][name] for r in got if r.get("face")]
        if vals and max(vals) - min(vals) > 0.35:
            errors.append(f"AU {name} varies by {max(vals) - min(vals):.2f} on a still face")
    if errors:
        print("FAIL:\n  " + "\n  ".join(errors[:20]), file=sys.stderr)
        return 1
    print(f"PASS: {FRAMES} frames over UDP, face in all, AUs finite and in range")
    return 0


if __name__ == "__main__":
    sys.exit(main())
