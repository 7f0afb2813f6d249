#!/usr/bin/env python3
"""End-to-end on the emulated camera: each bundled script (config/scripts)
goes through mien-device --camera synth:SCRIPT, over real UDP on loopback,
into mien-host --record; what arrives is compared with the script's ground
truth, written independently by mien-synth-clip --truth.

Checks, per script:
  - every frame arrives once, in order, equal to the device's own line;
  - the face is found in at least 95 % of frames;
  - the head pose follows the script: yaw and pitch error (median) within
    the tolerances below, and the right sign of every turn past 10 degrees;
  - the AU error (mean absolute over the AUs the script moves, and over
    all 11) within the tolerances below;
  - contrasts that a broken chain cannot fake: the AU a script moves is
    larger (in its own direction) on the frames the ground truth says are
    in that state than on the neutral frames (e.g. CJV with the jaw open vs
    closed), by at least half of what the baseline shows.

Tolerances. The baseline is the direct-fit reference chain (mien-device
--fit reference: the float Ceres direct fit of eq. 6 from the foundation
issue), measured on these scripts and written into BASELINE below; the
test holds a chain to it:
  - AU error: at most the baseline's + AU_HEADROOM (0.05, 5 % of an AU's
    range) per script, over the AUs the script moves and over all 11. The
    baseline is far from 0: the rendered face is Candide-3 textured with a
    photo of a smiling woman, so "neutral" carries her painted smile; eye
    closure squeezes painted open eyes; the fit has no states. The headroom
    is for other machines' Mesa rasteriser and libm, not for this one (the
    run is deterministic here).
  - contrasts: at least half the baseline's. A chain that ignored the face
    (constant AUs) scores 0 and fails every one of them.
  - pose: yaw median error <= 3 deg and pitch <= 8 deg: pitch is weakly
    observable from the 2-D landmarks of a shallow mask and the baseline
    shows a steady 4.5-6 deg bias; every turn past 10 deg must have the
    right sign (pitch relative to the clip's own frontal frames, for that
    bias).
The numbers for the fixed-point fits (--fit direct, --fit state-aware) are
in docs/emulated-camera.md; run this with --fit to see them.

--report PATH writes the per-AU mean absolute error of each script as JSON
(the numbers of docs/emulated-camera.md)."""

import argparse
import json
import math
import os
import shutil
import statistics
import subprocess
import sys

from e2e_common import free_udp_port, read_lines

AUS = ["LBV", "RBV", "LBI", "RBI", "LEC", "REC", "DCH", "CLV", "CJV", "LCV", "RCV"]
AU_HEADROOM = 0.05
YAW_TOL_DEG = 3.0
PITCH_TOL_DEG = 8.0
FACE_MIN = 0.95

# The direct-fit reference on this machine (Mesa 22.3.6 llvmpipe): mean AU
# error over moved AUs, over all AUs, and each contrast (see CONTRASTS).
BASELINE = {
    "asym_smile": (0.248, 0.155, {"LCV-RCV": 0.33, "RCV-LCV": 0.28}),
    "brow_frown": (0.179, 0.103, {"LBI+RBI": 0.29}),
    "demo": (0.144, 0.123, {}),
    "eyes": (0.170, 0.131, {"LEC": 0.54, "REC": 0.51}),
    "frown": (0.275, 0.159, {"LCV+RCV": 0.56}),
    "mouth_open": (0.061, 0.085, {"CJV": 0.59}),
    "pout": (0.426, 0.137, {"DCH": 0.31}),
    "smile": (0.090, 0.098, {"LCV+RCV": 0.70}),
    "stretch": (0.578, 0.129, {"DCH": 0.10}),
}

