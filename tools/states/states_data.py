"""Shared helpers of the face-state tools: the shared data's images and
labels, the feature records of mien-states-features, and the teacher."""
import csv
import os
import zlib

import numpy as np

# The geometric measures in states::Geo order (firmware/core/states/geometry.h).
GEO = ["ear_r", "ear_l", "lip_gap", "lip_height", "mouth_width", "corner_drop", "corner_tilt",
       "brow_gap", "brow_height", "brow_tilt", "ear_diff", "mouth_offset",
       "mouth_width_inner", "corner_lift", "lip_ratio", "corner_to_nose", "lower_lip_drop", "chin_raise",
       "brow_inner_height", "brow_inner_to_eye"]
NGEO = len(GEO)
REGIONS = [("face", 2124), ("brows", 1475), ("eye_right", 1475), ("eye_left", 1475), ("mouth", 1475)]
LBP_OFFSET = {}
_o = 0
for _name, _n in REGIONS:
    LBP_OFFSET[_name] = (_o, _o + _n)
    _o += _n
RECORD = np.dtype([("item", "<u4"), ("aug", "u1"), ("mirrored", "u1"), ("valid", "u1"), ("pad", "u1"),
                   ("geo", "<i2", NGEO), ("geo_m", "<i2", NGEO), ("lbp", "u1", _o)])
REGION_BIT = {name: 1 << i for i, (name, _) in enumerate(REGIONS)}


def load_records(path):
    return np.memmap(path, dtype=RECORD, mode="r")


def load_landmarks(build):
    """item -> (scale, 68x2 landmarks) of mien-states-features' landmarks.csv,
    in the frame the extractor saw (upscaled by scale, then padded by a fifth
    of the scaled width on every side)."""
    out = {}
    with open(os.path.join(build, "images", "landmarks.csv")) as f:
        for line in f:
            v = line.strip().split(",")
            if v[1] != "1":
                continue
            out[int(v[0])] = (float(v[2]), np.array(v[3:], dtype=np.float64).reshape(68, 2))
    return out


def load_mediapipe_measures(path):
    """mediapipe_baseline.py's measures CSV: item key (clip:frame, or the
    path below faces/) -> {measure: float}, or None where the mesh found no
    face."""
    out = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            out[r["key"]] = {k: float(v) for k, v in r.items() if k not in ("key", "set", "found")} \
                if r["found"] == "1" else None
    return out


def mediapipe_eyes(path):
    """Image name (below faces/) -> (EAR of the image-left eye, of the
    image-right eye) for the images where the mesh found a face; {} when
    there is no measures file."""
    if not path or not os.path.exists(path):
        return {}
    return {k: (m["ear_il"], m["ear_ir"]) for k, m in load_mediapipe_measures(path).items()
            if m is not None and ":" not in k}


def image_list(data):
    """Every image the training may use, in mien-states-features' list order:
    (path, tight crop?, dataset, person, source label)."""
    faces = os.path.join(data, "faces")
    rows = []
    with open(os.path.join(faces, "yale", "labels.csv")) as f:
        for r in csv.DictReader(f):
            rows.append((os.path.join(faces, "yale", r["file"]), False, "yale", r["subject"], r["condition"]))
    with open(os.path.join(faces, "expressions", "labels.csv")) as f:
        for r in csv.DictReader(f):
            person = r["file"].rsplit("_", 1)[0]
            rows.append((os.path.join(faces, "expressions", r["file"]), True, "expressions", person, r["emotion"]))
    jaffe = os.path.join(faces, "jaffe", "images")
    if os.path.isdir(jaffe):
        # KA.AN1.39.tiff: person KA, posed anger; every image is hand-labelled
        # (tools/states/labels/jaffe.csv), which is what trains.
        for name in sorted(os.listdir(jaffe)):
            if name.lower().endswith(".tiff"):
                rows.append((os.path.join(jaffe, name), False, "jaffe", "jaffe/" + name.split(".")[0],
                             name.split(".")[1][:2]))
    for sub in ("smile", "nosmile"):
        for name in sorted(os.listdir(os.path.join(faces, "smiles", sub))):
            # No identities in this set: each image is its own "person".
            rows.append((os.path.join(faces, "smiles", sub, name), True, "smiles", "smiles/" + name, sub))
    return rows


LABEL_COLUMNS = ["ecl", "ecr", "mo", "emo", "shp", "fr", "asym"]
LABELS_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "labels")


def _read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(l for l in f if not l.startswith("#")))


def rel_name(path):
    """An image's name in the label files: its path below faces/."""
    return path.rsplit(os.sep + "faces" + os.sep, 1)[1]


def hand_labels(data, labels_dir=LABELS_DIR):
    """Hand labels of the shared images: path relative to faces/ -> dict of
    codes (strings; '?' = unclear). From ../shared/data/labels/expressions.csv
    and the project's own tools/states/labels/*.csv (label_sheets.py). Where
    two files disagree on a code, it becomes '?'.

    Mouth shape of smiles: the shared clip labels (labels/videos.csv) count
    most smiles as stretched (24 of their 32 smiles are shp 1, 3 are 0),
    while the project's label guide said a plain smile is shp 0. The two
    definitions differ there, so a project label "smile, shape normal"
    (emo 1, shp 0) is read as shape unclear ('?'): such images keep the
    teacher's mouth-width label and do not count in the shape figures."""
    out = {}

    def add(name, row):
        d = out.setdefault(name, {})
        for c in LABEL_COLUMNS:
            v = (row.get(c) or "").strip()
            if v == "":
                continue
            d[c] = v if d.get(c, v) == v else "?"
    for r in _read_csv(os.path.join(data, "labels", "expressions.csv")):
        add("expressions/" + r["file"], r)
    if os.path.isdir(labels_dir):
        for name in sorted(os.listdir(labels_dir)):
            if name.endswith(".csv"):
                for r in _read_csv(os.path.join(labels_dir, name)):
                    if (r.get("emo") or "").strip() == "1" and (r.get("shp") or "").strip() == "0":
                        r = dict(r, shp="?")
                    add(r["file"], r)
    return out


