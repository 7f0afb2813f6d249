#!/usr/bin/env python3
"""Hand labelling of face-state candidates: numbered contact sheets of large
crops from the original images, and the CSV files the labels go into.

    label_sheets.py make --task mouth --data ../shared/data --build build/states --out build/states/sheets
    label_sheets.py make --task mouth --model config/states/state_model.bin ...   # second round
    label_sheets.py make --task mouth --heldout ...   # every held-out image, for test truth
    label_sheets.py make --task eyes --hard 600 ...   # training images the labels likely get wrong
    label_sheets.py show --task mouth --labels tools/states/labels/mouth.csv --out build/states/check

`make` picks the candidates of a task (the rare classes the datasets' own
labels do not give, plus look-alikes of the common class so that the labels
teach the difference), crops the region around the landmarks that
mien-states-features found (build/states/images/landmarks.csv), and writes
SHEET.png with numbered tiles and SHEET.txt with one line per tile (number,
file). A labeller looks at each sheet and writes one CSV line per tile into
tools/states/labels/<task>.csv in the codes of ../shared/data/labels/videos.csv:

    task   columns   codes
    mouth  emo shp   emo -1 corners down / 0 / 1 smile; shp -1 pouty / 0 / 1 stretched
    lips   mo        1 lips apart (mouth open, any gap) / 0 lips together
    brows  fr        1 brows drawn together and down (frown) / 0
    eyes   ecl ecr   1 closed / 0 open, image-left eye then image-right eye
    face   asym      -1 image-left side raised or closed / 0 / 1 image-right side

"?" is "not clear"; the training leaves those out. With --model, `make` picks
the images (not yet hand-labelled for the task) that the model puts in a rare
class: its false alarms and missed-by-the-teacher positives are what the next
training most needs labelled. With --heldout, `make` takes every image of the
held-out people (states_data.test_person) not yet hand-labelled for the task,
in a fixed shuffled order and blind to any model, so that the test figures
can be counted on hand labels alone; --train-sample N does the same for N
random images of the training people; --hard N picks N training-people
images whose training labels are likely wrong (hard_candidates). `show` draws a sheet of
labelled tiles with their labels, for checking a sample by eye."""
import argparse
import csv
import os
import sys

import numpy as np
from PIL import Image, ImageDraw

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import states_data as sd  # noqa: E402

G = {n: i for i, n in enumerate(sd.GEO)}
TASKS = {  # columns, tile size (w, h), crop size in interocular units (w, h)
    "mouth": (["emo", "shp"], (150, 100), (1.5, 1.0)),
    "lips": (["mo"], (150, 100), (1.5, 1.0)),
    "brows": (["fr"], (180, 90), (2.2, 1.1)),
    "eyes": (["ecl", "ecr"], (200, 70), (2.4, 0.84)),
    "face": (["asym"], (130, 150), (2.4, 2.77)),
}
RARE = ["sadness", "anger", "disgust", "contempt", "fear"]
# The patch regions a task's labels train (valid-region bits of the records).
TASK_REGIONS = {"mouth": ["mouth"], "lips": ["mouth"], "brows": ["brows"], "eyes": ["eye_right", "eye_left"],
                "face": ["face"]}


def trainable(rec, task):
    """Records whose patch for the task could be cropped: the only ones a
    label of the task can train (a model scores the others on empty
    features, so their answers mean nothing)."""
    valid = np.asarray(rec["valid"])
    bits = sum(sd.REGION_BIT[r] for r in TASK_REGIONS[task])
    return (valid & bits) > 0


def not_labelled(rows, items, data, task):
    """Per item: no hand label yet in any of the task's columns."""
    hand = sd.hand_labels(data)
    cols = TASKS[task][0]
    return np.array([not any(c in hand.get(sd.rel_name(rows[i][0]), {}) for c in cols) for i in items],
                    dtype=bool)


def model_scores(rec, build, model, tool):
    """The model's class probabilities of these records, through the core's
    integer code (mien-states-features score)."""
    import subprocess
    feat = os.path.join(build, "label_candidates.bin")
    np.asarray(rec).tofile(feat)
    out = os.path.join(build, "label_candidates.csv")
    subprocess.run([tool, "score", feat, model, out], check=True)
    return np.genfromtxt(out, delimiter=",", names=True)


def load_image(path, scale):
    """The image as mien-states-features saw it: upscaled when small, then its
    border repeated by a fifth of the width on every side."""
    img = Image.open(path).convert("L")
    if scale != 1.0:
        img = img.resize((round(img.width * scale), round(img.height * scale)), Image.BICUBIC)
    a = np.asarray(img)
    pad = a.shape[1] // 5
    return np.pad(a, pad, mode="edge")