# Per script: (AU combination, direction, ground-truth state predicate). The
# "on" frames are those where the predicate holds, "off" the frames where no
# state of the script's kind is on.
CONTRASTS = {
    "brow_frown": [("LBI+RBI", +1, lambda s: s["brow_frown"] == 1)],
    "eyes": [("LEC", +1, lambda s: s["eye_closed_left"] == 1),
             ("REC", +1, lambda s: s["eye_closed_right"] == 1)],
    "smile": [("LCV+RCV", +1, lambda s: s["mouth_emotion"] == 1)],
    "frown": [("LCV+RCV", -1, lambda s: s["mouth_emotion"] == -1)],
    "pout": [("DCH", -1, lambda s: s["mouth_shape"] == -1)],
    "stretch": [("DCH", +1, lambda s: s["mouth_shape"] == 1)],
    "mouth_open": [("CJV", +1, lambda s: s["mouth_closed"] == 0)],
    "asym_smile": [("LCV-RCV", +1, lambda s: s["asymmetry"] == 1),
                   ("RCV-LCV", +1, lambda s: s["asymmetry"] == -1)],
}


def neutral_states(s):
    return (s["brow_frown"] == 0 and s["eye_closed_left"] == 0 and s["eye_closed_right"] == 0
            and s["mouth_emotion"] == 0 and s["mouth_shape"] == 0 and s["mouth_closed"] == 1
            and s["asymmetry"] == 0)


def combo(au, expr):
    if "+" in expr:
        a, b = expr.split("+")
        return 0.5 * (au[a] + au[b])
    if "-" in expr:
        a, b = expr.split("-")
        return 0.5 * (au[a] - au[b])
    return au[expr]


def run_chain(args, script, work):
    """Device on synth:SCRIPT over UDP into the host; returns (device, host) lines."""
    host_rec = os.path.join(work, "host.jsonl")
    dev_rec = os.path.join(work, "device.jsonl")
    for _ in range(5):
        port = free_udp_port()
        host = subprocess.Popen([args.host, "--listen", f"udp:127.0.0.1:{port}", "--record",
                                 host_rec, "--idle-exit", "5", "--timeout", "300"],
                                stderr=subprocess.PIPE, text=True)
        try:
            host.wait(timeout=0.5)  # exits at once only if the port was taken
        except subprocess.TimeoutExpired:
            break
    else:
        raise RuntimeError("could not start mien-host")
    cmd = [args.device, "--camera", f"synth:{script}", "--send", f"udp:127.0.0.1:{port}",
           "--record", dev_rec, "--quiet"]
    if args.fit:
        cmd += ["--fit", args.fit]
    dev = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    try:
        _, host_err = host.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        host.kill()
        _, host_err = host.communicate()
    errors = []
    if dev.returncode != 0:
        errors.append(f"mien-device exited {dev.returncode}: {dev.stderr.strip()}")
    if host.returncode != 0:
        errors.append(f"mien-host exited {host.returncode}: {host_err.strip()}")
    return read_lines(dev_rec), read_lines(host_rec), errors


