#!/usr/bin/env python3
"""The MediaPipe geometric-rules baseline of mien's face states: MediaPipe's
face mesh (the legacy mp.solutions.face_mesh of the 0.10.21 wheel, which ships
its model and runs offline) and the published landmark rules (eye aspect ratio
etc.), scored on exactly the hand-labelled items that mien's state model is
evaluated on, so that the two can be put side by side.

    python3 -m venv build/mp/venv
    build/mp/venv/bin/pip install -r tools/states/requirements-baseline.txt
    build/mp/venv/bin/python tools/states/mediapipe_baseline.py measure \\
        --data ../shared/data --labels-dir tools/states/labels --out build/mp/measures.csv
    build/mp/venv/bin/python tools/states/mediapipe_baseline.py report \\
        --measures build/mp/measures.csv --data ../shared/data --labels-dir tools/states/labels \\
        [--heldout-only] --out build/mp/report.md

`measure` runs the mesh (refine_landmarks=True, max_num_faces=1) on
  - every labelled clip frame (states_data.video_labels: the shared
    labels/frames.json and the project's tools/states/labels/clips/frames.csv;
    frame = 0-based index of the frame as OpenCV reads the clip, as
    mien-states-features counts it).
    The clips are played through in the mesh's video mode
    (static_image_mode=False: detection once, then tracking), as one would run
    it on a camera; --clip-mode static treats each labelled frame alone;
  - images of faces/ (static_image_mode=True): with --images labelled (the
    default) those named in any hand-label file (labels/expressions.csv and
    every CSV of --labels-dir), with --images all every image of
    faces/expressions, faces/yale and faces/smiles. Like mien's own extractor,
    images narrower than 200 px are upscaled to 256 px wide, and the tight
    crops (expressions, smiles) are padded by a fifth of their width on every
    side by repeating the border, so that the detector finds the face.
One CSV row per item: key (clip:frame, or the path relative to faces/), the
set, found 0/1, and the measures below; --resume keeps the rows already in
--out and measures only the items missing there.

`report` applies the rules, compares them with the hand labels of two test
sets (the clip frames, labels/videos.csv; the images, labels/expressions.csv
plus every CSV under --labels-dir whose header has a 'file' column and state
columns, e.g. mouth.csv file,emo,shp / brows.csv file,fr / eyes.csv
file,ecl,ecr / face.csv file,asym, or the drafts build/states/labels_parts/
L*.csv in the same formats; an image labelled differently in two files counts
as unclear) and writes, per set and for both together, a markdown table per
state: samples per class, accuracy, balanced accuracy, recall of the rare
class(es), confusion matrix, and the threshold-free AUC of the rule's measure.
Items where the mesh found no face are left out and counted. --heldout-only
keeps only images whose person mien's split holds out
(states_data.test_person; smiles images are never held out). The per-item
predictions (key, then each state's code) go to --predictions.

Codes are the labels' codes (../shared/data/labels/videos.csv): ecl/ecr the
eye on the IMAGE's left/right (ecl = the person's right eye), mo 1 open, emo
-1 corners down / 0 / 1 smile, shp -1 pouty / 0 / 1 stretched, fr 1 frown,
asym -1 image-left side raised or closed / 0 / 1 image-right side.

The rules (fixed before any result was looked at; none is tuned on these
labels). All lengths are measured in the face's own frame (the image rotated
so that the line between the eye centres is level; eye centre = midpoint of
the eye's two corners) and divided by the inter-ocular distance IOD between
the eye centres. Where no published threshold exists, the neutral value is
that of MediaPipe's own canonical face model (canonical_face_model.obj in the
MediaPipe repository, landmark order; values below) and the threshold is that
neutral value plus or minus a round margin in IOD units.
  - ecl/ecr: eye aspect ratio EAR = (|p2-p6| + |p3-p5|) / (2 |p1-p4|) of
    Soukupova & Cech, "Real-Time Eye Blink Detection using Facial
    Landmarks", CVWW 2016, on the mesh's usual six eye points (person's right
    eye 33,160,158,133,153,144; left 362,385,387,263,373,380); closed when
    EAR < 0.2, the threshold of their simple thresholding baseline.
    (Canonical open eye: 0.234.)
  - mo: mouth aspect ratio MAR = |13-14| / |78-308| (inner-lip gap over the
    inner-corner distance); open when MAR > 0.3. There is no canonical source
    for this threshold: yawning detectors use 0.5 and more, talking / mouth
    open detectors 0.3-0.5; 0.3 is the low end of that range, chosen before
    the run. (The canonical model's lips are slightly parted: 0.127.)
  - emo: corner height = height of the outer corner (61 person's right, 291
    left) above the midpoint of 13 and 14, in IOD; the mean of the two:
    > +0.05 smile, < -0.05 corners down (canonical: -0.012, i.e. level; no
    published threshold, 0.05 IOD is about 3 mm).
  - shp: mouth width |61-291| / IOD: < 0.63 pouty, > 0.93 stretched
    (canonical 0.78 +- 0.15, about 1 cm; no published threshold). The labels
    mark smiles as stretched (every shp 1 of videos.csv is a smile), so the
    width alone decides, smiling or not.
  - fr: inner-brow gap |55-285| / IOD below 0.34 (canonical 0.387 - 0.05),
    or the inner brow (55, 285) lowered toward the inner eye corner (133,
    362): mean height above it below 0.20 IOD (canonical 0.247 - 0.05).
    No published threshold.
  - asym: a wink first (one EAR below 0.2 and the other not: the closed side,
    -1 for the image-left eye), else the difference of the corner heights
    (image-left minus image-right) beyond +-0.10 IOD: image-left raised -1,
    image-right raised 1. No published threshold.
"""
import argparse
import csv
import glob
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import states_data as sd  # noqa: E402

