#!/usr/bin/env python3
"""Evaluates the face-state model: the held-out image table (Table III
style, from the training manifest, person-level split) and, on the hand-labelled
talking-head clips, the paper's C1 / C2 / C3 comparison: accuracy on the
labelled frames, state flips per minute, template hit rate, and state
timelines as PNGs (like Figures 9-10). The committed model trains on the
clips' labelled frames, so each clip is run with the model that train.py
--leave-out-clips trained without it (seven different people):

    python3 tools/states/train.py ... --leave-out-clips
    python3 tools/states/evaluate.py --data ../shared/data --build build/states \
        --features-tool build/release/tools/mien-states-features --model config/states/state_model.bin \
        --clip-models build/states/clip_models

Runs mien-states-features video on every clip (landmarks by dlib, states by
the core's StateRecogniser in the three modes)."""
import argparse
import csv
import json
import os
import subprocess
import sys

import numpy as np
from PIL import Image, ImageDraw

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import states_data as sd  # noqa: E402
from mediapipe_baseline import auc as mb_auc, scores as mb_scores  # noqa: E402

STATES = ["fr", "el", "er", "emo", "shp", "clo", "asym"]
NAMES = {"fr": "brow frown", "el": "eye closed L", "er": "eye closed R", "emo": "mouth emotion",
         "shp": "mouth shape", "clo": "mouth closed", "asym": "asymmetry"}
FPS = 30.0


def label_value(row, s):
    """Hand label in the recogniser's terms (None when unclear)."""
    key = {"fr": "fr", "el": "ecr", "er": "ecl", "emo": "emo", "shp": "shp", "clo": "mo", "asym": "asym"}[s]
    v = row[key]
    if v == "?":
        return None
    v = int(v)
    return 1 - v if s == "clo" else v


