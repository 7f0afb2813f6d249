#!/usr/bin/env python3
"""The personal stage's two rules (docs/state-model.md, "Asymmetry" and
"Corners down: only when sure"), each with one threshold chosen as the
lowest at which at most 5 % of the labelled clips' neutral frames read the
rare class (the issue's bound on false alarms):
  - asymmetry (states::StateOptions::asymmetryTiltQ8): the mouth is askew
    when its corners' tilt (Geo::CornerTilt, D units) differs from the
    person's neutral tilt by more than the threshold; too few askew mouths
    are labelled (29 frames of 3 people) to train a fused score;
  - corners down (states::StateOptions::cornersDownProbability): only when
    that class is the most probable and its fused probability is above the
    threshold; otherwise the mouth is neutral.

Reads the held-out runs of train.py --heldout (BUILD/heldout/STEM/person.csv
and states.csv: what the core saw and decided for a person the model never
saw) and the clip labels, and prints for each rule the threshold chosen on
every labelled person (the shipped default) and, leaving one person out
(the threshold chosen on the others alone, applied to that person), the
balanced accuracy over all.

    build/states/venv/bin/python tools/states/rules.py --data ../shared/data --build build/states
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import states_data as sd  # noqa: E402

MAX_FALSE_ALARMS = 0.05


TILT_THRESHOLDS = np.arange(1, 65) / 256.0  # Q7_8 steps, 1/256 .. 0.25 D
TILT = sd.GEO.index("corner_tilt")


def labelled_tilts(data, build):
    """(person, label, tilt relative to the neutral estimate) of every
    labelled clip frame with a face."""
    return [(person, y, (int(r[f"g{TILT}"]) - int(r[f"n{TILT}"])) / 256.0)
            for person, y, r in sd.labelled_heldout(data, build, "asym", "person.csv")]


def tilt_rule(tilt, t):
    return np.where(tilt > t, 1, np.where(tilt < -t, -1, 0))


def choose_tilt(y, tilt):
    level = y == 0
    for t in TILT_THRESHOLDS:
        if np.mean(tilt_rule(tilt[level], t) != 0) <= MAX_FALSE_ALARMS:
            return t
    return TILT_THRESHOLDS[-1]


def balanced(y, pred):
    recalls = [float(np.mean(pred[y == c] == c)) for c in (-1, 0, 1) if np.any(y == c)]
    return 100 * float(np.mean(recalls)), recalls


def leave_one_person_out(people, choose, apply):
    """Each person's frames decided with the threshold choose(others) picks
    on the other people's frames alone: apply(frames, threshold) for each
    person (frames: boolean masks over the rows). The predictions, and the
    thresholds chosen."""
    pred = np.zeros(len(people), int)
    chosen = []
    for p in sorted(set(people)):
        t = choose(people != p)
        chosen.append(t)
        pred[people == p] = apply(people == p, t)
    return pred, chosen


def asymmetry_lopo(rows):
    """(threshold on all, the per-person thresholds, balanced accuracy %,
    recalls -1 / 0 / +1), leaving one person out."""
    people = np.array([r[0] for r in rows])
    y = np.array([r[1] for r in rows])
    tilt = np.array([r[2] for r in rows])
    pred, chosen = leave_one_person_out(people, lambda m: choose_tilt(y[m], tilt[m]),
                                        lambda m, t: tilt_rule(tilt[m], t))
    ba, rec = balanced(y, pred)
    return choose_tilt(y, tilt), chosen, ba, rec


DOWN_THRESHOLDS = np.arange(30, 96) / 100.0
EMOTION_VALID_BIT = 3  # StateId::MouthEmotion in p_valid


def labelled_probabilities(data, build):
    """(person, label, P(corners down), P(smile)) of every labelled clip frame
    with a face; a state that was not valid has both 0 (neutral)."""
    out = []
    for person, y, r in sd.labelled_heldout(data, build, "emo", "states.csv"):
        if r["face"] != "1":
            continue
        valid = int(r["p_valid"]) >> EMOTION_VALID_BIT & 1
        out.append((person, y, int(r["p_p_emo-1"]) / 16384 if valid else 0.0,
                    int(r["p_p_emo1"]) / 16384 if valid else 0.0))
    return out


def down_rule(t, down, up):
    """The stage's decision: the most probable class, corners down only above t."""
    neutral = 1.0 - down - up
    most = np.where((down >= neutral) & (down >= up), -1, np.where(up >= neutral, 1, 0))
    return np.where((most == -1) & (down <= t), 0, most)


def choose_down(y, down, up):
    for t in DOWN_THRESHOLDS:
        if np.mean(down_rule(t, down[y == 0], up[y == 0]) == -1) <= MAX_FALSE_ALARMS:
            return t
    return DOWN_THRESHOLDS[-1]


def corners_down_lopo(rows):
    """(threshold on all, per-person thresholds, balanced accuracy %,
    corners-down recall, false alarms), leaving one person out."""
    people = np.array([r[0] for r in rows])
    y = np.array([r[1] for r in rows])
    down = np.array([r[2] for r in rows])
    up = np.array([r[3] for r in rows])
    pred, chosen = leave_one_person_out(people, lambda m: choose_down(y[m], down[m], up[m]),
                                        lambda m, t: down_rule(t, down[m], up[m]))
    ba, _ = balanced(y, pred)
    return (choose_down(y, down, up), chosen, ba, float(np.mean(pred[y == -1] == -1)),
            float(np.mean(pred[y == 0] == -1)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--build", default="build/states")
    a = ap.parse_args()
    tilts = labelled_tilts(a.data, a.build)
    downs = labelled_probabilities(a.data, a.build)
    if not tilts or not downs:
        sys.exit("rules.py: no held-out runs with labels (train.py --heldout)")
    y = np.array([r[1] for r in tilts])
    t_all, chosen, ba, rec = asymmetry_lopo(tilts)
    print(f"asymmetry: {len(tilts)} labelled frames of {len({r[0] for r in tilts})} people, askew "
          f"{int(np.sum(y == -1))} / {int(np.sum(y == 1))} (-1 / +1)")
    print(f"  threshold on every person: {t_all:.4f} D ({int(round(t_all * 256))} in Q7_8)")
    print(f"  leave one person out: thresholds {min(chosen):.4f}-{max(chosen):.4f} D, balanced accuracy "
          f"{ba:.1f} % (recall -1 {100 * rec[0]:.0f} %, level {100 * rec[1]:.1f} %, +1 {100 * rec[2]:.0f} %)")
    t_all, chosen, ba, recall, alarms = corners_down_lopo(downs)
    print(f"corners down: {len(downs)} labelled frames, {sum(r[1] == -1 for r in downs)} corners down")
    print(f"  threshold on every person: {t_all:.2f}")
    print(f"  leave one person out: thresholds {min(chosen):.2f}-{max(chosen):.2f}, emotion balanced accuracy "
          f"{ba:.1f} %, corners down found {100 * recall:.1f} %, neutral mouths called down {100 * alarms:.1f} %")


if __name__ == "__main__":
    main()