STATES = ["ecl", "ecr", "mo", "emo", "shp", "fr", "asym"]
NAMES = {"ecl": "eye closed, image-left", "ecr": "eye closed, image-right", "mo": "mouth open",
         "emo": "mouth emotion", "shp": "mouth shape", "fr": "brow frown", "asym": "asymmetry"}
CLASSES = {s: ([-1, 0, 1] if s in ("emo", "shp", "asym") else [0, 1]) for s in STATES}

# Mesh indices. "Right" is the person's right, which is the image's left.
EYE_R = [33, 160, 158, 133, 153, 144]
EYE_L = [362, 385, 387, 263, 373, 380]
LIP_UP, LIP_LO, IN_R, IN_L, CORNER_R, CORNER_L = 13, 14, 78, 308, 61, 291
BROW_R, BROW_L, CANTHUS_R, CANTHUS_L, NOSE_TIP = 55, 285, 133, 362, 1

# Thresholds: see the module docstring for where each one comes from.
EAR_CLOSED = 0.2
MAR_OPEN = 0.3
SMILE, CORNERS_DOWN = 0.05, -0.05
POUTY, STRETCHED = 0.63, 0.93
BROW_GAP, BROW_LOW = 0.34, 0.20
ASYM_CORNERS = 0.10

MEASURES = ["iod_px", "roll_deg", "yaw", "ear_il", "ear_ir", "mar", "mouth_width", "corner_il", "corner_ir",
            "brow_gap", "brow_h_il", "brow_h_ir"]
TIGHT = ("expressions", "smiles")
IMAGE_SETS = ("expressions", "yale", "smiles")


def ear(p, idx):
    a, b, c, d, e, f = (p[i] for i in idx)
    return (np.linalg.norm(b - f) + np.linalg.norm(c - e)) / (2.0 * np.linalg.norm(a - d))


