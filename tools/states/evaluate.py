#!/usr/bin/env python3
"""Evaluates the face-state model on people it never saw, and writes
config/states/evaluation.md:

    python3 tools/states/train.py --data ../shared/data --build build/states \\
        --features-tool build/release/tools/mien-states-features --out config/states --heldout
    python3 tools/states/evaluate.py --data ../shared/data --build build/states \\
        --baseline-measures build/mp/clip_measures.csv --out config/states/evaluation.md

The clip figures read BUILD/heldout/STEM/states.csv, which train.py
--heldout writes by running every labelled clip through the core
(mien-states-features video: the device chain's landmarks, then C1, C2, C3
and the person-relative stage) with a model trained without the clip's
person: the people are split into person folds (person.fold_of), and the
model that judges a fold has neither its SVMs nor its fusion trained on any
frame of that fold (the fusion's own texture inputs come from SVMs trained
without the fold and the fusion's training fold). A state the stage could
not read (no patch: face too small or out of the frame) counts as the
neutral class, as a consumer that ignores the valid flag would see it, and
such frames are counted.

MediaPipe: tools/states/mediapipe_baseline.py measure (face mesh 0.10.21,
its fixed rules), on the same frames; a frame counts only where both found
the face. The held-out image tables come from the training manifest."""
import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import person  # noqa: E402
import states_data as sd  # noqa: E402

VARIANTS = ["c1", "c2", "c3", "p"]
VARIANT_NAMES = {"c1": "C1", "c2": "C2", "c3": "C3", "p": "personal"}
# Label column -> (states.csv column, StateId bit, classes).
STATES = {"ecl": ("er", 2, [0, 1]), "ecr": ("el", 1, [0, 1]), "mo": ("clo", 5, [0, 1]),
          "emo": ("emo", 3, [-1, 0, 1]), "shp": ("shp", 4, [-1, 0, 1]), "fr": ("fr", 0, [0, 1]),
          "asym": ("asym", 6, [-1, 0, 1])}
TITLES = {"ecl": "eye closed, image left (person's right)", "ecr": "eye closed, image right (person's left)",
          "mo": "mouth open", "emo": "mouth emotion (-1 corners down, 1 smile)",
          "shp": "mouth shape (-1 pouty, 1 stretched)", "fr": "brow frown", "asym": "asymmetry"}
# The mean: eyes, mouth open, emotion, shape, frown.
MEAN_OF = ["ecl", "ecr", "mo", "emo", "shp", "fr"]


def predicted(r, variant, col):
    """A variant's code for a label column, in label terms; None without a
    face; the neutral class where the state was not valid."""
    if r is None or r["face"] != "1":
        return None, False
    name, bit, _ = STATES[col]
    valid = int(r[f"{variant}_valid"]) >> bit & 1
    v = int(r[f"{variant}_{name}"]) if valid else (1 if col == "mo" else 0)
    if col == "mo":
        v = 1 - v
    return (v if valid else 0), bool(valid)


def balanced(t, p, classes):
    rec = {c: float(np.mean(p[t == c] == c)) for c in classes if np.any(t == c)}
    return (float(np.mean(list(rec.values()))) if rec else float("nan")), rec


def cell(t, p, classes):
    b, rec = balanced(t, p, classes)
    rare = " ".join(f"{c:+d}: {100 * rec[c]:.0f}" for c in classes if c != 0 and c in rec)
    return f"{100 * b:.1f} ({rare})", b


def mediapipe_codes(path):
    if not path or not os.path.exists(path):
        return {}
    import mediapipe_baseline as mb  # numpy only at import; the mesh is not needed to apply the rules
    out = {}
    for k, m in sd.load_mediapipe_measures(path).items():
        if m is not None:
            out[k] = mb.rules(m)
    return out


