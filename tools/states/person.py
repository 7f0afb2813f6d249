"""The person-relative stage of the face-state model (docs/state-model.md,
"The person-relative stage"): the folds by person, the population's neutral
measures, the fused features exactly as StateRecogniser::processPersonal
builds them (from mien-states-features video's person.csv), the fused
logistic classifiers, their quantisation, and the model file's person
section."""
import csv
import struct
import zlib

import numpy as np

import states_data as sd

FOLDS = 5
# states::NeutralOptions and PersonModel::gateProbability as trained (the
# features depend on them, so they travel in the model file).
NEUTRAL = dict(capacity=96, dense=32, period=4, prior_weight=10)
GATE = 0.5
# Only the labelled frames train the fusion (no neighbours: on the clips, the
# neighbours' copies made shape 68.5 % balanced instead of 73.9 % at C = 1).
SPREAD = {}
SPREAD_DEFAULT = 0
# A class with fewer labelled frames than this (asymmetry's askew faces)
# is too rare for a fused score of its own: its score passes the SVM's
# evidence through unchanged (z = the SVM's z), as C1 reads it.
MIN_CLASS_FRAMES = 20
# The texture slot of each classifier's SVM scores (states::TextureSlot).
FIRST_SLOT = {"brow_frown": "brow", "eye_closed": "eye_own", "mouth_emotion": "emo_down",
              "mouth_shape": "shp_pouty", "mouth_closed": "mouth_closed", "asymmetry": "asym_right"}

SLOTS = ["brow", "eye_own", "eye_other", "emo_down", "emo_neutral", "emo_up", "shp_pouty", "shp_normal",
         "shp_stretched", "mouth_closed", "asym_right", "asym_none", "asym_left"]
NSLOT = len(SLOTS)
NFUSED = NSLOT + 2 * sd.NGEO
G = {n: i for i, n in enumerate(sd.GEO)}
S = {n: i for i, n in enumerate(SLOTS)}
MIRROR_NEGATE = [G["corner_tilt"], G["brow_tilt"], G["ear_diff"], G["mouth_offset"]]
# The neutral model's groups (states::neutralGroup; the eyes' three are
# gated apart at run time, their prior is taken from frames with both open).
GROUP_EYES = ["ear_r", "ear_l", "ear_diff"]
GROUP_BROWS = ["brow_gap", "brow_height", "brow_tilt", "brow_inner_height", "brow_inner_to_eye"]
GROUP_MOUTH = [g for g in sd.GEO if g not in GROUP_EYES + GROUP_BROWS]

MOUTH = ["lip_gap", "lip_height", "mouth_width", "corner_drop", "mouth_width_inner", "corner_lift", "lip_ratio",
         "corner_to_nose", "lower_lip_drop", "chin_raise"]
BROWS = ["brow_gap", "brow_height", "brow_inner_height", "brow_inner_to_eye"]
# What each fused classifier reads: texture slots, and measures as
# themselves ("abs") and relative to the neutral estimate ("rel"); the other
# weights are zero. With the regression's C (standardised features), chosen
# by person-fold cross-validation on the clips' 31 people (docs/state-model.md,
# "Choosing the fused features"): the brows' and the mouth emotion's use
# both, the eyes' and the mouth shape's the relative measures only (a narrow
# or wide face at rest is not a closed eye or a pout), mouth open the
# absolute ones only (a talking person's median mouth is open).
FEATURES = {
    "brow_frown": (["brow"], BROWS, ("abs", "rel"), 0.003),
    "eye_closed": (["eye_own", "eye_other"], ["ear_r", "ear_l", "ear_diff"], ("rel",), 0.01),
    "mouth_emotion": (["emo_down", "emo_neutral", "emo_up", "shp_stretched", "mouth_closed"], MOUTH,
                      ("abs", "rel"), 0.03),
    "mouth_shape": (["shp_pouty", "shp_normal", "shp_stretched", "emo_up"], MOUTH, ("rel",), 0.003),
    "mouth_closed": (["mouth_closed", "emo_up"], MOUTH, ("abs",), 0.1),
    "asymmetry": (["asym_right", "asym_none", "asym_left"], ["corner_tilt", "brow_tilt", "ear_diff", "mouth_offset"],
                  ("abs", "rel"), 0.01),
}
CLASSIFIERS = [("brow_frown", [0, 1]), ("eye_closed", [0, 1]), ("mouth_emotion", [-1, 0, 1]),
               ("mouth_shape", [-1, 0, 1]), ("mouth_closed", [0, 1]), ("asymmetry", [-1, 0, 1])]
