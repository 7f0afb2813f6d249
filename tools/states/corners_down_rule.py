#!/usr/bin/env python3
"""The personal stage's bar for corners down (states::StateOptions::
cornersDownProbability): the mouth's corners are down only when that class is
the most probable and its fused probability is above a threshold; otherwise
the mouth is neutral. The threshold is the lowest at which at most 5 % of the
labelled neutral mouths read corners down (the issue's bound on false alarms).

Reads the held-out runs of train.py --heldout (BUILD/heldout/STEM/states.csv:
the personal stage's fused probabilities of corners down and smile for a
person the model never saw) and the clip labels, and prints:
  - the threshold chosen on every labelled person (the shipped default);
  - leave one person out: for each person, the threshold chosen on the others
    alone, applied to that person; balanced accuracy of the mouth's emotion
    over all, corners-down recall and false alarms.

    build/states/venv/bin/python tools/states/corners_down_rule.py --data ../shared/data --build build/states
"""
import argparse
import csv
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import states_data as sd  # noqa: E402

MAX_FALSE_ALARMS = 0.05
THRESHOLDS = np.arange(30, 96) / 100.0
EMOTION_VALID_BIT = 3  # StateId::MouthEmotion in p_valid


def labelled_probabilities(data, build):
    """(person, label, P(corners down), P(smile)) of every labelled clip frame
    with a face; a state that was not valid has both 0 (neutral)."""
    out = []
    cache = {}
    for l in sd.video_labels(data):
        try:
            y = int(l.get("emo", ""))
        except ValueError:
            continue
        stem = sd.clip_stem(l["clip"])
        if stem not in cache:
            path = os.path.join(build, "heldout", stem, "states.csv")
            cache[stem] = {int(r["frame"]): r for r in csv.DictReader(open(path))} if os.path.exists(path) else {}
        r = cache[stem].get(int(l["frame"]))
        if r is None or r["face"] != "1":
            continue
        valid = int(r["p_valid"]) >> EMOTION_VALID_BIT & 1
        down = int(r["p_p_emo-1"]) / 16384 if valid else 0.0
        up = int(r["p_p_emo1"]) / 16384 if valid else 0.0
        out.append((sd.clip_person(l["clip"]), y, down, up))
    return out


def decide(t, down, up):
    """The stage's decision: the most probable class, corners down only above t."""
    neutral = 1.0 - down - up
    most = np.where((down >= neutral) & (down >= up), -1, np.where(up >= neutral, 1, 0))
    return np.where((most == -1) & (down <= t), 0, most)


def choose(y, down, up):
    for t in THRESHOLDS:
        if np.mean(decide(t, down[y == 0], up[y == 0]) == -1) <= MAX_FALSE_ALARMS:
            return t
    return THRESHOLDS[-1]


def leave_one_person_out(rows):
    """(threshold on all, per-person thresholds, balanced accuracy %,
    corners-down recall, false alarms) with each person's threshold chosen on
    the others alone."""
    people = np.array([r[0] for r in rows])
    y = np.array([r[1] for r in rows])
    down = np.array([r[2] for r in rows])
    up = np.array([r[3] for r in rows])
    pred = np.zeros(len(rows), int)
    chosen = []
    for p in sorted(set(people)):
        o = people != p
        t = choose(y[o], down[o], up[o])
        chosen.append(t)
        pred[people == p] = decide(t, down[people == p], up[people == p])
    ba = 100 * float(np.mean([np.mean(pred[y == c] == c) for c in (-1, 0, 1)]))
    return (choose(y, down, up), chosen, ba, float(np.mean(pred[y == -1] == -1)),
            float(np.mean(pred[y == 0] == -1)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--build", default="build/states")
    a = ap.parse_args()
    rows = labelled_probabilities(a.data, a.build)
    if not rows:
        sys.exit("corners_down_rule.py: no held-out runs with labels (train.py --heldout)")
    t_all, chosen, ba, recall, alarms = leave_one_person_out(rows)
    print(f"{len(rows)} labelled frames, {sum(r[1] == -1 for r in rows)} corners down")
    print(f"threshold on every person: {t_all:.2f}")
    print(f"leave one person out: thresholds {min(chosen):.2f}-{max(chosen):.2f}, emotion balanced accuracy "
          f"{ba:.1f} %, corners down found {100 * recall:.1f} %, neutral mouths called down {100 * alarms:.1f} %")


if __name__ == "__main__":
    main()
