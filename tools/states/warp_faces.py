#!/usr/bin/env python3
"""Synthetic one-sided smirks for the asymmetry classifier, which has too few
real positives to learn from (2 of 1014 random held-out web faces were
asymmetric by hand count, and the geometric teacher's askew mouths were
92-100 % wrong).

From neutral, closed-mouth, level, frontal faces of the TRAINING people only
(never the held-out fifth), one mouth corner is pulled up by 0.07-0.13
interocular distances D (and out by 0-0.04 D) with a smooth Gaussian
displacement field (sigma 0.25 D) around it, so that the skin texture moves
with the corner as in a real smirk. The image is written as PNG; the
extractor then finds its landmarks again like on any image, so the
geometric measures come from the warped pixels, not from the warp.

Labels in image terms: the image-left corner (landmark 48) raised is
asymmetry -1, the image-right corner (54) is +1; mirrored records flip it.

    warp_faces.py --data ../shared/data --build build/states --out build/states/smirks [--count 2000]

(train.py calls make_smirks itself.)"""
import argparse
import os
import sys

import numpy as np
from PIL import Image
from scipy.ndimage import map_coordinates

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import states_data as sd  # noqa: E402

G = {n: i for i, n in enumerate(sd.GEO)}


def candidates(rows, rec):
    """Items of neutral training-people faces with a level, closed, centred mouth."""
    r0 = rec[np.asarray(rec["aug"]) == 0]
    items = np.asarray(r0["item"])
    geo = np.asarray(r0["geo"], dtype=np.float64) / 256
    ds = np.array([rows[i][2] for i in items])
    src = np.array([rows[i][4] for i in items])
    held_out = np.array([sd.test_person(rows[i][3]) for i in items]) & (ds != "smiles")
    neutral = ((ds == "expressions") & (src == "neutral")) | ((ds == "smiles") & (src == "nosmile"))
    ok = neutral & ~held_out & (np.abs(geo[:, G["mouth_offset"]]) < 0.05) & \
        (np.abs(geo[:, G["corner_tilt"]]) < 0.02) & (geo[:, G["lip_gap"]] < 0.05)
    return items[ok]


def smirk(img, lm, rng):
    """(warped image, label) for one image and its landmarks (image pixels)."""
    er, el = lm[36:42].mean(0), lm[42:48].mean(0)
    d = np.linalg.norm(el - er)
    ax = (el - er) / d
    up = np.array([ax[1], -ax[0]])  # towards the brows (image y points down)
    left = bool(rng.integers(2))
    corner, out = (lm[48], -ax) if left else (lm[54], ax)
    v = up * d * rng.uniform(0.07, 0.13) + out * d * rng.uniform(0.0, 0.04)
    sigma = 0.25 * d
    h, w = img.shape
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    weight = np.exp(-((xx - corner[0]) ** 2 + (yy - corner[1]) ** 2) / (2 * sigma * sigma))
    # Backward map: |grad(weight * v)| <= |v| / sigma * e^-1/2 < 0.35, so the
    # field is smooth and invertible and p - weight(p) v is its inverse to
    # first order.
    warped = map_coordinates(img, [yy - weight * v[1], xx - weight * v[0]], order=1, mode="nearest")
    return np.clip(warped + 0.5, 0, 255).astype(np.uint8), (-1 if left else 1)


def make_smirks(data, build, out_dir, count, seed=21, log=print):
    """Writes out_dir/img/*.png, out_dir/list.txt (the extractor's list) and
    out_dir/labels.csv (name, person, asymmetry, source item); returns the
    (name, person, label) rows."""
    rows = sd.image_list(data)
    rec = sd.load_records(os.path.join(build, "images", "features.bin"))
    lms = sd.load_landmarks(build)
    rng = np.random.default_rng(seed)
    cand = candidates(rows, rec)
    cand = [int(i) for i in rng.choice(cand, min(count, len(cand)), replace=False) if int(i) in lms]
    os.makedirs(os.path.join(out_dir, "img"), exist_ok=True)
    made = []
    for k, i in enumerate(cand):
        path, tight, _, person, _ = rows[i]
        scale, lm = lms[i]
        img = np.asarray(Image.open(path).convert("L"), dtype=np.float64)
        pad = int(round(img.shape[1] * scale)) // 5
        warped, label = smirk(img, (lm - pad) / scale, rng)
        name = f"smirk{k:05d}.png"
        Image.fromarray(warped).save(os.path.join(out_dir, "img", name))
        made.append((name, tight, person, label, i))
        if (k + 1) % 250 == 0:
            log(f"      {k + 1} / {len(cand)} smirks")
    with open(os.path.join(out_dir, "list.txt"), "w") as f:
        for name, tight, *_ in made:
            f.write(os.path.join(os.path.abspath(out_dir), "img", name) + ("\ttight" if tight else "") + "\n")
    with open(os.path.join(out_dir, "labels.csv"), "w") as f:
        f.write("file,person,asym,source_item\n")
        for name, _, person, label, i in made:
            f.write(f"{name},{person},{label},{i}\n")
    return made


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--build", default="build/states")
    ap.add_argument("--out", default="build/states/smirks")
    ap.add_argument("--count", type=int, default=2000)
    a = ap.parse_args()
    print(f"{len(make_smirks(a.data, a.build, a.out, a.count))} smirks in {a.out}")


if __name__ == "__main__":
    main()
