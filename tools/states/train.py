#!/usr/bin/env python3
"""Trains the face-state model (config/states/state_model.bin) from ../shared/data.

One command reproduces the committed model:

    python3 tools/states/train.py --data ../shared/data --build build/states \
        --features-tool build/release/tools/mien-states-features --out config/states

Steps (each shows progress): list the images; landmarks + features with
mien-states-features (the run time's own patch and LBP code, with mirror,
shift/scale/rotation and brightness augmentation); labels from the datasets'
own labels, the hand labels and a geometric teacher on the clear cases, and
the hand-labelled frames of the talking-head clips; linear SVMs one-vs-all
(scikit-learn's LinearSVC, i.e. liblinear); the calibration of eq. 1-2
fitted by gradient descent; quantisation; the model file and a manifest
with counts and held-out accuracy (person-level split). With
--leave-out-clips, also one model per clip trained without it, for
evaluate.py's clip figures."""
import argparse
import json
import os
import struct
import subprocess
import sys
import time
import zlib

import numpy as np
from sklearn.svm import LinearSVC

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import person  # noqa: E402
import states_data as sd  # noqa: E402
import warp_faces  # noqa: E402

G = {n: i for i, n in enumerate(sd.GEO)}
# Feature scaling for the solver (folded back into the integer weights):
# LBP counts / 8, geometric Q7_8 raw / 64 (i.e. interocular units * 4).
HIST_SCALE, GEO_SCALE = 1 / 8, 1 / 64
CLASSIFIERS = [  # id, name, region, classes (state values)
    (0, "brow_frown", "brows", [0, 1]),
    (1, "eye_closed", "eye_right", [0, 1]),
    (2, "mouth_emotion", "mouth", [-1, 0, 1]),
    (3, "mouth_shape", "mouth", [-1, 0, 1]),
    (4, "mouth_closed", "mouth", [0, 1]),
    (5, "asymmetry", "face", [-1, 0, 1]),
]
# The SVM's C where person-level cross-validation on the training people's
# hand labels (cross_validate.py) chose another than --C: eye closed 0.719
# balanced at C 0.02, 0.777 at 0.08, 0.800 at 0.3, 0.802 at 1.
SVM_C = {"eye_closed": 0.3}
# Weight of a synthetic smirk record against a real one in the asymmetry
# classifier, chosen the same way (4 person-level folds of the training
# people, their 471 hand labels, 15 asymmetric): balanced accuracy 0.375
# without smirks, 0.567 at weight 0.1, 0.675 at 0.3, 0.542 at 1.
SMIRK_WEIGHT = 0.3
# The hand-labelled frames of the talking-head clips (../shared/data/labels/
# videos.csv, which its README offers for training) are video-like faces that
# the image sets lack: talking mouths with teeth, web-camera light. A labelled
# frame's state is given to the frames within CLIP_SPREAD of it (1 for the
# eyes: a blink lasts 3-5 frames), and each such record weighs CLIP_WEIGHT
# image records. Both were fixed before any clip figure was measured; the
# clip figures then come from models trained without the clip
# (--leave-out-clips, evaluate.py --clip-models).
CLIP_SPREAD = {"eye_closed": 1}
CLIP_SPREAD_DEFAULT = 2
CLIP_WEIGHT = 3.0
# Person-level folds of the out-of-fold scores that the calibration is fitted
# to (--calibration cv).
CALIBRATION_FOLDS = 4
REGION_ID = {"face": 0, "brows": 1, "eye_right": 2, "eye_left": 3, "mouth": 4}
MODEL_VERSION = 2  # states::kStateModelVersion
# Region layout: must equal states::defaultRegions() (the extractor used it).
REGIONS = [  # region, anchor, size, grid, centreA, centreB, side, mirrored
    (0, 0, 44, 6, 0.0, 0.5, 2.3, 0), (1, 0, 30, 5, 0.0, -0.4, 1.2, 0),
    (2, 0, 30, 5, -0.5, 0.0, 0.8, 0), (3, 0, 30, 5, 0.5, 0.0, 0.8, 1),
    (4, 1, 30, 5, 0.0, 0.45, 1.3, 0)]


def log(msg):
    print(msg, flush=True)


# ---- labels -----------------------------------------------------------------

# Eye teacher from MediaPipe's face mesh where it found the face (--mp-
# measures; its eyelids are far better than dlib's six eye points): closed
# below this eye aspect ratio, open above the second. Chosen by person-level
# CV on the training people's hand labels (cross_validate.py --mp-measures):
# balanced 0.873 with dlib's EAR alone; with the mesh's, 0.916 / 0.915 /
# 0.904 / 0.880 at closed < 0.08 / 0.10 / 0.12 / 0.15 (open > 0.22; > 0.20
# 0.903, > 0.25 0.889), a smiling face's low EAR counted as closed (dropping
# those, as the dlib teacher must, 0.902 at 0.12). Not in the committed
# model: on the held-out census it raised eye closure from 79.6 to 87.3 %
# balanced, but on the clips it closed one person's left eye (d20) in every
# frame; see docs/state-model.md.
MP_EAR_CLOSED, MP_EAR_OPEN = 0.10, 0.22