def evaluate(name, truth, sent, got):
    """Returns (errors, report) for one script."""
    errors = []
    n = len(truth)
    if len(sent) != n:
        errors.append(f"device sent {len(sent)} frames, the script has {n}")
    if [r.get("seq") for r in got] != list(range(n)):
        errors.append(f"host got {len(got)} frames, not seq 0..{n - 1} in order")
    for a, b in zip(sent, got):
        if a != b:
            errors.append(f"seq {a.get('seq')}: host line differs from device line")
            break
    pairs = [(t, g) for t, g in zip(truth, got) if g.get("face")]
    if len(pairs) < FACE_MIN * n:
        errors.append(f"face found in {len(pairs)} of {n} frames (need {FACE_MIN:.0%})")
    if not pairs:
        return errors, {}
    mae = {a: statistics.fmean(abs(g["au"][a] - t["au"][a]) for t, g in pairs) for a in AUS}
    moved = [a for a in AUS if any(abs(t["au"][a]) > 0.05 for t in truth)]
    moved_mae = statistics.fmean(mae[a] for a in moved) if moved else 0.0
    all_mae = statistics.fmean(mae.values())
    base_moved, base_all, base_contrast = BASELINE.get(name, (None, None, {}))
    if base_moved is None:
        errors.append("no baseline for this script: measure it with --fit reference --report")
    else:
        if moved_mae > base_moved + AU_HEADROOM:
            errors.append(f"mean AU error {moved_mae:.3f} over moved AUs {moved} > baseline "
                          f"{base_moved} + {AU_HEADROOM}")
        if all_mae > base_all + AU_HEADROOM:
            errors.append(f"mean AU error {all_mae:.3f} over all AUs > baseline {base_all} + "
                          f"{AU_HEADROOM}")
    pose = {}
    for k, tol in (("rx", PITCH_TOL_DEG), ("ry", YAW_TOL_DEG)):
        err = [abs(g["pose"][k] - t["pose"][k]) for t, g in pairs]
        pose[k] = math.degrees(statistics.median(err))
        if pose[k] > tol:
            errors.append(f"median {k} error {pose[k]:.1f} deg > {tol}")
        frontal = [g["pose"][k] for t, g in pairs if abs(t["pose"][k]) < math.radians(2)]
        offset = statistics.median(frontal) if frontal and k == "rx" else 0.0
        wrong = [t["seq"] for t, g in pairs if abs(t["pose"][k]) > math.radians(10)
                 and (g["pose"][k] - offset) * t["pose"][k] <= 0]
        if wrong:
            errors.append(f"{k} has the wrong sign on {len(wrong)} turned frames (first {wrong[0]})")
    contrasts = {}
    for expr, sign, on in CONTRASTS.get(name, []):
        on_v = [sign * combo(g["au"], expr) for t, g in pairs if on(t["states"])]
        off_v = [sign * combo(g["au"], expr) for t, g in pairs if neutral_states(t["states"])]
        if not on_v or not off_v:
            errors.append(f"{expr}: the script has no on/neutral frames to compare")
            continue
        c = statistics.fmean(on_v) - statistics.fmean(off_v)
        contrasts[expr] = c
        need = 0.5 * base_contrast.get(expr, 0.0)
        if not c > need:
            errors.append(f"{expr} on vs neutral frames: contrast {c:.3f} <= {need:.3f} "
                          f"(half the baseline)")
    report = {"frames": n, "face": len(pairs), "mae": mae, "moved": moved,
              "moved_mae": moved_mae, "all_mae": all_mae, "pose_median_deg": pose,
              "contrast": contrasts}
    return errors, report


def main():
    ap = argparse.ArgumentParser()
    for a in ("--device", "--host", "--synth-clip", "--scripts", "--work"):
        ap.add_argument(a, required=True)
    ap.add_argument("--fit", default="", help="mien-device --fit MODE (default: the device's)")
    ap.add_argument("--only", default="", help="comma-separated script names")
    ap.add_argument("--report", default="", help="write per-script errors as JSON here")
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    names = sorted(f[:-5] for f in os.listdir(args.scripts) if f.endswith(".toml"))
    if args.only:
        names = [n for n in names if n in args.only.split(",")]
    failures, reports = [], {}
    for name in names:
        script = os.path.join(args.scripts, name + ".toml")
        work = os.path.join(args.work, name)
        os.makedirs(work)
        truth_path = os.path.join(work, "truth.jsonl")
        subprocess.run([args.synth_clip, "--script", script, "--truth", truth_path], check=True,
                       capture_output=True)
        truth = read_lines(truth_path)
        sent, got, errors = run_chain(args, script, work)
        more, report = evaluate(name, truth, sent, got)
        errors += more
        reports[name] = report
        if report:
            print(f"{name}: {report['face']}/{report['frames']} faces, AU error moved "
                  f"{report['moved_mae']:.3f} all {report['all_mae']:.3f}, pose median "
                  f"rx {report['pose_median_deg']['rx']:.1f} ry {report['pose_median_deg']['ry']:.1f} "
                  f"deg, contrasts "
                  + ", ".join(f"{k} {v:.2f}" for k, v in report["contrast"].items()))
        failures += [f"{name}: {e}" for e in errors]
    if args.report:
        with open(args.report, "w") as f:
            json.dump({"fit": args.fit or "default", "scripts": reports}, f, indent=1)
    if failures:
        print("FAIL:\n  " + "\n  ".join(failures[:40]), file=sys.stderr)
        return 1
    print(f"PASS: {len(names)} scripts through mien-device {args.fit or ''} over UDP into "
          f"mien-host, within the tolerances")
    return 0


if __name__ == "__main__":
    sys.exit(main())
