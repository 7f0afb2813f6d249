#!/usr/bin/env python3
"""Chooses a classifier's SVM settings by person-level cross-validation on the
training people only (the held-out fifth is never read), scored on their hand
labels (balanced accuracy), so that the test figures stay untouched.

    cross_validate.py --classifier eye_closed --C 0.02,0.08,0.3 [--geo 1,8] [--folds 4]

--geo multiplies the geometric measures' scale for the solver (a larger scale
regularises them less). Prints one line per setting."""
import argparse
import os
import sys
import zlib

import numpy as np
from sklearn.svm import LinearSVC

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import states_data as sd  # noqa: E402
import train as T  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--build", default="build/states")
    ap.add_argument("--classifier", required=True, choices=[c[1] for c in T.CLASSIFIERS])
    ap.add_argument("--C", default="0.02")
    ap.add_argument("--geo", default="1")
    ap.add_argument("--folds", type=int, default=4)
    ap.add_argument("--cap", type=int, default=6000, help="training samples per class at most")
    ap.add_argument("--mp-measures", default="", help="as train.py's (MediaPipe eye teacher)")
    a = ap.parse_args()
    rows = sd.image_list(a.data)
    rec = sd.load_records(os.path.join(a.build, "images", "features.bin"))
    items = np.asarray(rec["item"])
    person = np.array([rows[i][3] for i in items])
    dataset = np.array([rows[i][2] for i in items])
    held_out = np.array([sd.test_person(p) for p in person]) & (dataset != "smiles")
    labels, looked = T.teacher_labels(rows, rec, sd.hand_labels(a.data), sd.mediapipe_eyes(a.mp_measures))
    # Folds by person, independent of the held-out split's hash bucket.
    fold = np.array([zlib.crc32(p.encode()) // 5 % a.folds for p in person])
    first = np.asarray(rec["aug"]) == 0
    _, name, region, classes = next(c for c in T.CLASSIFIERS if c[1] == a.classifier)
    hand = looked["eye_right"] | looked["eye_left"] if name == "eye_closed" else looked[name]
    rng = np.random.default_rng(1)
    base_geo = T.GEO_SCALE
    for g in (float(v) for v in a.geo.split(",")):
        T.GEO_SCALE = base_geo * g
        for C in (float(v) for v in a.C.split(",")):
            ys, ps = [], []
            for f in range(a.folds):
                x, y, _ = T.samples(rec, labels, name, region, ~held_out & (fold != f))
                keep = T.cap_per_class(y, a.cap, rng)
                x, y = x[keep], y[keep]
                xt, yt, it = T.samples(rec, labels, name, region, ~held_out & (fold == f) & first)
                scores = [LinearSVC(C=C, class_weight="balanced", max_iter=3000, dual=False)
                          .fit(x, y == c).decision_function(xt)
                          for c in ([1] if len(classes) == 2 else classes)]
                pred = (scores[0] > 0).astype(int) if len(classes) == 2 else \
                    np.array(classes)[np.argmax(np.stack(scores, 1), 1)]
                ys.append(yt[hand[it]])
                ps.append(pred[hand[it]])
            y, p = np.concatenate(ys), np.concatenate(ps)
            recalls = [np.mean(p[y == c] == c) for c in classes if np.any(y == c)]
            print(f"{name} geo x{g:g} C {C:g}: {len(y)} hand-labelled "
                  f"{[int(np.sum(y == c)) for c in classes]}, balanced {np.mean(recalls):.3f}, "
                  f"recalls {[round(float(r), 2) for r in recalls]}", flush=True)
    T.GEO_SCALE = base_geo


if __name__ == "__main__":
    main()