def crop(task, grey, lm):
    _, (tw, th), (cw, ch) = TASKS[task]
    er, el = lm[36:42].mean(0), lm[42:48].mean(0)
    d = np.linalg.norm(el - er)
    ax = (el - er) / max(d, 1e-6)
    ay = np.array([-ax[1], ax[0]])
    centre = {"mouth": lm[48:68].mean(0), "lips": lm[48:68].mean(0), "brows": lm[17:27].mean(0) * 0.6 + (er + el) / 2 * 0.4,
              "eyes": (er + el) / 2, "face": (er + el) / 2 + ay * 0.75 * d}[task]
    # Affine map from tile pixels to image pixels, aligned on the eye line.
    sx, sy = cw * d / tw, ch * d / th
    o = centre - ax * sx * tw / 2 - ay * sy * th / 2
    coeffs = (ax[0] * sx, ay[0] * sy, o[0], ax[1] * sx, ay[1] * sy, o[1])
    return Image.fromarray(grey).transform((tw, th), Image.AFFINE, coeffs, Image.BILINEAR)


def candidates(task, data, build):
    """(item, file) of the task's candidates, in a stable shuffled order."""
    rows = sd.image_list(data)
    rec = sd.load_records(os.path.join(build, "images", "features.bin"))
    rec0 = rec[np.asarray(rec["aug"]) == 0]
    items = np.asarray(rec0["item"])
    geo = np.asarray(rec0["geo"], dtype=np.float64) / 256
    ds = np.array([rows[i][2] for i in items])
    src = np.array([rows[i][4] for i in items])
    pick = np.zeros(len(items), dtype=bool)

    def top(measure, n, mask, largest):
        idx = np.nonzero(mask)[0]
        order = np.argsort(measure[idx])
        if largest:
            order = order[::-1]
        pick[idx[order[:n]]] = True

    rare = (ds == "expressions") & np.isin(src, RARE)
    calm = ((ds == "expressions") & (src == "neutral")) | ((ds == "smiles") & (src == "nosmile"))
    yale = ds == "yale"
    if task == "mouth":
        pick |= rare | (yale & np.isin(src, ["sad", "happy", "surprised", "wink"]))
        top(geo[:, G["corner_drop"]], 150, calm, True)       # neutral mouths that look down
        top(geo[:, G["mouth_width"]], 80, calm, False)       # narrow: pouts?
    elif task == "lips":
        # Lips neither clearly apart nor clearly together by the landmarks:
        # where the teacher says nothing and talking mouths are.
        gap = geo[:, G["lip_gap"]]
        band = np.nonzero((gap > 0.015) & (gap < 0.08))[0]
        rng = np.random.default_rng(13)
        pick[rng.choice(band, min(600, len(band)), replace=False)] = True
    elif task == "brows":
        pick |= rare | (yale & np.isin(src, ["sad", "surprised", "sleepy"]))
        top(-geo[:, G["brow_gap"]], 150, calm, True)         # narrow inner-brow gap
    elif task == "eyes":
        ear = np.minimum(geo[:, G["ear_r"]], geo[:, G["ear_l"]])
        pick |= yale & np.isin(src, ["sleepy", "wink"])
        top(ear, 700, ~yale, False)                          # the lowest eye aspect ratios
    elif task == "face":
        pick |= ((ds == "expressions") & (src == "contempt")) | (yale & (src == "wink"))
        ahead = np.abs(geo[:, G["mouth_offset"]]) < 0.06
        top(np.abs(geo[:, G["corner_tilt"]]), 250, ahead & ~yale, True)
        top(np.abs(geo[:, G["ear_diff"]]), 100, ahead & ~yale, True)
    sel = items[pick]
    rng = np.random.default_rng(11)
    sel = sel[rng.permutation(len(sel))]
    return [(int(i), os.path.relpath(rows[i][0], os.path.join(data, "faces"))) for i in sel], rows