def measures(lm, width, height):
    """Geometric measures of one mesh (normalised landmarks of an image of
    width x height pixels)."""
    p = np.array([[q.x * width, q.y * height] for q in lm.landmark])
    c_r = (p[33] + p[133]) / 2
    c_l = (p[362] + p[263]) / 2
    v = c_l - c_r
    iod = float(np.linalg.norm(v))
    roll = math.atan2(v[1], v[0])
    # Into the face's frame: eye line level, person's left eye at +x, y down.
    cs, sn = math.cos(-roll), math.sin(-roll)
    q = (p - (c_r + c_l) / 2) @ np.array([[cs, sn], [-sn, cs]]) / iod
    mid_y = (q[LIP_UP][1] + q[LIP_LO][1]) / 2
    return {
        "iod_px": iod,
        "roll_deg": math.degrees(roll),
        "yaw": float(q[NOSE_TIP][0]),  # nose tip off the eye midline, IOD: a yaw proxy
        "ear_il": ear(q, EYE_R),
        "ear_ir": ear(q, EYE_L),
        "mar": np.linalg.norm(q[LIP_UP] - q[LIP_LO]) / np.linalg.norm(q[IN_R] - q[IN_L]),
        "mouth_width": float(np.linalg.norm(q[CORNER_R] - q[CORNER_L])),
        "corner_il": mid_y - q[CORNER_R][1],  # height above the lip midpoint (y is down)
        "corner_ir": mid_y - q[CORNER_L][1],
        "brow_gap": float(np.linalg.norm(q[BROW_R] - q[BROW_L])),
        "brow_h_il": q[CANTHUS_R][1] - q[BROW_R][1],
        "brow_h_ir": q[CANTHUS_L][1] - q[BROW_L][1],
    }


def prepare(path, tight):
    """The image as mien's extractor sees it: upscaled when narrow, tight
    crops padded by repeating the border; RGB for the mesh."""
    import cv2
    img = cv2.imread(path, cv2.IMREAD_COLOR)
    if img is None:
        return None
    if img.shape[1] < 200:
        s = 256.0 / img.shape[1]
        img = cv2.resize(img, None, fx=s, fy=s, interpolation=cv2.INTER_CUBIC)
    if tight:
        pad = img.shape[1] // 5
        img = cv2.copyMakeBorder(img, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


# ---------------------------------------------------------------- labels


def image_labels(data, labels_dir):
    """faces/-relative file -> {state: code string}, merged as mien's training
    merges them (states_data.hand_labels), and the label files read."""
    labels = sd.hand_labels(data, labels_dir)
    used = [os.path.join(data, "labels", "expressions.csv")] + \
        sorted(glob.glob(os.path.join(labels_dir, "*.csv")))
    return {k: {s: v for s, v in d.items() if s in STATES} for k, d in labels.items()}, used


def clip_labels(data):
    return {f"{l['clip']}:{l['frame']}": {s: l[s] for s in STATES} for l in sd.video_labels(data)}


def heldout_persons(data):
    """faces/-relative file -> held out by mien's person-level split."""
    faces = os.path.join(data, "faces")
    out = {}
    with open(os.path.join(faces, "yale", "labels.csv")) as f:
        for r in csv.DictReader(f):
            out["yale/" + r["file"]] = sd.test_person(r["subject"])
    return out


def is_heldout(key, yale):
    ds, name = key.split("/", 1)
    if ds == "expressions":
        return sd.test_person(name.rsplit("_", 1)[0])
    if ds == "yale":
        return yale.get(key, False)
    return False  # smiles: train only


# ---------------------------------------------------------------- measure


def cmd_measure(a):
    import cv2
    import mediapipe as mp
    fm = mp.solutions.face_mesh
    done = {}
    if a.resume and os.path.exists(a.out):
        with open(a.out) as f:
            done = {r["key"]: r for r in csv.DictReader(f)}
    rows = dict(done)
    t_clip = t_img = 0.0
    n_clip = n_img = 0

    def row(key, kind, res, w, h):
        r = {"key": key, "set": kind, "found": 0}
        if res.multi_face_landmarks:
            r["found"] = 1
            r.update({k: f"{v:.5f}" for k, v in measures(res.multi_face_landmarks[0], w, h).items()})
        return r

    # Clip frames.
    wanted = {}
    for fr in sd.video_labels(a.data):
        wanted.setdefault(fr["clip"], set()).add(int(fr["frame"]))
    t0 = time.process_time()
    for clip in sorted(wanted):
        need = {f for f in wanted[clip] if f"{clip}:{f}" not in done}
        if not need:
            continue
        cap = cv2.VideoCapture(os.path.join(a.data, "videos", clip))
        if not cap.isOpened():
            sys.exit(f"cannot open clip {clip}")
        static = a.clip_mode == "static"
        last = max(need)
        with fm.FaceMesh(static_image_mode=static, refine_landmarks=True, max_num_faces=1,
                         min_detection_confidence=0.5) as mesh:
            frame = 0
            while frame <= last:
                ok, bgr = cap.read()
                if not ok:
                    break
                if frame in need or not static:
                    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
                    res = mesh.process(rgb)
                    if frame in need:
                        rows[f"{clip}:{frame}"] = row(f"{clip}:{frame}", "clip", res, rgb.shape[1], rgb.shape[0])
                        n_clip += 1
                frame += 1
        cap.release()
        missing = [f for f in need if f"{clip}:{f}" not in rows]
        if missing:
            print(f"  {clip}: frames past the end: {sorted(missing)}", file=sys.stderr)
        print(f"  {clip}: {len(need)} labelled frames", flush=True)
    t_clip = time.process_time() - t0

    # Images.
    faces = os.path.join(a.data, "faces")
    if a.images == "all":
        keys = []
        for ds in IMAGE_SETS:
            for p in sorted(glob.glob(os.path.join(faces, ds, "**", "*"), recursive=True)):
                if p.lower().endswith((".jpg", ".jpeg", ".png")):
                    keys.append(os.path.relpath(p, faces))
    elif a.images == "labelled":
        labels, used = image_labels(a.data, a.labels_dir)
        keys = sorted(labels)
        print(f"  images named in {len(used)} label files: {len(keys)}", flush=True)
    else:
        keys = []
    keys = [k for k in keys if k not in done]
    t0 = time.process_time()
    w0 = time.time()
    with fm.FaceMesh(static_image_mode=True, refine_landmarks=True, max_num_faces=1,
                     min_detection_confidence=0.5) as mesh:
        for i, key in enumerate(keys):
            ds = key.split("/", 1)[0]
            img = prepare(os.path.join(faces, key), ds in TIGHT)
            if img is None:
                print(f"  cannot read {key}", file=sys.stderr)
                continue
            rows[key] = row(key, ds, mesh.process(img), img.shape[1], img.shape[0])
            n_img += 1
            if (i + 1) % 500 == 0:
                print(f"  {i + 1}/{len(keys)} images, {time.time() - w0:.0f} s", flush=True)
    t_img = time.process_time() - t0

    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["key", "set", "found"] + MEASURES, restval="")
        w.writeheader()
        for k in sorted(rows):
            w.writerow(rows[k])
    found = sum(int(r["found"]) for r in rows.values())
    print(f"measured {n_clip} clip frames ({t_clip:.1f} s CPU) and {n_img} images ({t_img:.1f} s CPU); "
          f"{len(rows)} rows, face found in {found}; wrote {a.out}")