def teacher_labels(rows, rec, hand, mp_eyes=None):
    """Per record and classifier: state value or None (not used). The teacher
    takes only the clear cases; thresholds in interocular units. mp_eyes
    (states_data.mediapipe_eyes) replaces dlib's eye aspect ratio where the
    mesh found the face."""
    n = len(rec)
    items = np.asarray(rec["item"])
    geo = np.asarray(rec["geo"], dtype=np.float64) / 256
    geo_m = np.asarray(rec["geo_m"], dtype=np.float64) / 256
    mirrored = np.asarray(rec["mirrored"]).astype(bool)
    ds = np.array([rows[i][2] for i in items])
    src = np.array([rows[i][4] for i in items])
    nan = np.full(n, np.nan)
    L = {}

    # Eyes, one sample per eye: the left eye's measures are the mirrored ones.
    def eye(e):
        lab = nan.copy()
        lab[e > 0.25] = 0
        lab[e < 0.14] = 1
        return lab
    L["eye_right"] = eye(geo[:, G["ear_r"]])
    L["eye_left"] = eye(geo_m[:, G["ear_r"]])
    # A smile narrows the eyes: most low aspect ratios of smiling faces were
    # squints when checked by eye, so those are left out of "closed".
    smiling = np.isin(src, ["smile", "happiness", "happy"])
    for k in ("eye_right", "eye_left"):
        L[k][smiling & (L[k] == 1)] = np.nan
    if mp_eyes:
        # Record eye_right is the person's right eye = the image's left one,
        # swapped on mirrored records.
        for r, i in enumerate(items):
            m = mp_eyes.get(sd.rel_name(rows[i][0]))
            if m is None:
                continue
            for k, e in (("eye_right", m[1] if mirrored[r] else m[0]), ("eye_left", m[0] if mirrored[r] else m[1])):
                L[k][r] = 0 if e > MP_EAR_OPEN else 1 if e < MP_EAR_CLOSED else np.nan
    for k in ("eye_right", "eye_left"):
        L[k][(ds == "yale") & (src == "sleepy")] = 1
        L[k][(ds == "yale") & (src == "wink")] = np.nan  # which eye is not said

    gap = geo[:, G["lip_gap"]]
    clo = nan.copy()
    clo[gap > 0.07] = 0
    clo[gap < 0.025] = 1
    clo[(ds == "yale") & (src == "surprised")] = 0
    L["mouth_closed"] = clo

    drop = geo[:, G["corner_drop"]]
    emo = nan.copy()
    happy = ((ds == "smiles") & (src == "smile")) | ((ds == "expressions") & (src == "happiness")) | \
        ((ds == "yale") & (src == "happy"))
    neutral = ((ds == "expressions") & (src == "neutral")) | ((ds == "smiles") & (src == "nosmile")) | \
        ((ds == "yale") & np.isin(src, ["normal", "noglasses", "glasses", "centerlight"]))
    emo[neutral & (drop < 0.02)] = 0
    # Open mouths that are not smiles (talking looks like this), so that an
    # open mouth alone does not mean "happy".
    emo[(ds == "expressions") & np.isin(src, ["surprise", "fear"]) & (drop < 0.02)] = 0
    emo[(ds == "yale") & (src == "surprised")] = 0
    emo[happy] = 1
    unhappy = (ds == "expressions") & np.isin(src, ["sadness", "anger", "disgust"]) & (drop > 0.01) & \
        (gap < 0.1)
    emo[unhappy] = -1
    L["mouth_emotion"] = emo

    width = geo[:, G["mouth_width"]]
    shp = nan.copy()
    shp[(width > 0.8) & (width < 0.93)] = 0
    shp[(width < 0.72) & (gap < 0.08)] = -1
    shp[width > 1.05] = 1
    L["mouth_shape"] = shp

    bgap = geo[:, G["brow_gap"]]
    fr = nan.copy()
    calm = neutral | happy
    fr[calm & (bgap > 0.34)] = 0
    fr[(ds == "expressions") & (src == "anger") & (bgap < 0.30)] = 1
    L["brow_frown"] = fr

    tilt = geo[:, G["corner_tilt"]]
    ediff = geo[:, G["ear_diff"]]
    asym = nan.copy()
    asym[(np.abs(tilt) < 0.015) & (np.abs(ediff) < 0.03)] = 0
    # A turned head tilts the mouth line in the image without any asymmetry:
    # only faces looking ahead (mouth centred under the nose) count.
    ahead = np.abs(geo[:, G["mouth_offset"]]) < 0.05
    asym[ahead & (tilt > 0.06)] = 1   # person's left corner higher: left askew
    asym[ahead & (tilt < -0.06)] = -1
    L["asymmetry"] = asym

    # Hand labels (tools/states/labels/, ../shared/data/labels/) win over the
    # teacher. Codes are in the image's terms: ecl is the image's left eye =
    # the person's right; mirrored records swap the eyes and negate the
    # asymmetry. A '?' (unclear by eye) and an image nobody looked at keep the
    # teacher's label, even for the classes where the teacher was mostly
    # wrong when checked (docs/state-model.md): trained both ways, dropping
    # them scored no better on held-out hand labels and left the asymmetry
    # classifier never firing (too few clean positives to learn from).
    rel = [sd.rel_name(rows[i][0]) for i in items]
    looked = {k: np.zeros(n, dtype=bool) for k in L}
    for r, f in enumerate(rel):
        h = hand.get(f)
        if h is None:
            continue
        m = mirrored[r]

        def put(key, col, fn=lambda v: v):
            if h.get(col, "?") == "?":
                return
            looked[key][r] = True
            L[key][r] = fn(int(h[col]))
        put("mouth_emotion", "emo")
        put("brow_frown", "fr")
        put("mouth_closed", "mo", lambda v: 1 - v)
        put("mouth_shape", "shp")
        put("eye_right", "ecr" if m else "ecl")
        put("eye_left", "ecl" if m else "ecr")
        put("asymmetry", "asym", lambda v: -v if m else v)
    return L, looked


# ---- features ---------------------------------------------------------------