CLIP_LABELS = os.path.join(LABELS_DIR, "clips", "frames.csv")
MORE_CLIP_LABELS = os.path.join(LABELS_DIR, "clips", "more.csv")


def video_labels(data, extra=CLIP_LABELS, more_extra=MORE_CLIP_LABELS):
    """Hand labels of clip frames, clip names relative to videos/: the shared
    ones (labels/videos.csv, every 7th frame from frame 2 of videos/*.mp4,
    and labels/more.csv of videos/more/ where it exists) and the project's
    own (extra and more_extra: clip, frame and the same codes; None: none);
    a frame a shared file labels keeps the shared codes."""
    import json
    out = []

    def shared(csv_name, json_name, prefix):
        path = os.path.join(data, "labels", csv_name)
        if not os.path.exists(path):
            return
        frames = json.load(open(os.path.join(data, "labels", json_name)))
        for r in _read_csv(path):
            fr = frames[int(r["id"])]
            out.append(dict(r, clip=prefix + fr["clip"], frame=fr["frame"]))

    def own(path):
        if path and os.path.exists(path):
            seen = {(l["clip"], l["frame"]) for l in out}
            for r in _read_csv(path):
                if (r["clip"], int(r["frame"])) not in seen:
                    out.append(dict(r, frame=int(r["frame"])))
    shared("videos.csv", "frames.json", "")
    shared("more.csv", "more_frames.json", "more/")
    own(extra)
    own(more_extra)
    return out


def clip_stem(clip):
    """A clip's name without folder or extension (more/lp_d5.mp4 -> lp_d5):
    the key of its features under build/states/clips/."""
    return os.path.basename(clip).rsplit(".", 1)[0]


def clip_person(clip):
    """The person a clip shows, for person-level splits of the clips: its
    stem, except where two clips show one person (checked by eye)."""
    stem = clip_stem(clip)
    return SAME_PERSON.get(stem, stem)


SAME_PERSON = {"mead_M003_level_1_happy_024": "mead_M003", "mead_M003_level_1_disgusted_015": "mead_M003",
               "webcam_cap12_edit": "webcam_cap", "webcam_cap13_edit2": "webcam_cap"}


# The clip labels' column for each classifier, with the region and the
# geometry it reads: ecl is the image's left eye, the person's right, whose
# patch is eye_right; the left eye's classifier sees the mirrored measures.
CLIP_COLUMNS = {"brow_frown": [("fr", "brows", "geo")],
                "eye_closed": [("ecl", "eye_right", "geo"), ("ecr", "eye_left", "geo_m")],
                "mouth_emotion": [("emo", "mouth", "geo")], "mouth_shape": [("shp", "mouth", "geo")],
                "mouth_closed": [("mo", "mouth", "geo")], "asymmetry": [("asym", "face", "geo")]}


def clip_training_labels(labels, name, spread, leave_out=()):
    """(clip stem, frame, region, geometry field, state) of one classifier
    from video_labels(): each labelled frame and the frames within spread of
    it, with the classifier's state (mouth_closed is 1 where the label says
    the mouth is not open); unclear codes and the clips in leave_out give
    none."""
    out = []
    for l in labels:
        stem = clip_stem(l["clip"])
        if stem in leave_out:
            continue
        for col, reg, gf in CLIP_COLUMNS[name]:
            v = (l.get(col) or "").strip()
            if v in ("?", ""):
                continue
            v = 1 - int(v) if col == "mo" else int(v)
            out += [(stem, t, reg, gf, v) for t in range(max(0, l["frame"] - spread), l["frame"] + spread + 1)]
    return out


def test_person(person, fraction=5):
    """Person-level split: a stable hash of the person's name."""
    return zlib.crc32(person.encode()) % fraction == 0


def rows_by_frame(path):
    """The rows of a per-frame CSV of mien-states-features (states.csv,
    person.csv), by frame number."""
    with open(path) as f:
        return {int(r["frame"]): r for r in csv.DictReader(f)}


def labelled_heldout(data, build, column, table):
    """(person, label, row) of every labelled clip frame whose `column` label
    is clear, with its row of BUILD/heldout/STEM/TABLE (train.py --heldout's
    runs: person.csv or states.csv) where the run has the frame."""
    out = []
    rows_of = {}
    for l in video_labels(data):
        try:
            y = int(l.get(column, ""))
        except ValueError:
            continue
        stem = clip_stem(l["clip"])
        if stem not in rows_of:
            path = os.path.join(build, "heldout", stem, table)
            rows_of[stem] = rows_by_frame(path) if os.path.exists(path) else {}
        r = rows_of[stem].get(int(l["frame"]))
        if r is not None:
            out.append((clip_person(l["clip"]), y, r))
    return out