# ---------------------------------------------------------------- rules


def rules(m):
    """Predicted codes of one measured item (floats by measure name)."""
    el, er = m["ear_il"] < EAR_CLOSED, m["ear_ir"] < EAR_CLOSED
    corner = (m["corner_il"] + m["corner_ir"]) / 2
    diff = m["corner_il"] - m["corner_ir"]
    if el != er:
        asym = -1 if el else 1
    else:
        asym = -1 if diff > ASYM_CORNERS else (1 if diff < -ASYM_CORNERS else 0)
    brow_h = (m["brow_h_il"] + m["brow_h_ir"]) / 2
    return {
        "ecl": int(el),
        "ecr": int(er),
        "mo": int(m["mar"] > MAR_OPEN),
        "emo": 1 if corner > SMILE else (-1 if corner < CORNERS_DOWN else 0),
        "shp": -1 if m["mouth_width"] < POUTY else (1 if m["mouth_width"] > STRETCHED else 0),
        "fr": int(m["brow_gap"] < BROW_GAP or brow_h < BROW_LOW),
        "asym": asym,
        # The two halves of the frown rule alone, as diagnostics.
        "fr_gap": int(m["brow_gap"] < BROW_GAP),
        "fr_low": int(brow_h < BROW_LOW),
    }


def scores(m):
    """The continuous measure behind each rule, oriented so that larger means
    more of the state's positive side (+1 / 1): for the AUC."""
    return {
        "ecl": -m["ear_il"],
        "ecr": -m["ear_ir"],
        "mo": m["mar"],
        "emo": (m["corner_il"] + m["corner_ir"]) / 2,
        "shp": m["mouth_width"],
        "fr": -min(m["brow_gap"] - BROW_GAP, (m["brow_h_il"] + m["brow_h_ir"]) / 2 - BROW_LOW),
        "asym": -(m["corner_il"] - m["corner_ir"]),
        "fr_gap": -m["brow_gap"],
        "fr_low": -(m["brow_h_il"] + m["brow_h_ir"]) / 2,
    }


