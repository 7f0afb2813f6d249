#!/usr/bin/env python3
"""The face states of the emulated camera against its ground truth: every
bundled script (config/scripts/*.toml) through mien-device --camera
synth:SCRIPT --record, compared frame by frame with mien-synth-clip
--truth (docs/emulated-camera.md: the states follow from the script's AUs
by one rule, so the truth is exact).

    python3 tools/states/synth_states.py --bin build/release [--states personal] [--work build/synth_states]

Prints, per script, the fraction of frames with a face whose state agrees
with the truth, per state and for all seven at once, and exits non-zero
when a script's all-seven agreement is below --min (default 0, report
only)."""
import argparse
import json
import os
import subprocess
import sys

STATES = ["brow_frown", "eye_closed_left", "eye_closed_right", "mouth_emotion", "mouth_shape", "mouth_closed",
          "asymmetry"]
SHORT = ["F", "El", "Er", "emo", "shp", "clo", "S"]


def lines(path):
    with open(path) as f:
        return [json.loads(l) for l in f if l.strip()]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="build/release")
    ap.add_argument("--scripts", default="config/scripts")
    ap.add_argument("--states", default="personal")
    ap.add_argument("--work", default="build/synth_states")
    ap.add_argument("--min", type=float, default=0.0)
    ap.add_argument("--device-args", default="", help="more mien-device arguments, space-separated")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    names = sorted(f[:-5] for f in os.listdir(a.scripts) if f.endswith(".toml"))
    print(f"{'script':12s} frames  " + " ".join(f"{s:>5s}" for s in SHORT) + "   all")
    worst = 1.0
    totals = [0] * (len(STATES) + 1)
    count = 0
    for name in names:
        truth = os.path.join(a.work, f"{name}.truth.jsonl")
        rec = os.path.join(a.work, f"{name}.{a.states}.jsonl")
        subprocess.run([os.path.join(a.bin, "tools", "mien-synth-clip"), "--script",
                        os.path.join(a.scripts, name + ".toml"), "--truth", truth], check=True, capture_output=True)
        subprocess.run([os.path.join(a.bin, "firmware", "app", "mien-device"), "--camera",
                        f"synth:{os.path.join(a.scripts, name + '.toml')}", "--record", rec, "--states", a.states,
                        "--quiet"] + a.device_args.split(), check=True)
        t, r = lines(truth), lines(rec)
        pairs = [(x, y) for x, y in zip(t, r) if y["face"]]
        agree = [sum(x["states"][s] == y["states"][s] for x, y in pairs) for s in STATES]
        allv = sum(all(x["states"][s] == y["states"][s] for s in STATES) for x, y in pairs)
        n = max(len(pairs), 1)
        worst = min(worst, allv / n)
        for i, v in enumerate(agree + [allv]):
            totals[i] += v
        count += len(pairs)
        print(f"{name:12s} {len(pairs):4d}/{len(t):<4d}" + " ".join(f"{100 * v / n:5.1f}" for v in agree) +
              f" {100 * allv / n:5.1f}")
    print(f"{'all':12s} {count:9d}" + " ".join(f"{100 * v / max(count, 1):5.1f}" for v in totals[:-1]) +
          f" {100 * totals[-1] / max(count, 1):5.1f}")
    if worst < a.min:
        print(f"synth_states.py: a script agrees with its truth in {100 * worst:.1f} % of frames, below "
              f"{100 * a.min:.1f} %", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