# Label column(s) of each classifier (image sides: ecl is the person's right
# eye, read as "own" without mirroring; ecr the left, mirrored).
COLUMNS = {"brow_frown": [("fr", False)], "eye_closed": [("ecl", False), ("ecr", True)],
           "mouth_emotion": [("emo", False)], "mouth_shape": [("shp", False)], "mouth_closed": [("mo", False)],
           "asymmetry": [("asym", False)]}


def fold_of(clip):
    """The person fold of a clip (its person's crc32, so that one person's
    clips share a fold and the split never changes)."""
    return zlib.crc32(sd.clip_person(clip).encode()) % FOLDS


def selected(name):
    slots, geo, kinds, _ = FEATURES[name]
    return [S[s] for s in slots] + ([NSLOT + G[g] for g in geo] if "abs" in kinds else []) + \
        ([NSLOT + sd.NGEO + G[g] for g in geo] if "rel" in kinds else [])


# ---- person.csv and the fused features --------------------------------------

def read_person(path):
    """frame -> (regions mask, gates mask, texture[13], measures[20],
    neutral[20]) of mien-states-features video's person.csv."""
    out = {}
    with open(path) as f:
        r = csv.reader(f)
        next(r)
        for row in r:
            v = np.array(row, dtype=np.int64)
            out[int(v[0])] = (int(v[1]), int(v[2]), v[3:3 + NSLOT], v[3 + NSLOT:3 + NSLOT + sd.NGEO],
                              v[3 + NSLOT + sd.NGEO:3 + NSLOT + 2 * sd.NGEO])
    return out


def mirror_geo(g):
    m = g.copy()
    m[G["ear_r"]], m[G["ear_l"]] = g[G["ear_l"]], g[G["ear_r"]]
    m[MIRROR_NEGATE] = -g[MIRROR_NEGATE]
    return m


def fused(texture, geo, neutral, left=False):
    """The int64 feature vector of one state (states::FusionFeatures): the
    left eye's swaps the eye slots and mirrors measures and neutral."""
    z = texture.copy()
    if left:
        z[S["eye_own"]], z[S["eye_other"]] = texture[S["eye_other"]], texture[S["eye_own"]]
        geo, neutral = mirror_geo(geo), mirror_geo(neutral)
    return np.concatenate([z, geo, geo - neutral])


REGION_OF = {"brow_frown": 1, "eye_closed": 2, "mouth_emotion": 4, "mouth_shape": 4, "mouth_closed": 4,
             "asymmetry": 0}


def samples(rows_by_clip, labels, name, spread=None):
    """(X, y, clip) of one fused classifier from the labelled frames of the
    clips in rows_by_clip (stem -> read_person()), each code given to the
    frames within the spread that have a face and the classifier's patch."""
    sp = SPREAD.get(name, SPREAD_DEFAULT) if spread is None else spread
    xs, ys, cs = [], [], []
    for l in labels:
        stem = sd.clip_stem(l["clip"])
        rows = rows_by_clip.get(stem)
        if rows is None:
            continue
        for col, left in COLUMNS[name]:
            v = (l.get(col) or "").strip()
            if v in ("?", ""):
                continue
            v = 1 - int(v) if col == "mo" else int(v)
            region = (3 if left else 2) if name == "eye_closed" else REGION_OF[name]
            for t in range(l["frame"] - sp, l["frame"] + sp + 1):
                r = rows.get(t)
                if r is None or not (r[0] >> region & 1):
                    continue
                xs.append(fused(r[2], r[3], r[4], left))
                ys.append(v)
                cs.append(stem)
    return np.array(xs, dtype=np.int64).reshape(-1, NFUSED), np.array(ys), np.array(cs)


# ---- the neutral prior -------------------------------------------------------

def neutral_prior(clip_records, labels, stems):
    """The population's neutral measures (Q7_8 raw): per neutral-model group,
    the median over the labelled frames of the clips in stems whose codes
    say that part of the face is at rest."""
    rows = {g: [] for g in ("eyes", "mouth", "brows")}
    for l in labels:
        stem = sd.clip_stem(l["clip"])
        if stem not in stems or stem not in clip_records:
            continue
        rec, at = clip_records[stem]
        i = at.get(l["frame"])
        if i is None:
            continue
        geo = np.asarray(rec["geo"][i], dtype=np.int64)
        if l.get("ecl") == "0" and l.get("ecr") == "0":
            rows["eyes"].append(geo)
        if l.get("emo") == "0" and l.get("shp") == "0":
            rows["mouth"].append(geo)
        if l.get("fr") == "0":
            rows["brows"].append(geo)
    prior = np.zeros(sd.NGEO, dtype=np.int64)
    for group, names in (("eyes", GROUP_EYES), ("mouth", GROUP_MOUTH), ("brows", GROUP_BROWS)):
        if not rows[group]:
            raise SystemExit(f"person.py: no labelled neutral {group} to take the neutral prior from")
        m = np.median(np.array(rows[group]), axis=0)
        for n in names:
            prior[G[n]] = int(np.round(m[G[n]]))
    return prior