def features(rec, region, geo_field="geo"):
    lo, hi = sd.LBP_OFFSET[region]
    x = np.empty((len(rec), hi - lo + sd.NGEO), dtype=np.float32)
    x[:, :hi - lo] = np.asarray(rec["lbp"][:, lo:hi], dtype=np.float32) * HIST_SCALE
    x[:, hi - lo:] = np.asarray(rec[geo_field], dtype=np.float32) * GEO_SCALE
    return x


def samples(rec, labels, cname, region, mask):
    """(X, y, record index) of one classifier; the eye classifier takes both eyes."""
    if cname == "eye_closed":
        parts = [("eye_right", "geo", labels["eye_right"]), ("eye_left", "geo_m", labels["eye_left"])]
    else:
        parts = [(region, "geo", labels[cname])]
    xs, ys, idx = [], [], []
    for reg, gf, lab in parts:
        ok = mask & ~np.isnan(lab) & ((np.asarray(rec["valid"]) & sd.REGION_BIT[reg]) > 0)
        sel = np.nonzero(ok)[0]
        xs.append(features(rec[sel], reg, gf))
        ys.append(lab[sel].astype(int))
        idx.append(sel)
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(idx)


def cap_per_class(y, cap, rng):
    keep = []
    for c in np.unique(y):
        i = np.nonzero(y == c)[0]
        if len(i) > cap:
            i = rng.choice(i, cap, replace=False)
        keep.append(i)
    return np.sort(np.concatenate(keep))


# ---- calibration (eq. 1-2) --------------------------------------------------

def fit_calibration(scores, positive, bins=40, steps=4000, lr=0.5):
    """P(x) = F_p / (F_p + F_n) from normalised histograms, then the sigmoid
    1 / (1 + exp(-phi x + psi)) fitted to it by gradient descent (squared
    error, bins weighted by their sample count)."""
    lo, hi = np.percentile(scores, [0.5, 99.5])
    edges = np.linspace(lo, hi, bins + 1)
    fp, _ = np.histogram(scores[positive], edges)
    fn, _ = np.histogram(scores[~positive], edges)
    fp = fp / max(fp.sum(), 1)
    fn = fn / max(fn.sum(), 1)
    tot = fp + fn
    ok = tot > 0
    x = 0.5 * (edges[1:] + edges[:-1])[ok]
    p = fp[ok] / tot[ok]
    w = tot[ok] / tot[ok].sum()
    phi, psi = 1.0, 0.0
    for _ in range(steps):
        s = 1 / (1 + np.exp(-phi * x + psi))
        g = 2 * w * (s - p) * s * (1 - s)
        phi -= lr * np.sum(g * x)
        psi -= lr * np.sum(-g)
    return float(phi), float(psi)


def fit_svm(x, pos, C, weight=None):
    """Linear SVM of one class against the rest, the classes weighted equally."""
    if weight is None:
        return LinearSVC(C=C, class_weight="balanced", max_iter=3000, dual=False).fit(x, pos)
    # Balanced as class_weight="balanced" is, but by the sums of the sample
    # weights (equal to it when every weight is 1).
    w = weight.copy()
    w[pos] *= 0.5 * len(pos) / w[pos].sum()
    w[~pos] *= 0.5 * len(pos) / w[~pos].sum()
    return LinearSVC(C=C, max_iter=3000, dual=False).fit(x, pos, sample_weight=w)


