#!/usr/bin/env python3
"""The personal stage's asymmetry rule (states::StateOptions::asymmetryTiltQ8):
the mouth is askew when its corners' tilt (Geo::CornerTilt, D units) differs
from the person's neutral tilt by more than a threshold. Too few askew mouths
are labelled (29 frames of 3 people) to train a fused score, so the
threshold is the one free number, chosen as the smallest at which at most
5 % of the labelled level mouths read askew (the issue's bound on false
alarms for frowns and corners down).

Reads the held-out runs of train.py --heldout (BUILD/heldout/STEM/person.csv:
the core's measures and neutral estimate for a person the SVMs never saw)
and the clip labels, and prints:
  - the threshold chosen on every labelled person (the shipped default);
  - leave one person out: for each person, the threshold chosen on the
    others alone, applied to that person; balanced accuracy over all.

    build/states/venv/bin/python tools/states/asymmetry_rule.py --data ../shared/data --build build/states
"""
import argparse
import csv
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import states_data as sd  # noqa: E402

MAX_FALSE_ALARMS = 0.05
THRESHOLDS = np.arange(1, 65) / 256.0  # Q7_8 steps, 1/256 .. 0.25 D
TILT = sd.GEO.index("corner_tilt")


def labelled_tilts(data, build):
    """(person, label, tilt relative to the neutral estimate) of every
    labelled clip frame with a face."""
    out = []
    cache = {}
    for l in sd.video_labels(data):
        try:
            y = int(l.get("asym", ""))
        except ValueError:
            continue
        stem = sd.clip_stem(l["clip"])
        if stem not in cache:
            path = os.path.join(build, "heldout", stem, "person.csv")
            cache[stem] = {int(r["frame"]): r for r in csv.DictReader(open(path))} if os.path.exists(path) else {}
        r = cache[stem].get(int(l["frame"]))
        if r is None:
            continue
        out.append((sd.clip_person(l["clip"]), y, (int(r[f"g{TILT}"]) - int(r[f"n{TILT}"])) / 256.0))
    return out


def rule(tilt, t):
    return np.where(tilt > t, 1, np.where(tilt < -t, -1, 0))


def choose(y, tilt):
    level = y == 0
    for t in THRESHOLDS:
        if np.mean(rule(tilt[level], t) != 0) <= MAX_FALSE_ALARMS:
            return t
    return THRESHOLDS[-1]


def balanced(y, pred):
    recalls = [float(np.mean(pred[y == c] == c)) for c in (-1, 0, 1) if np.any(y == c)]
    return 100 * float(np.mean(recalls)), recalls


def leave_one_person_out(rows):
    """The threshold chosen on every person, and for each person the one
    chosen on the others alone applied to that person: (threshold on all,
    the per-person thresholds, balanced accuracy %, recalls -1 / 0 / +1)."""
    people = np.array([r[0] for r in rows])
    y = np.array([r[1] for r in rows])
    tilt = np.array([r[2] for r in rows])
    pred = np.zeros(len(rows), int)
    chosen = []
    for p in sorted(set(people)):
        t = choose(y[people != p], tilt[people != p])
        chosen.append(t)
        pred[people == p] = rule(tilt[people == p], t)
    ba, rec = balanced(y, pred)
    return choose(y, tilt), chosen, ba, rec


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--build", default="build/states")
    a = ap.parse_args()
    rows = labelled_tilts(a.data, a.build)
    if not rows:
        sys.exit("asymmetry_rule.py: no held-out runs with labels (train.py --heldout)")
    y = np.array([r[1] for r in rows])
    t_all, chosen, ba, rec = leave_one_person_out(rows)
    print(f"{len(rows)} labelled frames of {len({r[0] for r in rows})} people, askew {int(np.sum(y == -1))} / "
          f"{int(np.sum(y == 1))} (-1 / +1)")
    print(f"threshold on every person: {t_all:.4f} D ({int(round(t_all * 256))} in Q7_8)")
    print(f"leave one person out: thresholds {min(chosen):.4f}-{max(chosen):.4f} D, balanced accuracy "
          f"{ba:.1f} % (recall -1 {100 * rec[0]:.0f} %, level {100 * rec[1]:.1f} %, +1 {100 * rec[2]:.0f} %)")

if __name__ == "__main__":
    main()