def model_candidates(task, data, build, model, tool):
    """Images the model puts in the task's rare classes, not hand-labelled yet."""
    rows = sd.image_list(data)
    rec = sd.load_records(os.path.join(build, "images", "features.bin"))
    idx = np.nonzero(np.asarray(rec["aug"]) == 0)[0]
    sc = model_scores(rec[idx], build, model, tool)
    items = np.asarray(rec[idx]["item"])

    def best(name, classes):
        return np.array(classes)[np.argmax(np.stack([sc[f"{name}_{k}"] for k in range(len(classes))], 1), 1)]
    if task == "eyes":
        pick = (sc["eye_closed_1"] > sc["eye_closed_0"]) | (sc["eye_left_1"] > sc["eye_left_0"])
    elif task == "mouth":
        pick = (best("mouth_emotion", [-1, 0, 1]) == -1) | (best("mouth_shape", [-1, 0, 1]) == -1)
    elif task == "brows":
        pick = sc["brow_frown_1"] > sc["brow_frown_0"]
    else:
        pick = best("asymmetry", [-1, 0, 1]) != 0
    pick &= trainable(rec[idx], task) & not_labelled(rows, items, data, task)
    sel = [int(i) for i in items[pick]]
    rng = np.random.default_rng(12)
    sel = [sel[i] for i in rng.permutation(len(sel))]
    return [(i, sd.rel_name(rows[i][0])) for i in sel], rows


def census_candidates(task, data, build, heldout, n=None, seed=14):
    """Images not hand-labelled for the task, blind to any model: with
    heldout, every held-out person's image; otherwise a random sample of n
    images of the training people (the datasets with identities)."""
    rows = sd.image_list(data)
    rec = sd.load_records(os.path.join(build, "images", "features.bin"))
    items = np.asarray(rec[np.asarray(rec["aug"]) == 0]["item"])
    free = not_labelled(rows, items, data, task)
    sel = [int(i) for i, f in zip(items, free)
           if f and rows[i][2] != "smiles" and sd.test_person(rows[i][3]) == heldout]
    rng = np.random.default_rng(seed)
    sel = [sel[i] for i in rng.permutation(len(sel))][:n]
    return [(i, sd.rel_name(rows[i][0])) for i in sel], rows


def hard_candidates(task, data, build, model, tool, mp_measures, n, seed=16):
    """Training people's images, not hand-labelled for the task, where the
    labels the training has are likely wrong or missing (round 5: the
    census's misses). eyes: the lowest eye aspect ratios of MediaPipe's mesh
    (laughing and half-closed eyes that dlib's eye points leave open);
    brows: the model's frown answers and the unhappy faces whose inner-brow
    gap lies between the teacher's thresholds (mild frowns); mouth: the
    model's smiles on faces the dataset does not call happy, and its
    non-smiles on faces it does (teeth of talking mouths, closed smiles).
    Worst first, then cut to n; the held-out people are never picked."""
    rows = sd.image_list(data)
    rec = sd.load_records(os.path.join(build, "images", "features.bin"))
    idx = np.nonzero(np.asarray(rec["aug"]) == 0)[0]
    items = np.asarray(rec[idx]["item"])
    geo = np.asarray(rec[idx]["geo"], dtype=np.float64) / 256
    src = np.array([rows[i][4] for i in items])
    ok = np.array([rows[i][2] == "smiles" or not sd.test_person(rows[i][3]) for i in items])
    ok &= trainable(rec[idx], task) & not_labelled(rows, items, data, task)
    happy = np.isin(src, ["smile", "happiness", "happy"])
    if task == "eyes":
        mp = sd.mediapipe_eyes(mp_measures)
        if not mp:
            raise SystemExit("label_sheets.py: --hard --task eyes needs --mp-measures (mediapipe_baseline.py measure)")
        ear = np.array([min(mp.get(sd.rel_name(rows[i][0]), (1.0, 1.0))) for i in items])
        badness = -ear
        ok &= ear < 0.16
    else:
        if not model:
            raise SystemExit("label_sheets.py: --hard needs --model for this task")
        sc = model_scores(rec[idx], build, model, tool)
        if task == "brows":
            p = sc["brow_frown_1"] / (sc["brow_frown_0"] + sc["brow_frown_1"])
            bgap = geo[:, G["brow_gap"]]
            unhappy = np.isin(src, RARE + ["sad"])
            mild = unhappy & (bgap > 0.28) & (bgap < 0.36)
            ok &= (p > 0.5) | mild
            badness = p + mild
        elif task == "mouth":
            e = np.stack([sc[f"mouth_emotion_{k}"] for k in range(3)], 1)
            p = e[:, 2] / np.maximum(e.sum(1), 1)
            wrong = np.where(happy, 1 - p, p)
            ok &= wrong > 0.5
            badness = wrong
        else:
            raise SystemExit(f"label_sheets.py: --hard has no rule for task {task}")
    sel = np.nonzero(ok)[0]
    sel = sel[np.argsort(-badness[sel], kind="stable")][:n]
    rng = np.random.default_rng(seed)
    sel = sel[rng.permutation(len(sel))]
    return [(int(items[i]), sd.rel_name(rows[items[i]][0])) for i in sel], rows