def auc(pos, neg):
    """Probability that a positive scores above a negative (ties half)."""
    if not pos or not neg:
        return None
    pos, neg = np.asarray(pos), np.asarray(neg)
    allv = np.concatenate([pos, neg])
    order = allv.argsort(kind="mergesort")
    ranks = np.empty(len(allv))
    ranks[order] = np.arange(1, len(allv) + 1)
    # Average ranks of ties.
    for v in np.unique(allv):
        idx = allv == v
        if idx.sum() > 1:
            ranks[idx] = ranks[idx].mean()
    return (ranks[: len(pos)].sum() - len(pos) * (len(pos) + 1) / 2) / (len(pos) * len(neg))


def best_balanced(t, sc, cls):
    """Balanced accuracy of the measure at the thresholds that suit these very
    labels best (one threshold for two classes, two for three; searched over
    the measure's quantiles): an upper bound for the rule, not a fair
    baseline, since it is tuned on the test labels."""
    present = [c for c in cls if np.any(t == c)]
    if len(present) < 2:
        return None
    cuts = np.unique(np.quantile(sc, np.linspace(0, 1, 81)))
    cuts = np.concatenate([[-np.inf], cuts, [np.inf]])
    best = 0.0
    if len(cls) == 2:
        for c in cuts:
            p = (sc > c).astype(int)
            best = max(best, np.mean([np.mean(p[t == k] == k) for k in present]))
    else:
        for i, lo in enumerate(cuts):
            for hi in cuts[i:]:
                p = np.where(sc > hi, 1, np.where(sc < lo, -1, 0))
                best = max(best, np.mean([np.mean(p[t == k] == k) for k in present]))
    return best


ROWS = [(s, s, NAMES[s]) for s in STATES] + [("fr_gap", "fr", "brow frown: gap rule alone"),
                                              ("fr_low", "fr", "brow frown: lowered rule alone")]


def table(title, items, out):
    """items: list of (key, labels dict, measures dict or None)."""
    faceless = sum(1 for _, _, m in items if m is None)
    out.append(f"\n### {title}\n")
    out.append(f"{len(items)} items, no face found in {faceless} (left out).\n")
    out.append("| state | samples (per class) | accuracy | balanced | rare-class recall | AUC of the measure | "
               "balanced, oracle thresholds | confusion (rows true, cols predicted) |")
    out.append("|---|---|---|---|---|---|---|---|")
    for s, lab_key, name in ROWS:
        cls = CLASSES[lab_key]
        t, p, sc = [], [], []
        for _, lab, m in items:
            v = lab.get(lab_key, "?")
            if m is None or v in ("?", ""):
                continue
            t.append(int(v))
            p.append(rules(m)[s])
            sc.append(scores(m)[s])
        if not t:
            out.append(f"| {name} | 0 | - | - | - | - | - | - |")
            continue
        t, p, sc = np.array(t), np.array(p), np.array(sc)
        present = [c for c in cls if np.any(t == c)]
        recalls = {c: float(np.mean(p[t == c] == c)) for c in present}
        counts = {c: int(np.sum(t == c)) for c in cls}
        rare = [c for c in cls if c != 0]
        rare_txt = ", ".join(f"{c:+d}: {100 * recalls[c]:.0f} % of {counts[c]}" if c in recalls else f"{c:+d}: -"
                             for c in rare)
        aucs = []
        for c in rare:
            a_ = auc(list(sc[t == c] * (1 if c > 0 else -1)), list(sc[t == 0] * (1 if c > 0 else -1)))
            aucs.append(f"{c:+d}: {a_:.2f}" if a_ is not None else f"{c:+d}: -")
        cm = [[int(np.sum((t == i) & (p == j))) for j in cls] for i in cls]
        cnt = " / ".join(f"{counts[c]}" for c in cls)
        ob = best_balanced(t, sc, cls)
        ob_txt = f"{100 * ob:.1f} %" if ob is not None else "-"
        out.append(f"| {name} | {len(t)} ({cnt}) | {100 * np.mean(t == p):.1f} % | "
                   f"{100 * np.mean(list(recalls.values())):.1f} % | {rare_txt} | {', '.join(aucs)} | {ob_txt} | {cm} |")


