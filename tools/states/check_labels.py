#!/usr/bin/env python3
"""Contact sheets of a random sample of the training labels, to check them by
eye: build/states/check_<classifier>_<value>.png, one tile per unmirrored,
unaugmented image, numbered (the sheet's caption lists the dataset label).

    python3 tools/states/check_labels.py --data ../shared/data --build build/states [--n 40]"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import contact_sheet  # noqa: E402
import states_data as sd  # noqa: E402
from train import teacher_labels  # noqa: E402

CHECKS = [("eye_right", "eye_right", [1, 0]), ("mouth_closed", "mouth", [1, 0]),
          ("mouth_emotion", "mouth", [-1, 1, 0]), ("mouth_shape", "mouth", [-1, 1]),
          ("brow_frown", "brows", [1, 0]), ("asymmetry", "face", [-1, 1])]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--build", default="build/states")
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    rows = sd.image_list(a.data)
    d = os.path.join(a.build, "images")
    rec = sd.load_records(os.path.join(d, "features.bin"))
    base = np.nonzero(np.asarray(rec["aug"]) == 0)[0]
    rec0 = rec[base]
    labels, _ = teacher_labels(rows, rec0, sd.hand_labels(a.data))
    patches = np.fromfile(os.path.join(d, "patches.bin"), dtype=np.uint8)
    rng = np.random.default_rng(a.seed)
    for name, region, values in CHECKS:
        for v in values:
            idx = np.nonzero(labels[name] == v)[0]
            pick = rng.choice(idx, min(a.n, len(idx)), replace=False)
            items = [int(rec0["item"][i]) for i in pick]
            tags = [rows[i][4][:6] for i in items]
            out = os.path.join(a.build, f"check_{name}_{v}.png")
            contact_sheet.sheet(patches, items, region, tags, scale=3, cols=10).save(out)
            print(f"{out}: {len(pick)} of {len(idx)} labelled {v}")


if __name__ == "__main__":
    main()