def sheet(task, tiles, cols):
    _, (tw, th), _ = TASKS[task]
    rows = (len(tiles) + cols - 1) // cols
    img = Image.new("L", (cols * (tw + 6), rows * (th + 16)), 255)
    draw = ImageDraw.Draw(img)
    for k, (tile, text) in enumerate(tiles):
        x, y = (k % cols) * (tw + 6), (k // cols) * (th + 16)
        img.paste(tile, (x, y))
        draw.text((x + 2, y + th + 2), text, fill=0)
    return img


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cmd", choices=["make", "show"])
    ap.add_argument("--task", required=True, choices=sorted(TASKS))
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--build", default="build/states")
    ap.add_argument("--out", default="build/states/sheets")
    ap.add_argument("--labels", help="show: the labels CSV")
    ap.add_argument("--per-sheet", type=int, default=30)
    ap.add_argument("--model", help="make: candidates from this model's rare-class answers")
    ap.add_argument("--heldout", action="store_true", help="make: every held-out image not labelled yet")
    ap.add_argument("--train-sample", type=int, metavar="N",
                    help="make: N random images of the training people not labelled yet")
    ap.add_argument("--hard", type=int, metavar="N",
                    help="make: N training-people images whose labels are likely wrong (see hard_candidates)")
    ap.add_argument("--mp-measures", default="build/mp/measures.csv", help="make --hard --task eyes: the mesh's measures")
    ap.add_argument("--features-tool", default="build/release/tools/mien-states-features")
    ap.add_argument("--prefix", help="make: sheet name prefix (default: the task, or TASK_r2 with --model)")
    ap.add_argument("--sample", type=int, default=60, help="show: tiles drawn at random")
    a = ap.parse_args()
    lms = sd.load_landmarks(a.build)
    os.makedirs(a.out, exist_ok=True)
    cols = 6 if a.task != "face" else 8
    if a.cmd == "make":
        if a.hard:
            cands, rows = hard_candidates(a.task, a.data, a.build, a.model, a.features_tool, a.mp_measures, a.hard)
        elif a.model:
            cands, rows = model_candidates(a.task, a.data, a.build, a.model, a.features_tool)
        elif a.heldout or a.train_sample:
            cands, rows = census_candidates(a.task, a.data, a.build, a.heldout, a.train_sample, 14 if a.heldout else 15)
        else:
            cands, rows = candidates(a.task, a.data, a.build)
        prefix = a.prefix or (a.task + "_hd" if a.hard else a.task + "_r2" if a.model else a.task + "_ho" if a.heldout else
                              a.task + "_ts" if a.train_sample else a.task)
        n_sheets = (len(cands) + a.per_sheet - 1) // a.per_sheet
        for s in range(n_sheets):
            part = cands[s * a.per_sheet:(s + 1) * a.per_sheet]
            tiles = []
            for k, (item, _) in enumerate(part):
                scale, lm = lms[item]
                tiles.append((crop(a.task, load_image(rows[item][0], scale), lm), str(k)))
            base = os.path.join(a.out, f"{prefix}_{s:02d}")
            sheet(a.task, tiles, cols).save(base + ".png")
            with open(base + ".txt", "w") as f:
                for k, (_, name) in enumerate(part):
                    f.write(f"{k},{name}\n")
        print(f"{len(cands)} candidates on {n_sheets} sheets in {a.out}/{prefix}_NN.png")
    else:
        rows = sd.image_list(a.data)
        by_name = {os.path.relpath(r[0], os.path.join(a.data, "faces")): i for i, r in enumerate(rows)}
        with open(a.labels) as f:
            lab = list(csv.DictReader(l for l in f if not l.startswith("#")))
        rng = np.random.default_rng(5)
        lab = [lab[i] for i in rng.permutation(len(lab))[:a.sample]]
        tiles = []
        for r in lab:
            item = by_name[r["file"]]
            scale, lm = lms[item]
            text = " ".join(r.get(c, "") for c in TASKS[a.task][0])
            tiles.append((crop(a.task, load_image(rows[item][0], scale), lm), text))
        out = os.path.join(a.out, f"check_{a.task}.png")
        sheet(a.task, tiles, cols).save(out)
        print(out)


if __name__ == "__main__":
    main()