def read_states(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return rows


def flips(rows, variant):
    n = 0
    for s in STATES:
        prev = None
        for r in rows:
            if r["face"] != "1":
                prev = None
                continue
            v = r[f"{variant}_{s}"]
            if prev is not None and v != prev:
                n += 1
            prev = v
    return n


def timeline(path, clip, rows, labels):
    n = len(rows)
    sx = max(1, 900 // max(n, 1))
    row_h, gap = 8, 6
    h = len(STATES) * (5 * row_h + gap) + 20
    img = Image.new("RGB", (n * sx + 110, h), "white")
    d = ImageDraw.Draw(img)
    colour = {-1: (40, 90, 220), 0: (220, 220, 220), 1: (220, 60, 40)}
    d.text((2, 2), f"{clip}: rows GT, C1, C2, C3, H(it)/M(iss) of C3; blue -1, grey 0, red 1", fill=(0, 0, 0))
    y = 18
    by_frame = {l["frame"]: l for l in labels}
    for s in STATES:
        d.text((2, y + row_h), NAMES[s], fill=(0, 0, 0))
        for k, r in enumerate(rows):
            x = 110 + k * sx
            f = int(r["frame"])
            if f in by_frame:
                v = label_value(by_frame[f], s)
                if v is not None:
                    d.rectangle([x, y, x + max(sx, 3) - 1, y + row_h - 2], fill=colour[v])
            if r["face"] == "1":
                for j, var in enumerate(["c1", "c2", "c3"]):
                    v = int(r[f"{var}_{s}"])
                    d.rectangle([x, y + (j + 1) * row_h, x + sx - 1, y + (j + 2) * row_h - 2], fill=colour[v])
                bit = 1 << STATES.index(s)
                hit = int(r["c3_templates"]) & bit
                d.rectangle([x, y + 4 * row_h, x + sx - 1, y + 5 * row_h - 2],
                            fill=(60, 160, 60) if hit else (250, 200, 60))
        y += 5 * row_h + gap
    img.save(path)


def read_keyed(path):
    with open(path) as f:
        return {r["key"]: r for r in csv.DictReader(f)}


def compare(a, labels, clip_pred):
    """mien (C3) and the MediaPipe rules on the same hand-labelled items:
    the clip frames, and the images of held-out people."""
    base = read_keyed(a.baseline)
    held = read_keyed(a.heldout_predictions or os.path.join(a.build, "heldout_predictions.csv"))
    measures_path = a.baseline_measures or os.path.join(os.path.dirname(a.baseline), "measures.csv")
    measures = sd.load_mediapipe_measures(measures_path) if os.path.exists(measures_path) else {}
    truth = {}
    for l in labels:
        truth[f"{l['clip']}:{l['frame']}"] = {c: l[c] for c in sd.LABEL_COLUMNS}
    for name, codes in sd.hand_labels(a.data).items():
        if name in held:
            truth[name] = codes
    mien = dict(held, **clip_pred)
    cols = [("ecl", "eye closed (image left)", [0, 1]), ("ecr", "eye closed (image right)", [0, 1]),
            ("mo", "mouth open", [0, 1]), ("emo", "mouth emotion", [-1, 0, 1]),
            ("shp", "mouth shape", [-1, 0, 1]), ("fr", "brow frown", [0, 1]),
            ("asym", "asymmetry", [-1, 0, 1])]
    out = ["\n## Side by side: mien (C3) and MediaPipe face mesh with geometric rules\n",
           "Same items, both found the face; hand labels of the clip frames and of held-out people's images. "
           "Balanced accuracy; in brackets the recall of the rare classes (-1 and 1, or 1). AUC: how well "
           "each rare class is told from class 0 whatever the threshold (1 perfect, 0.5 chance), from mien's "
           "probability of the class (C1: the classifiers alone) and from the "
           "measure behind MediaPipe's rule (mediapipe_baseline.scores; for asymmetry the corner heights "
           "only, not the wink).\n",
           "| state | set | items (per class) | mien | MediaPipe rules | AUC mien | AUC MediaPipe |",
           "|---|---|---|---|---|---|---|"]
    for col, title, classes in cols:
        for set_name, is_clip in (("clips", True), ("images", False)):
            t, pm, pb, keys = [], [], [], []
            for key, codes in truth.items():
                if (":" in key) != is_clip:
                    continue
                v = codes.get(col, "?")
                m, b = mien.get(key, {}).get(col, "?"), base.get(key, {})
                if v in ("?", "") or m in ("?", "") or b.get("found") != "1" or b.get(col, "?") in ("?", ""):
                    continue
                t.append(int(v))
                pm.append(int(m))
                pb.append(int(b[col]))
                keys.append(key)
            if not t:
                continue
            t, pm, pb = map(np.array, (t, pm, pb))

            def aucs(score):
                """AUC of each rare class against class 0, or '-' where a
                score is missing for an item."""
                parts = []
                for c in (c for c in classes if c != 0 and np.any(t == c)):
                    s = [score(k, c) for k in keys]
                    if any(v is None for v in s):
                        return "-"
                    s = np.array(s)
                    parts.append(f"{c:+d}: {mb_auc(list(s[t == c]), list(s[t == 0])):.3f}")
                return ", ".join(parts) or "-"

            def mien_score(k, c):
                v = mien.get(k, {}).get(f"{col}_p{c}", "")
                return float(v) if v else None

            def mp_score(k, c):
                m = measures.get(k)
                return None if m is None else mb_scores(m)[col] * (1 if c > 0 else -1)

            def cell(p):
                rec = {c: np.mean(p[t == c] == c) for c in classes if np.any(t == c)}
                rare = " ".join(f"{c:+d}: {100 * rec[c]:.0f} %" for c in classes if c != 0 and c in rec)
                return f"{100 * np.mean(list(rec.values())):.1f} % ({rare})"
            counts = [int(np.sum(t == c)) for c in classes]
            out.append(f"| {title} | {set_name} | {len(t)} {counts} | {cell(pm)} | {cell(pb)} | "
                       f"{aucs(mien_score)} | {aucs(mp_score) if measures else '-'} |")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--build", default="build/states")
    ap.add_argument("--features-tool", default="build/release/tools/mien-states-features")
    ap.add_argument("--model", default="config/states/state_model.bin")
    ap.add_argument("--manifest", default=None)
    ap.add_argument("--prior", default="filtered", choices=["filtered", "observed"],
                    help="how C2 and C3 use the transition prior (mien-states-features video --prior)")
    ap.add_argument("--clip-models", help="train.py --leave-out-clips's BUILD/clip_models: each clip is run "
                    "with the model trained without its frames (needed when --model trained on the clips)")
    ap.add_argument("--reuse", action="store_true", help="use existing video runs in BUILD/videos")
    ap.add_argument("--baseline", help="per-item predictions of tools/states/mediapipe_baseline.py "
                    "(report --predictions), compared item by item")
    ap.add_argument("--baseline-measures", help="mediapipe_baseline.py's measures (for the AUC; default: "
                    "measures.csv beside --baseline)")
    ap.add_argument("--heldout-predictions", help="train.py's BUILD/heldout_predictions.csv "
                    "(default: in --build)")
    a = ap.parse_args()
    out = []
    manifest = a.manifest or os.path.join(os.path.dirname(a.model), "manifest.json")
    if os.path.exists(manifest):
        m = json.load(open(manifest))
        if m.get("clip_frames", "none") != "none" and not a.clip_models:
            sys.exit(f"evaluate.py: {a.model} was trained on the clips' labelled frames ({manifest}); "
                     "give --clip-models (train.py --leave-out-clips) so that no clip is scored by a model "
                     "that saw it")
        out.append("## Held-out images (person-level split; labels: datasets, hand labels, teacher)\n")
        out.append("| classifier | samples (per class) | accuracy | balanced | confusion (rows true) |")
        out.append("|---|---|---|---|---|")
        for name, c in m["classifiers"].items():
            t = c["held_out"]
            out.append(f"| {name} | {t['samples']} {t['per_class']} | {100 * t['accuracy']:.2f} % | "
                       f"{100 * t['balanced_accuracy']:.2f} % | {t['confusion']} |")
        out.append("\n## Held-out images, hand labels only (person-level split; checked by eye)\n")
        out.append("| classifier | samples (per class) | accuracy | balanced | confusion (rows true) |")
        out.append("|---|---|---|---|---|")
        for name, c in m["classifiers"].items():
            t = c.get("held_out_hand")
            if t and t["samples"]:
                out.append(f"| {name} | {t['samples']} {t['per_class']} | {100 * t['accuracy']:.2f} % | "
                           f"{100 * t['balanced_accuracy']:.2f} % | {t['confusion']} |")
    labels = sd.video_labels(a.data)
    clips = sorted({l["clip"] for l in labels})
    per = {v: {s: [[], []] for s in STATES} for v in ("c1", "c2", "c3")}
    total_flips = {"c1": 0, "c2": 0, "c3": 0}
    frames_total, hits, misses = 0, 0, 0
    clip_pred = {}
    out.append("\n## Talking-head clips (hand labels: the shared data's every 7th frame and the project's 3 "
               "frames after each, tools/states/labels/clips/frames.csv; " +
               ("each clip run by a model trained without it)\n" if a.clip_models else
                "people not in the training data)\n"))
    out.append(f"C2 and C3 read the transition prior as '{a.prior}' (states::StatePrior: 'observed' is eq. 4 as "
               "written, 'filtered' the forward algorithm); C3's templates are re-checked by the classifiers "
               "(StateOptions::templateCheckFrames)." +
               (" Each clip is run with a model trained without its frames (train.py --leave-out-clips)."
                if a.clip_models else "") + "\n")
    out.append("| clip | frames | face | flips/min C1 | C2 | C3 | template hit rate |")
    out.append("|---|---|---|---|---|---|---|")
    for clip in clips:
        stem = clip.rsplit(".", 1)[0]
        d = os.path.join(a.build, "videos", stem)
        os.makedirs(d, exist_ok=True)
        if not (a.reuse and os.path.exists(os.path.join(d, "states.csv"))):
            print(f"  {clip} ...", flush=True)
            model = os.path.join(a.clip_models, stem, "state_model.bin") if a.clip_models else a.model
            if not os.path.exists(model):
                sys.exit(f"evaluate.py: no model {model} (train.py --leave-out-clips)")
            r = subprocess.run([a.features_tool, "video", os.path.join(a.data, "videos", clip), d,
                                "--model", model, "--prior", a.prior], check=True, capture_output=True,
                               text=True)
            open(os.path.join(d, "stats.txt"), "w").write(r.stdout)
        rows = read_states(os.path.join(d, "states.csv"))
        stats = dict(kv.split("=") for kv in open(os.path.join(d, "stats.txt")).read().split())
        h, mi = int(stats["template_hits"]), int(stats["template_misses"])
        hits += h
        misses += mi
        frames_total += len(rows)
        mins = len(rows) / FPS / 60
        fl = {v: flips(rows, v) for v in ("c1", "c2", "c3")}
        for v in fl:
            total_flips[v] += fl[v]
        faces = sum(r["face"] == "1" for r in rows)
        out.append(f"| {stem} | {len(rows)} | {faces} | {fl['c1'] / mins:.0f} | {fl['c2'] / mins:.0f} | "
                   f"{fl['c3'] / mins:.0f} | {h / max(h + mi, 1):.2f} |")
        mine = [l for l in labels if l["clip"] == clip]
        timeline(os.path.join(a.build, f"timeline_{stem}.png"), stem, rows, mine)
        by_frame = {int(r["frame"]): r for r in rows}
        for l in mine:
            r = by_frame.get(l["frame"])
            if r is not None and r["face"] == "1":
                # C3's states, and C1's probabilities of the rare classes
                # (for the AUC), in image terms.
                pr = {f"{c}_p{k}": f"{int(r[f'c1_p_{v}']) / 16384:.4f}" for c, k, v in (
                    ("ecl", 1, "er"), ("ecr", 1, "el"), ("mo", 1, "open"), ("fr", 1, "fr"),
                    ("emo", -1, "emo-1"), ("emo", 1, "emo1"), ("shp", -1, "shp-1"), ("shp", 1, "shp1"),
                    ("asym", -1, "asym-1"), ("asym", 1, "asym1"))}
                clip_pred[f"{clip}:{l['frame']}"] = dict(pr, **{
                    "ecl": r["c3_er"], "ecr": r["c3_el"], "mo": str(1 - int(r["c3_clo"])),
                    "emo": r["c3_emo"], "shp": r["c3_shp"], "fr": r["c3_fr"], "asym": r["c3_asym"]})
        for l in mine:
            r = by_frame.get(l["frame"])
            if r is None or r["face"] != "1":
                continue
            for s in STATES:
                t = label_value(l, s)
                if t is None:
                    continue
                for v in ("c1", "c2", "c3"):
                    per[v][s][0].append(t)
                    per[v][s][1].append(int(r[f"{v}_{s}"]))
    mins = frames_total / FPS / 60
    out.append(f"| all | {frames_total} | | {total_flips['c1'] / mins:.0f} | {total_flips['c2'] / mins:.0f} | "
               f"{total_flips['c3'] / mins:.0f} | {hits / max(hits + misses, 1):.2f} |")
    out.append("\n## Labelled clip frames: accuracy / balanced accuracy (C1 | C2 | C3)\n")
    out.append("| state | frames (per class) | C1 | C2 | C3 | confusion C1 (rows true -1/0/1 or 0/1) |")
    out.append("|---|---|---|---|---|---|")
    for s in STATES:
        cells = []
        for v in ("c1", "c2", "c3"):
            t, p = np.array(per[v][s][0]), np.array(per[v][s][1])
            if len(t) == 0:
                cells.append("-")
                continue
            recalls = [np.mean(p[t == c] == c) for c in np.unique(t)]
            cells.append(f"{100 * np.mean(t == p):.1f} / {100 * np.mean(recalls):.1f}")
        t, p = np.array(per["c1"][s][0]), np.array(per["c1"][s][1])
        classes = [-1, 0, 1] if s in ("emo", "shp", "asym") else [0, 1]
        cm = [[int(np.sum((t == i) & (p == j))) for j in classes] for i in classes]
        counts = [int(np.sum(t == c)) for c in classes]
        out.append(f"| {NAMES[s]} | {len(t)} {counts} | {cells[0]} | {cells[1]} | {cells[2]} | {cm} |")
    if a.baseline:
        out += compare(a, labels, clip_pred)
    text = "\n".join(out) + "\n"
    open(os.path.join(a.build, "report.md"), "w").write(text)
    print(text)


if __name__ == "__main__":
    main()