def flips(rows, variant, name, fps):
    n, prev = 0, None
    for f in sorted(rows):
        r = rows[f]
        if r["face"] != "1":
            prev = None
            continue
        v = r[f"{variant}_{name}"]
        if prev is not None and v != prev:
            n += 1
        prev = v
    return n


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--build", default="build/states")
    ap.add_argument("--manifest", default="config/states/manifest.json")
    ap.add_argument("--baseline-measures", default="build/mp/clip_measures.csv",
                    help="mediapipe_baseline.py measure's CSV of the labelled clip frames")
    ap.add_argument("--out", default="config/states/evaluation.md")
    a = ap.parse_args()

    labels = sd.video_labels(a.data)
    mp = mediapipe_codes(a.baseline_measures)
    by_clip = {}
    for l in labels:
        by_clip.setdefault(l["clip"], []).append(l)
    runs, fps = {}, {}
    for clip in sorted(by_clip):
        stem = sd.clip_stem(clip)
        path = os.path.join(a.build, "heldout", stem, "states.csv")
        if not os.path.exists(path):
            sys.exit(f"evaluate.py: no held-out run {path} (train.py --heldout)")
        runs[clip] = sd.rows_by_frame(path)
        info = dict(kv.split("=") for kv in open(os.path.join(os.path.dirname(path), "clip.txt")).read().split())
        fps[clip] = float(info["fps"]) or 30.0
    people = sorted({sd.clip_person(c) for c in runs})
    out = ["# Face-state model: measured on people it never saw (tools/states/evaluate.py)\n",
           f"Talking-head clips with hand labels (../shared/data/labels and tools/states/labels/clips): "
           f"{sum(len(v) for v in by_clip.values())} labelled frames of {len(people)} people in {len(runs)} clips. "
           f"Every figure below is of a person absent from the training of the model measured: the people are "
           f"split into {person.FOLDS} person folds, and each clip is run through the core (the device chain's "
           "landmarks, then the state stage) with a model whose SVMs and fusion never saw a frame of its "
           "person's fold (train.py --heldout). A state the stage reports as not valid counts as the neutral "
           "class. Balanced accuracy = the mean of the per-class recalls; in brackets the recall of the rare "
           "classes, %. MediaPipe: the face mesh with tools/states/mediapipe_baseline.py's fixed rules, on the "
           "same frames (a frame counts for a state only where both systems found the face and the label is "
           "clear).\n"]

    # ---- per-state table -------------------------------------------------
    out.append("## Held-out people: balanced accuracy per state\n")
    out.append("| state | frames (per class) | " + " | ".join(VARIANT_NAMES[v] for v in VARIANTS) +
               " | MediaPipe rules |")
    out.append("|---|---|" + "---|" * (len(VARIANTS) + 1))
    means = {v: [] for v in VARIANTS + ["mp"]}
    invalid = {v: 0 for v in VARIANTS}
    per_state = {}
    for col in STATES:
        classes = STATES[col][2]
        t, preds = [], {v: [] for v in VARIANTS + ["mp"]}
        for clip, ls in by_clip.items():
            rows = runs[clip]
            for l in ls:
                code = (l.get(col) or "").strip()
                r = rows.get(int(l["frame"]))
                key = f"{clip}:{l['frame']}"
                if code in ("?", "") or r is None or r["face"] != "1" or key not in mp:
                    continue
                t.append(int(code))
                for v in VARIANTS:
                    p, ok = predicted(r, v, col)
                    preds[v].append(p)
                    invalid[v] += not ok
                preds["mp"].append(mp[key][col])
        t = np.array(t)
        cells = []
        for v in VARIANTS + ["mp"]:
            c, b = cell(t, np.array(preds[v]), classes)
            cells.append(c)
            if col in MEAN_OF:
                means[v].append(b)
        per_state[col] = (t, {v: np.array(p) for v, p in preds.items()})
        counts = [int(np.sum(t == c)) for c in classes]
        out.append(f"| {TITLES[col]} | {len(t)} {counts} | " + " | ".join(cells) + " |")
    out.append("| **mean** (eyes, mouth open, emotion, shape, frown) | | " +
               " | ".join(f"**{100 * np.mean(means[v]):.1f}**" for v in VARIANTS + ["mp"]) + " |")
    out.append(f"\nStates not valid (counted as neutral), over all state cells above: " +
               ", ".join(f"{VARIANT_NAMES[v]} {invalid[v]}" for v in VARIANTS) + ".\n")
    # The personal stage's two rules, each with one threshold chosen on these
    # people; chosen for each person from the others alone instead:
    import rules
    tilts = rules.labelled_tilts(a.data, a.build)
    if tilts:
        t_all, _, b, rec = rules.asymmetry_lopo(tilts)
        out.append(f"The personal stage's asymmetry is a rule on the mouth corners' tilt against the person's "
                   f"neutral tilt (tools/states/rules.py), whose one threshold ({t_all:.3f} D) is chosen on these "
                   f"people: the smallest at which at most {100 * rules.MAX_FALSE_ALARMS:.0f} % of level mouths "
                   f"read askew. Chosen for each person from the other people alone, it gives {b:.1f} % "
                   f"(-1: {100 * rec[0]:.0f} +1: {100 * rec[2]:.0f}).\n")
    downs = rules.labelled_probabilities(a.data, a.build)
    if downs:
        t_all, _, b, recall, alarms = rules.corners_down_lopo(downs)
        out.append(f"The personal stage calls the corners down only when that is the most probable class and its "
                   f"probability is above {t_all:.2f} (tools/states/rules.py), the lowest at which at most "
                   f"{100 * rules.MAX_FALSE_ALARMS:.0f} % of these people's neutral mouths read down. Chosen for "
                   f"each person from the other people alone, the emotion's balanced accuracy is {b:.1f} %, with "
                   f"{100 * recall:.1f} % of corners down found and {100 * alarms:.1f} % of neutral mouths called "
                   f"down.\n")

    # ---- rare classes: recall and false alarms -----------------------------
    out.append("## Frowns and corners down: recall and false alarms\n")
    out.append("| | " + " | ".join(VARIANT_NAMES[v] for v in VARIANTS) + " | MediaPipe rules |")
    out.append("|---|" + "---|" * (len(VARIANTS) + 1))
    for col, c, title in (("fr", 1, "frown"), ("emo", -1, "corners down")):
        t, preds = per_state[col]
        rec, fa = [], []
        for v in VARIANTS + ["mp"]:
            p = preds[v]
            rec.append(f"{100 * np.mean(p[t == c] == c):.1f} % of {int(np.sum(t == c))}")
            fa.append(f"{100 * np.mean(p[t == 0] == c):.1f} % of {int(np.sum(t == 0))}")
        out.append(f"| {title}: recall | " + " | ".join(rec) + " |")
        out.append(f"| neutral frames called {title} | " + " | ".join(fa) + " |")

    # ---- flips per minute --------------------------------------------------
    out.append("\n## State flips per minute (every frame of every labelled clip with a face)\n")
    out.append("| state | " + " | ".join(VARIANT_NAMES[v] for v in VARIANTS) + " |")
    out.append("|---|" + "---|" * len(VARIANTS))
    minutes = sum(sum(r["face"] == "1" for r in rows.values()) / fps[c] / 60 for c, rows in runs.items())
    total = {v: 0 for v in VARIANTS}
    for col, (name, _, _) in STATES.items():
        cells = []
        for v in VARIANTS:
            n = sum(flips(rows, v, name, fps[c]) for c, rows in runs.items())
            total[v] += n
            cells.append(f"{n / minutes:.0f}")
        out.append(f"| {TITLES[col]} | " + " | ".join(cells) + " |")
    out.append("| all seven | " + " | ".join(f"{total[v] / minutes:.0f}" for v in VARIANTS) + " |")
    out.append(f"\n{minutes:.1f} minutes of face in all.\n")

    # ---- warm-up -----------------------------------------------------------
    out.append("## Warm-up: the first second of a person\n")
    out.append("The person-relative stage starts from the population's neutral face and learns the person's "
               "over the first gated frames (docs/state-model.md). Balanced accuracy on the labelled frames of "
               "the first second of each clip and on the rest (all clips start with a new person):\n")
    out.append("| state | first second: frames | personal | C1 | after: frames | personal | C1 |")
    out.append("|---|---|---|---|---|---|---|")
    for col in MEAN_OF:
        classes = STATES[col][2]
        parts = {True: ([], [], []), False: ([], [], [])}
        for clip, ls in by_clip.items():
            rows = runs[clip]
            for l in ls:
                code = (l.get(col) or "").strip()
                r = rows.get(int(l["frame"]))
                if code in ("?", "") or r is None or r["face"] != "1":
                    continue
                early = int(l["frame"]) < fps[clip]
                parts[early][0].append(int(code))
                parts[early][1].append(predicted(r, "p", col)[0])
                parts[early][2].append(predicted(r, "c1", col)[0])
        cells = []
        for early in (True, False):
            t, pp, pc = (np.array(x) for x in parts[early])
            cells += [str(len(t)), cell(t, pp, classes)[0] if len(t) else "-",
                      cell(t, pc, classes)[0] if len(t) else "-"]
        out.append(f"| {TITLES[col]} | " + " | ".join(cells) + " |")

    # ---- per person ----------------------------------------------------------
    out.append("\n## Per person (personal stage): balanced accuracy per state\n")
    out.append("| person | fold | frames | " + " | ".join(MEAN_OF) + " |")
    out.append("|---|---|---|" + "---|" * len(MEAN_OF))
    for who in people:
        cells = []
        n = 0
        for col in MEAN_OF:
            classes = STATES[col][2]
            t, p = [], []
            for clip, ls in by_clip.items():
                if sd.clip_person(clip) != who:
                    continue
                for l in ls:
                    code = (l.get(col) or "").strip()
                    r = runs[clip].get(int(l["frame"]))
                    if code in ("?", "") or r is None or r["face"] != "1":
                        continue
                    t.append(int(code))
                    p.append(predicted(r, "p", col)[0])
            n = max(n, len(t))
            t, p = np.array(t), np.array(p)
            b, _ = balanced(t, p, classes) if len(t) else (float("nan"), {})
            only = len(set(t.tolist())) == 1
            cells.append("-" if not len(t) else f"{100 * b:.0f}" + ("*" if only else ""))
        out.append(f"| {who} | {person.fold_of(who)} | {n} | " + " | ".join(cells) + " |")
    out.append("\n\\* one class only in this person's labels (the figure is that class's recall).\n")

    # ---- held-out images ---------------------------------------------------
    if os.path.exists(a.manifest):
        m = json.load(open(a.manifest))
        out.append("## Held-out images, C1's SVMs (person-level split of the image sets; hand labels only)\n")
        out.append("| classifier | samples (per class) | accuracy | balanced | confusion (rows true) |")
        out.append("|---|---|---|---|---|")
        for name, c in m["classifiers"].items():
            t = c.get("held_out_hand")
            if t and t["samples"]:
                out.append(f"| {name} | {t['samples']} {t['per_class']} | {100 * t['accuracy']:.2f} % | "
                           f"{100 * t['balanced_accuracy']:.2f} % | {t['confusion']} |")
    text = "\n".join(out) + "\n"
    with open(a.out, "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