def out_of_fold_scores(x, pos, C, weight, group, folds=CALIBRATION_FOLDS):
    """Each sample's SVM score from an SVM trained without its person
    (person-level folds), as Platt advises for fitting the calibration: scores
    of the training samples themselves are more separated than a new face's,
    so a sigmoid fitted to them is too sure and its threshold too far from
    the rare class."""
    fold = np.array([zlib.crc32(p.encode()) // 5 % folds for p in group])
    s = np.empty(len(pos))
    for f in range(folds):
        out = fold == f
        s[out] = fit_svm(x[~out], pos[~out], C, None if weight is None else weight[~out]).decision_function(x[out])
    return s


# ---- quantisation and the model file ---------------------------------------

def quantise(w, b, phi, psi, n_hist):
    scale = np.concatenate([np.full(n_hist, HIST_SCALE), np.full(len(w) - n_hist, GEO_SCALE)])
    w_rt = w * scale  # weights on the integer features
    shift = int(np.floor(np.log2(32767 / max(np.abs(w_rt).max(), 1e-12))))
    shift = max(0, min(shift, 24))
    wq = np.clip(np.round(w_rt * 2 ** shift), -32767, 32767).astype(np.int16)
    bq = int(np.clip(round(b * 2 ** shift), -(2 ** 29) + 1, 2 ** 29 - 1))
    slope = int(round(phi / 2 ** shift * 2 ** 24))
    intercept = int(np.clip(round(-psi * 2 ** 24), -(2 ** 31), 2 ** 31 - 1))
    return dict(bias=bq, shift=shift, slope=slope, intercept=intercept, weights=wq)


def write_model(path, classifiers, section=None):
    """The model file (docs/state-model.md, version 2): the SVMs, then the
    person-relative stage (person.person_section's bytes, or none)."""
    out = bytearray(b"MIENSTAT")
    out += struct.pack("<HHHH", MODEL_VERSION, 5, 6, sd.NGEO)
    for reg, anchor, size, grid, ca, cb, side, mir in REGIONS:
        q = lambda v: int(round(v * 4096))
        out += struct.pack("<BBBBBBhhh", reg, anchor, size, grid, mir, 0, q(ca), q(cb), q(side))
    for cid, name, region, classes in CLASSIFIERS:
        svms = classifiers[name]
        dim = len(svms[0]["weights"])
        out += struct.pack("<BBBBI", cid, REGION_ID[region], len(classes), len(svms), dim)
        for s in svms:
            out += struct.pack("<ibBBBii", s["bias"], s["shift"], 0, 0, 0, s["slope"], s["intercept"])
            out += s["weights"].astype("<i2").tobytes()
    out += section if section is not None else struct.pack("<BBBB", 0, 0, 0, 0)
    out += struct.pack("<I", zlib.crc32(bytes(out)) & 0xFFFFFFFF)
    with open(path, "wb") as f:
        f.write(out)
    return len(out)


# ---- evaluation through the core ---------------------------------------------

def core_scores(tool, feat_path, model_path, out_csv):
    subprocess.run([tool, "score", feat_path, model_path, out_csv], check=True)
    return np.genfromtxt(out_csv, delimiter=",", names=True)


def table(y, pred, classes):
    cm = np.zeros((len(classes), len(classes)), dtype=int)
    for t, p in zip(y, pred):
        cm[classes.index(t), classes.index(p)] += 1
    acc = np.trace(cm) / max(cm.sum(), 1)
    recalls = [cm[i, i] / cm[i].sum() for i in range(len(classes)) if cm[i].sum() > 0]
    return dict(samples=int(cm.sum()), per_class=[int(v) for v in cm.sum(axis=1)],
                accuracy=float(acc), balanced_accuracy=float(np.mean(recalls)) if recalls else 0.0,
                confusion=cm.tolist())


def rare_probability_fields(name, col, left_eye=False):
    """(class in image terms, score column) of each rare class of a label
    column: 1 for the binary ones (for "mo", open: the closed classifier's
    class 0), -1 and 1 for the three-class ones."""
    if name == "eye_closed":
        return [(1, "eye_left_1" if left_eye else "eye_closed_1")]
    if col == "mo":
        return [(1, "mouth_closed_0")]
    if name == "brow_frown":
        return [(1, "brow_frown_1")]
    return [(-1, f"{name}_0"), (1, f"{name}_2")]


def predict_from_scores(sc, name, classes, left_eye=False):
    if left_eye:
        p = np.stack([sc["eye_left_0"], sc["eye_left_1"]], axis=1)
    else:
        p = np.stack([sc[f"{name}_{k}"] for k in range(len(classes))], axis=1)
    return np.array(classes)[np.argmax(p, axis=1)]


def synthetic_smirks(a, tool_key, listing):
    """Face-region features and asymmetry labels of the synthetic smirks
    (warp_faces.py) of training people's faces, made and extracted once per
    extractor, image list, warp code and count."""
    if a.smirks <= 0:
        lo, hi = sd.LBP_OFFSET["face"]
        return np.zeros((0, hi - lo + len(sd.GEO)), dtype=np.float32), np.zeros(0, dtype=int), np.zeros(0, dtype=str)
    import hashlib
    out = os.path.join(a.build, "smirks")
    feat_dir = os.path.join(out, "records")
    key = hashlib.sha1((tool_key + listing + open(warp_faces.__file__).read() +
                        f"{a.smirks} {a.seed} {a.augment}").encode()).hexdigest()
    key_path = os.path.join(out, "key.sha1")
    if not (os.path.exists(key_path) and open(key_path).read() == key):
        log(f"[1/5] synthetic smirks (warp_faces.py): at most {a.smirks} from training people's neutral faces")
        made = warp_faces.make_smirks(a.data, a.build, out, a.smirks, log=log)
        os.makedirs(feat_dir, exist_ok=True)
        subprocess.run([a.features_tool, "images", os.path.join(out, "list.txt"), feat_dir, "--augment",
                        str(a.augment), "--seed", str(a.seed)], check=True)
        open(key_path, "w").write(key)
        log(f"      {len(made)} smirk images")
    srec = sd.load_records(os.path.join(feat_dir, "features.bin"))
    with open(os.path.join(out, "labels.csv")) as f:
        fields = [line.split(",") for line in list(f)[1:]]
    lab = np.array([int(v[2]) for v in fields])
    source = np.array([v[1] for v in fields])  # the warped face's person, for the folds
    y = lab[np.asarray(srec["item"])]
    y = np.where(np.asarray(srec["mirrored"]) > 0, -y, y)
    ok = (np.asarray(srec["valid"]) & sd.REGION_BIT["face"]) > 0
    log(f"      {int(ok.sum())} smirk records (asymmetry -1: {int(np.sum(y[ok] == -1))}, 1: {int(np.sum(y[ok] == 1))})")
    return features(srec[ok], "face"), y[ok].astype(int), source[np.asarray(srec["item"])][ok]


# What the features depend on: the sources of the patch, LBP and measure
# code and of the landmarks (the reference stages for the images, the
# device chain for the clips). A change there invalidates the cached
# features; other changes (the classifiers, the neutral model) do not need
# the 10 minutes of extraction again.
ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
IMAGE_FEATURE_SOURCES = ["firmware/core/states/patches.cpp", "firmware/core/states/patches.h",
                         "firmware/core/states/lbp.cpp", "firmware/core/states/lbp.h",
                         "firmware/core/states/geometry.cpp", "firmware/core/states/geometry.h",
                         "firmware/core/fixed", "firmware/core/image", "firmware/app/reference",
                         "tools/states/states_features.cpp"]
CLIP_FEATURE_SOURCES = IMAGE_FEATURE_SOURCES + ["firmware/core/track", "firmware/core/fit", "firmware/app",
                                                "drivers/camera", "config/candide3_landmarks.txt",
                                                "config/candide3_aus.txt"]


def source_key(paths):
    """sha1 of the named files (folders: every file below them, sorted)."""
    import hashlib
    h = hashlib.sha1()
    for p in paths:
        full = os.path.join(ROOT, p)
        files = [full] if os.path.isfile(full) else sorted(
            os.path.join(d, f) for d, _, fs in os.walk(full) for f in fs)
        for f in files:
            h.update(os.path.relpath(f, ROOT).encode())
            h.update(open(f, "rb").read())
    return h.hexdigest()


def file_key(paths):
    """sha1 of the files' bytes (absent files count as empty)."""
    import hashlib
    h = hashlib.sha1()
    for p in paths:
        h.update(p.encode())
        if os.path.exists(p):
            with open(p, "rb") as f:
                for chunk in iter(lambda: f.read(1 << 22), b""):
                    h.update(chunk)
    return h.hexdigest()


def run_clip(a, clip, out_dir, model=None):
    """mien-states-features video of one clip (videos/CLIP) into out_dir:
    the device chain's landmarks and features, and with a model its states
    and person.csv."""
    os.makedirs(out_dir, exist_ok=True)
    cmd = [a.features_tool, "video", os.path.join(a.data, "videos", clip), out_dir]
    if model:
        cmd += ["--model", model]
    subprocess.run(cmd, check=True, capture_output=True)


def load_clip_records(d):
    path = os.path.join(d, "features.bin")
    if os.path.getsize(path) == 0:  # no face in the whole clip
        return np.zeros(0, dtype=sd.RECORD)
    return sd.load_records(path)


def clip_frames(a, tool_key, labels):
    """Feature records of every frame of the hand-labelled clips: stem ->
    (records, frame -> record index; frames without a face have none),
    extracted once per extractor with mien-states-features video, whose
    landmarks are the device chain's."""
    out = {}
    for clip in sorted({l["clip"] for l in labels}):
        stem = sd.clip_stem(clip)
        d = os.path.join(a.build, "clips", stem)
        key_path = os.path.join(d, "extractor.sha1")
        if not (os.path.exists(key_path) and open(key_path).read() == tool_key):
            log(f"      features of {clip}")
            run_clip(a, clip, d)
            open(key_path, "w").write(tool_key)
        rec = load_clip_records(d)
        out[stem] = (rec, {int(f): i for i, f in enumerate(np.asarray(rec["item"]))})
    return out


def clip_samples(clips, labels, name, leave_out):
    """(X, y, weight, clip) of one classifier from the labelled clip frames
    (labels: states_data.video_labels) and their neighbours (CLIP_SPREAD),
    leaving out the clips named."""
    xs, ys, cs = [], [], []
    for stem, frame, reg, gf, v in sd.clip_training_labels(labels, name, CLIP_SPREAD.get(name, CLIP_SPREAD_DEFAULT),
                                                            leave_out):
        rec, at = clips.get(stem, (None, {}))
        i = at.get(frame)
        if i is not None and rec["valid"][i] & sd.REGION_BIT[reg]:
            xs.append(features(rec[i:i + 1], reg, gf))
            ys.append(v)
            cs.append(stem)
    if not xs:
        return np.zeros((0, 0), np.float32), np.zeros(0, int), np.zeros(0), np.zeros(0, str)
    return np.concatenate(xs), np.array(ys), np.full(len(ys), CLIP_WEIGHT), np.array(cs)


def train_classifiers(a, rec, labels, persons, train, smirks, clips, clip_labels, leave_out, quiet=False):
    """The SVMs of every classifier, trained on the records in the mask
    train, the synthetic smirks (asymmetry only) and the labelled frames of
    the clips not left out (clip_frames, video_labels); their calibration;
    quantised. Returns the models and the training counts per class."""
    say = (lambda m: None) if quiet else log
    rng = np.random.default_rng(a.seed)
    smirk_x, smirk_y, smirk_person = smirks
    models, counts = {}, {}
    for cid, name, region, classes in CLASSIFIERS:
        t1 = time.time()
        x, y, idx = samples(rec, labels, name, region, train)
        weight = None
        group = persons[idx]
        if name == "asymmetry" and len(smirk_y):
            weight = np.concatenate([np.ones(len(y)), np.full(len(smirk_y), SMIRK_WEIGHT)])
            x, y = np.concatenate([x, smirk_x]), np.concatenate([y, smirk_y])
            group = np.concatenate([group, smirk_person])
        keep = cap_per_class(y, a.cap, rng)
        x, y, group = x[keep], y[keep], group[keep]
        weight = None if weight is None else weight[keep]
        cx, cy, cw, cg = clip_samples(clips, clip_labels, name, leave_out)
        if len(cy):
            weight = np.concatenate([np.ones(len(y)) if weight is None else weight, cw])
            x, y, group = np.concatenate([x, cx]), np.concatenate([y, cy]), np.concatenate([group, cg])
        say(f"[3/5] {name}: {len(y)} training samples ({len(cy)} clip frames) " +
            ", ".join(f"{c}: {int((y == c).sum())}" for c in classes))
        svms = []
        binary = len(classes) == 2
        C = SVM_C.get(name, a.C)
        for c in ([1] if binary else classes):
            pos = y == c
            clf = fit_svm(x, pos, C, weight)
            s = clf.decision_function(x)
            if a.calibration == "cv":
                phi, psi = fit_calibration(out_of_fold_scores(x, pos, C, weight, group), pos)
            else:
                phi, psi = fit_calibration(s, pos)
            svms.append(quantise(clf.coef_[0], clf.intercept_[0], phi, psi, x.shape[1] - sd.NGEO))
            say(f"      svm {c}: train acc {np.mean((s > 0) == pos):.3f}, phi {phi:.3f} psi {psi:.3f}, "
                f"{time.time() - t1:.0f} s")
        models[name] = svms
        counts[name] = {str(c): int((y == c).sum()) for c in classes}
    return models, counts


class SvmSets:
    """The SVMs trained without the labelled clips of some people (a set of
    person folds), each computed once and kept in BUILD/svms/ while the
    extractor, the labels and this file stay the same."""

    def __init__(self, a, rec, labels, persons, train, smirks, clips, clip_labels, tool_key):
        import hashlib
        import pickle
        self.args = (a, rec, labels, persons, train, smirks, clips, clip_labels)
        self.a = a
        self.pickle = pickle
        lab = "".join(open(p).read() for p in sorted(
            [os.path.join(sd.LABELS_DIR, f) for f in os.listdir(sd.LABELS_DIR) if f.endswith(".csv")] +
            [sd.CLIP_LABELS, sd.MORE_CLIP_LABELS]) if os.path.exists(p))
        # What the SVMs depend on: the features, the labels, the training
        # code and its settings (not the rest of this file).
        import inspect
        code = "".join(inspect.getsource(f) for f in (
            teacher_labels, features, samples, cap_per_class, fit_calibration, fit_svm, out_of_fold_scores,
            quantise, clip_samples, train_classifiers))
        settings = repr((HIST_SCALE, GEO_SCALE, CLASSIFIERS, SVM_C, SMIRK_WEIGHT, CLIP_SPREAD, CLIP_SPREAD_DEFAULT,
                         CLIP_WEIGHT, CALIBRATION_FOLDS, a.C, a.cap, a.seed, a.calibration, a.smirks, a.augment,
                         a.mp_measures))
        self.key = hashlib.sha1((tool_key + lab + code + settings + json.dumps(clip_labels, sort_keys=True))
                                .encode()).hexdigest()
        self.clip_stems = sorted(clips)

    def fold_stems(self, folds):
        return tuple(s for s in self.clip_stems if person.fold_of(s) in folds)

    def get(self, folds):
        """(models, counts) without the clips of the people in folds."""
        name = "all" if not folds else "without_" + "_".join(str(f) for f in sorted(folds))
        path = os.path.join(self.a.build, "svms", name + ".pkl")
        if os.path.exists(path):
            key, value = self.pickle.load(open(path, "rb"))
            if key == self.key:
                return value
        a, rec, labels, persons, train, smirks, clips, clip_labels = self.args
        t1 = time.time()
        value = train_classifiers(a, rec, labels, persons, train, smirks, clips, clip_labels,
                                  self.fold_stems(folds), quiet=bool(folds))
        if folds:
            log(f"      SVMs without person folds {sorted(folds)}: {time.time() - t1:.0f} s")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        self.pickle.dump((self.key, value), open(path, "wb"))
        return value


def fold_model(a, trainer, clips, clip_labels, folds, fusion, path):
    """A model file of the SVMs without the people of folds, the neutral
    prior of the other people's clips, and the given fusion."""
    models, _ = trainer.get(folds)
    keep = set(trainer.clip_stems) - set(trainer.fold_stems(folds))
    prior = person.neutral_prior(clips, clip_labels, keep)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    write_model(path, models, person.person_section(prior, fusion))
    return path


def clip_of(clip_labels):
    return {sd.clip_stem(l["clip"]): l["clip"] for l in clip_labels}


def fold_rows(a, trainer, clips, clip_labels, without, stems, tag):
    """person.csv rows of the clips `stems`, run with the SVMs trained
    without the people of the folds `without` (and no fusion)."""
    path = fold_model(a, trainer, clips, clip_labels, without, person.zero_fusion(),
                      os.path.join(a.build, "folds", tag, "state_model.bin"))
    names, out = clip_of(clip_labels), {}
    for stem in stems:
        d = os.path.join(a.build, "folds", tag, "clips", stem)
        run_clip(a, names[stem], d, path)
        out[stem] = person.read_person(os.path.join(d, "person.csv"))
    return out


def person_stage(a, trainer, clips, clip_labels, models):
    """The person section of the shipped model: the fusion trained on every
    labelled clip frame, each clip's texture and neutral estimate coming
    from SVMs trained without its person's fold (as a new person's would)."""
    log("[3/5] person-relative stage: texture and neutral of each clip from SVMs without its person")
    rows = {}
    for k in range(person.FOLDS):
        rows.update(fold_rows(a, trainer, clips, clip_labels, (k,), trainer.fold_stems((k,)), str(k)))
    fusion = person.train_fusion(rows, clip_labels, log)
    prior = person.neutral_prior(clips, clip_labels, set(trainer.clip_stems))
    counts = {}
    for name, classes in person.CLASSIFIERS:
        _, y, _ = person.samples(rows, clip_labels, name)
        counts[name] = {str(c): int(np.sum(y == c)) for c in classes}
    return person.person_section(prior, fusion), counts


def heldout_runs(a, trainer, clips, clip_labels):
    """Every labelled clip run through a model that never saw its person:
    for the person's fold k, SVMs without fold k, and a fusion trained on
    the other folds' frames whose texture came from SVMs without k and
    their own fold (so that no figure of fold k depends on its labels).
    BUILD/heldout/STEM/states.csv for evaluate.py."""
    log("[6/6] held-out runs: each person's clips through a model trained without that person's fold")
    names = clip_of(clip_labels)
    for k in range(person.FOLDS):
        inner = {}
        for j in range(person.FOLDS):
            if j != k:
                inner.update(fold_rows(a, trainer, clips, clip_labels, (k, j), trainer.fold_stems((j,)),
                                       f"{min(k, j)}_{max(k, j)}_for_{j}"))
        fusion = person.train_fusion(inner, clip_labels, lambda m: None)
        path = fold_model(a, trainer, clips, clip_labels, (k,), fusion,
                          os.path.join(a.build, "heldout_models", str(k), "state_model.bin"))
        for stem in trainer.fold_stems((k,)):
            run_clip(a, names[stem], os.path.join(a.build, "heldout", stem), path)
        log(f"      fold {k}: {len(trainer.fold_stems((k,)))} clips")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--build", default="build/states")
    ap.add_argument("--features-tool", default="build/release/tools/mien-states-features")
    ap.add_argument("--out", default="config/states")
    ap.add_argument("--augment", type=int, default=4)
    ap.add_argument("--cap", type=int, default=12000, help="training samples per class at most")
    ap.add_argument("--C", type=float, default=0.02)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--mp-measures", default="",
                    help="MediaPipe measures of every image (mediapipe_baseline.py measure --images all) "
                         "as the eye teacher; the committed model does not use them (docs/state-model.md)")
    ap.add_argument("--smirks", type=int, default=2000,
                    help="synthetic smirks for the asymmetry classifier at most (warp_faces.py; 0: none)")
    ap.add_argument("--calibration", choices=["cv", "train"], default="train",
                    help="fit eq. 1-2 to out-of-fold scores (person-level folds) or to the training scores")
    ap.add_argument("--no-clips", dest="clips", action="store_false",
                    help="train without the hand-labelled clip frames (CLIP_WEIGHT)")
    ap.add_argument("--heldout", action="store_true",
                    help="also run every labelled clip through a model that never saw its person: SVMs and "
                         "fusion trained without the person's fold (nested: the fusion's own texture inputs "
                         "from SVMs without either fold), states in BUILD/heldout/STEM/ for evaluate.py")
    a = ap.parse_args()
    t0 = time.time()

    rows = sd.image_list(a.data)
    img_dir = os.path.join(a.build, "images")
    os.makedirs(img_dir, exist_ok=True)
    feat_path = os.path.join(img_dir, "features.bin")
    list_path = os.path.join(img_dir, "list.txt")
    listing = "".join(p + ("\ttight" if tight else "") + "\n" for p, tight, *_ in rows)
    # The features depend on the images and on the extractor's sources
    # (IMAGE_FEATURE_SOURCES): a change there invalidates the cache.
    import hashlib
    tool_key = source_key(IMAGE_FEATURE_SOURCES)
    key_path = os.path.join(img_dir, "extractor.sha1")
    cached = os.path.exists(feat_path) and os.path.exists(list_path) and os.path.exists(key_path) and \
        open(list_path).read() == listing and open(key_path).read() == tool_key
    if not cached:
        open(list_path, "w").write(listing)
        log(f"[1/5] landmarks and features of {len(rows)} images ({a.augment} records each)")
        subprocess.run([a.features_tool, "images", list_path, img_dir, "--augment", str(a.augment),
                        "--seed", str(a.seed)], check=True)
        open(key_path, "w").write(tool_key)
    else:
        log(f"[1/5] features up to date in {feat_path}")
    rec = sd.load_records(feat_path)
    items = np.asarray(rec["item"])
    persons = np.array([rows[i][3] for i in items])
    dataset = np.array([rows[i][2] for i in items])
    # Person-level split; the smile set has no identities, so it only trains.
    test = np.array([sd.test_person(p) for p in persons]) & (dataset != "smiles")
    log(f"      {len(rec)} records, {len(set(persons[test]))} held-out people, {time.time() - t0:.0f} s")
    smirks = synthetic_smirks(a, tool_key, listing)
    smirk_y = smirks[1]
    clip_labels = sd.video_labels(a.data) if a.clips else []
    clips = clip_frames(a, source_key(CLIP_FEATURE_SOURCES), clip_labels)
    if clips:
        log(f"      labelled clips: {', '.join(clips)} ({sum(len(r) for r, _ in clips.values())} frames with a face, "
            f"{len(clip_labels)} labelled)")

    log("[2/5] labels (dataset labels, hand labels, geometric teacher)")
    hand = sd.hand_labels(a.data)
    mp_eyes = sd.mediapipe_eyes(a.mp_measures)
    if mp_eyes:
        log(f"      eye teacher: MediaPipe's eye aspect ratio on {len(mp_eyes)} images ({a.mp_measures})")
    elif a.mp_measures:
        sys.exit(f"train.py: no MediaPipe measures in {a.mp_measures} (mediapipe_baseline.py measure --images all)")
    labels, looked = teacher_labels(rows, rec, hand, mp_eyes)

    models, manifest = {}, dict(data=a.data, images=len(rows), records=int(len(rec)), augment=a.augment,
                               split="person-level: crc32(person) % 5 == 0 held out; smiles set train only",
                               solver=f"LinearSVC (liblinear) C={a.C} (per classifier: {SVM_C}), class_weight=balanced; "
                               f"synthetic smirks weighted {SMIRK_WEIGHT}",
                               hand_labelled_images=len(hand),
                               eye_teacher=(f"MediaPipe EAR < {MP_EAR_CLOSED} closed, > {MP_EAR_OPEN} open on "
                                            f"{len(mp_eyes)} images, dlib EAR elsewhere") if mp_eyes else "dlib EAR",
                               synthetic_smirk_records=int(len(smirk_y)),
                               clip_frames=(f"hand-labelled frames of {', '.join(clips)} and the frames within "
                                            f"{CLIP_SPREAD_DEFAULT} of them ({CLIP_SPREAD['eye_closed']} for the eyes), weighted "
                                            f"{CLIP_WEIGHT}") if clips else "none",
                               calibration=(f"eq. 1-2 fitted to out-of-fold scores ({CALIBRATION_FOLDS} person-level "
                                            "folds)" if a.calibration == "cv" else
                                            "eq. 1-2 fitted to the training scores"), classifiers={})
    # The SVMs depend on the features themselves: a rebuilt extractor that
    # gives the same bytes keeps them.
    trainer = SvmSets(a, rec, labels, persons, ~test, smirks, clips, clip_labels, file_key(
        [feat_path, os.path.join(a.build, "smirks", "records", "features.bin")] +
        [os.path.join(a.build, "clips", s, "features.bin") for s in sorted(clips)]))
    models, counts = trainer.get(())
    for name, c in counts.items():
        manifest["classifiers"][name] = dict(train_counts=c)

    os.makedirs(a.out, exist_ok=True)
    model_path = os.path.join(a.out, "state_model.bin")
    section = None
    if clips:
        section, fused_counts = person_stage(a, trainer, clips, clip_labels, models)
        manifest["person"] = dict(
            neutral=person.NEUTRAL, gate_probability=person.GATE,
            fused_features={k: dict(texture=v[0], measures=v[1], kinds=list(v[2]), C=v[3])
                            for k, v in person.FEATURES.items()},
            folds=f"{person.FOLDS} person folds (crc32 of the person, states_data.clip_person)",
            fused_training=("each clip's texture and neutral from SVMs trained without its person's fold "
                            "(BUILD/folds/K/), the fused logistic scores on all labelled clip frames"),
            fused_counts=fused_counts)
    size = write_model(model_path, models, section)
    log(f"[4/5] wrote {model_path} ({size} bytes)")

    log("[5/5] held-out evaluation through the core's integer code")
    test_idx = np.nonzero(test & (np.asarray(rec["aug"]) == 0))[0]
    test_feat = os.path.join(a.build, "test_features.bin")
    np.asarray(rec[test_idx]).tofile(test_feat)
    sc = core_scores(a.features_tool, test_feat, model_path, os.path.join(a.build, "test_scores.csv"))
    sub = rec[test_idx]
    sub_labels = {k: v[test_idx] for k, v in labels.items()}
    sub_looked = {k: v[test_idx] for k, v in looked.items()}
    valid = np.asarray(sub["valid"])
    # Per held-out image: mien's state per label column (image terms), for
    # side-by-side comparisons (tools/states/mediapipe_baseline.py).
    names = [sd.rel_name(rows[i][0]) for i in np.asarray(sub["item"])]
    pred_cols = {}
    for cid, name, region, classes in CLASSIFIERS:
        ys, ps, hy, hp = [], [], [], []
        parts = [("eye_right", False), ("eye_left", True)] if name == "eye_closed" else [(region, False)]
        for reg, left in parts:
            key = reg if name == "eye_closed" else name
            lab = sub_labels[key]
            ok = ~np.isnan(lab) & ((valid & sd.REGION_BIT[reg]) > 0)
            pred = predict_from_scores(sc, name, classes, left)
            ys.append(lab[ok].astype(int))
            ps.append(pred[ok])
            hand_ok = ok & sub_looked[key]
            hy.append(lab[hand_ok].astype(int))
            hp.append(pred[hand_ok])
            col = {"eye_right": "ecl", "eye_left": "ecr", "mouth_emotion": "emo", "brow_frown": "fr",
                   "mouth_shape": "shp", "mouth_closed": "mo", "asymmetry": "asym"}[key]
            shown = np.where((valid & sd.REGION_BIT[reg]) > 0, pred, 99)
            pred_cols[col] = ["?" if v == 99 else str(1 - v if col == "mo" else v) for v in shown]
            # The probability of each rare class in image terms, for
            # threshold-free comparisons (evaluate.py's AUC).
            for c, field in rare_probability_fields(name, col, left):
                pred_cols[f"{col}_p{c}"] = [f"{p / 16384:.4f}" if v != 99 else "" for v, p in zip(shown, sc[field])]
        t = table(np.concatenate(ys), np.concatenate(ps), classes)
        th = table(np.concatenate(hy), np.concatenate(hp), classes)
        manifest["classifiers"][name]["held_out"] = t
        manifest["classifiers"][name]["held_out_hand"] = th
        log(f"      {name}: {t['samples']} samples {t['per_class']}, accuracy {t['accuracy']:.4f}, "
            f"balanced {t['balanced_accuracy']:.4f}, confusion {t['confusion']}")
        log(f"        hand-labelled only: {th['samples']} samples {th['per_class']}, accuracy "
            f"{th['accuracy']:.4f}, balanced {th['balanced_accuracy']:.4f}, confusion {th['confusion']}")
    with open(os.path.join(a.build, "heldout_predictions.csv"), "w") as f:
        cols = sd.LABEL_COLUMNS + [c for c in pred_cols if c not in sd.LABEL_COLUMNS]
        f.write("key," + ",".join(cols) + "\n")
        for k, nm in enumerate(names):
            f.write(nm + "," + ",".join(pred_cols[c][k] for c in cols) + "\n")
    manifest["model_bytes"] = size
    manifest["model_crc32"] = f"{zlib.crc32(open(model_path, 'rb').read()) & 0xFFFFFFFF:08x}"
    with open(os.path.join(a.out, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    if a.heldout and clips:
        heldout_runs(a, trainer, clips, clip_labels)
    log(f"done in {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