# ---- fusion -----------------------------------------------------------------

def fit_score(x, pos, cols, C):
    """One logistic score (class pos against the rest, classes weighted
    equally) on the columns cols, standardised; returned on the integer
    features: (weights over all NFUSED, bias)."""
    from sklearn.linear_model import LogisticRegression
    xs = x[:, cols].astype(np.float64)
    mu, sigma = xs.mean(0), xs.std(0)
    sigma[sigma == 0] = 1
    m = LogisticRegression(C=C, class_weight="balanced", max_iter=5000).fit((xs - mu) / sigma, pos)
    w = np.zeros(NFUSED)
    w[cols] = m.coef_[0] / sigma
    b = float(m.intercept_[0] - np.sum(m.coef_[0] * mu / sigma))
    return w, b


def quantise_score(w, b):
    """Integer weights with one power-of-two scale (the largest that keeps
    every |weight| <= 32767, at most 2^24 so that the calibration slope
    2^(24 - shift) is exact in Q.24); the logistic output is the probability
    itself, so the calibration is z = score / 2^shift."""
    top = max(np.abs(w).max(), 1e-12)
    shift = int(np.clip(np.floor(np.log2(32767 / top)), 0, 24))
    wq = np.clip(np.round(w * 2 ** shift), -32767, 32767).astype(np.int16)
    bq = int(np.clip(round(b * 2 ** shift), -(2 ** 31), 2 ** 31 - 1))
    return dict(bias=bq, shift=shift, slope=1 << (24 - shift), intercept=0, weights=wq)


def train_fusion(rows_by_clip, labels, say=print):
    """The fused classifiers from the labelled frames of the clips given:
    name -> list of quantised scores (one for binary sets, one per class)."""
    out = {}
    for name, classes in CLASSIFIERS:
        x, y, _ = samples(rows_by_clip, labels, name)
        cols = selected(name)
        scores = []
        for k, c in enumerate([1] if len(classes) == 2 else classes):
            pos = y == c
            if min(pos.sum(), (~pos).sum()) < MIN_CLASS_FRAMES:
                scores.append(passthrough(S[FIRST_SLOT[name]] + k))
                say(f"      fused {name} class {c}: {int(pos.sum())} frames, the SVM's evidence as it is")
                continue
            scores.append(quantise_score(*fit_score(x, pos, cols, FEATURES[name][3])))
        say(f"      fused {name}: {len(y)} frames, " + ", ".join(f"{c}: {int(np.sum(y == c))}" for c in classes))
        out[name] = scores
    return out


def passthrough(slot):
    """A fused score that is one texture slot: score = z (Q.12), calibrated
    by 2^-12, so the probability is the SVM's own."""
    w = np.zeros(NFUSED, np.int16)
    w[slot] = 1
    return dict(bias=0, shift=0, slope=1 << 12, intercept=0, weights=w)


def zero_fusion():
    """Fused classifiers that say nothing (for models whose person.csv is
    wanted before the fusion is trained: the gates and texture need only the
    SVMs)."""
    return {name: [dict(bias=0, shift=0, slope=0, intercept=0, weights=np.zeros(NFUSED, np.int16))
                   for _ in ([1] if len(classes) == 2 else classes)] for name, classes in CLASSIFIERS}


def person_section(prior, fusion):
    """The model file's person section (docs/state-model.md)."""
    out = bytearray(struct.pack("<BBBB", 1, 0, 0, 0))
    out += struct.pack("<HHHHhH", NEUTRAL["capacity"], NEUTRAL["dense"], NEUTRAL["period"],
                       NEUTRAL["prior_weight"], int(round(GATE * 16384)), NFUSED)
    out += np.asarray(prior, dtype="<i2").tobytes()
    for cid, (name, classes) in enumerate(CLASSIFIERS):
        scores = fusion[name]
        out += struct.pack("<BBBB", cid, len(classes), len(scores), 0)
        for s in scores:
            out += struct.pack("<ibBBBii", s["bias"], s["shift"], 0, 0, 0, s["slope"], s["intercept"])
            out += np.asarray(s["weights"], dtype="<i2").tobytes()
    return bytes(out)