def cmd_report(a):
    meas = sd.load_mediapipe_measures(a.measures)
    clips = clip_labels(a.data)
    images, used = image_labels(a.data, a.labels_dir)
    yale = heldout_persons(a.data)
    if a.heldout_only:
        images = {k: v for k, v in images.items() if is_heldout(k, yale)}
    unmeasured = [k for k in list(clips) + list(images) if k not in meas]
    clip_items = [(k, v, meas[k]) for k, v in clips.items() if k in meas]
    image_items = [(k, v, meas[k]) for k, v in sorted(images.items()) if k in meas]

    out = ["# MediaPipe face mesh + geometric rules on mien's hand-labelled items\n",
           "Generated by `tools/states/mediapipe_baseline.py report`; the rules and their thresholds are in that "
           "file's docstring (EAR < %.2f, MAR > %.2f, corner height +-%.2f IOD, mouth width %.2f / %.2f IOD, "
           "brow gap < %.2f or brow height < %.2f IOD, corner difference %.2f IOD)." %
           (EAR_CLOSED, MAR_OPEN, SMILE, POUTY, STRETCHED, BROW_GAP, BROW_LOW, ASYM_CORNERS),
           "Balanced = mean recall over the classes present; AUC = how well the rule's continuous measure "
           "separates each rare class from class 0 whatever the threshold (1 perfect, 0.5 chance; for asymmetry "
           "the corner-height difference only, not the wink); oracle = balanced accuracy of the same measure at "
           "the thresholds that suit these test labels best, an upper bound tuned on the test set, not a fair "
           "baseline. Rows true -1/0/1 or 0/1.\n",
           "Image labels from: " + ", ".join(f"`{u}`" for u in used) +
           " (codes two files disagree on count as unclear)." +
           (" Held-out persons only (states_data.test_person; smiles never)." if a.heldout_only else "")]
    if unmeasured:
        out.append(f"\n{len(unmeasured)} labelled items have no row in the measures (run `measure` again, "
                   f"e.g. with --resume): {', '.join(unmeasured[:8])}{' ...' if len(unmeasured) > 8 else ''}")
    table("Clip frames (labels/videos.csv)", clip_items, out)
    table("Hand-labelled images", image_items, out)
    table("Both together", clip_items + image_items, out)
    by_set = {}
    for k, _, m in image_items:
        by_set.setdefault(k.split("/", 1)[0], [0, 0])[m is None] += 1
    out.append("\nImages per set (face found / not): " +
               ", ".join(f"{ds} {v[0]} / {v[1]}" for ds, v in sorted(by_set.items())))
    text = "\n".join(out) + "\n"
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    open(a.out, "w").write(text)
    print(text)

    with open(a.predictions, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["key", "found"] + STATES)
        for k, lab, m in clip_items + image_items:
            if m is None:
                w.writerow([k, 0] + [""] * len(STATES))
            else:
                r = rules(m)
                w.writerow([k, 1] + [r[s] for s in STATES])
    print(f"wrote {a.out} and {a.predictions}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("measure", help="run the face mesh and write the geometric measures")
    m.add_argument("--data", default="../shared/data")
    m.add_argument("--labels-dir", default="tools/states/labels",
                   help="hand-label CSVs naming the images to measure (with --images labelled)")
    m.add_argument("--images", choices=["all", "labelled", "none"], default="all")
    m.add_argument("--clip-mode", choices=["video", "static"], default="video")
    m.add_argument("--resume", action="store_true", help="keep rows already in --out, measure the rest")
    m.add_argument("--out", default="build/mp/measures.csv")
    r = sub.add_parser("report", help="apply the rules and compare with the hand labels")
    r.add_argument("--measures", default="build/mp/measures.csv")
    r.add_argument("--data", default="../shared/data")
    r.add_argument("--labels-dir", default="tools/states/labels")
    r.add_argument("--heldout-only", action="store_true")
    r.add_argument("--out", default="build/mp/report.md")
    r.add_argument("--predictions", default="build/mp/predictions.csv")
    a = ap.parse_args()
    {"measure": cmd_measure, "report": cmd_report}[a.cmd](a)


if __name__ == "__main__":
    main()
