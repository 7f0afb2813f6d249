#!/usr/bin/env python3
"""Direct against state-aware fitting on the hand-labelled clips, people
unseen: every labelled clip through mien-device (its default chain, the
person-relative states) with the model that never saw the clip's person
(train.py --heldout's BUILD/heldout_models/K/), once per fit, and at each
labelled frame the expression the fitted AUs show, read by the emulated
camera's rule (docs/emulated-camera.md, synth::statesFromAus: F when
(LBI + RBI) / 2 >= 0.5, an eye closed when its EC >= 0.5, happy / unhappy
when (LCV + RCV) / 2 >= 0.5 / <= -0.5, stretched / pouty when DCH >= 0.5 /
<= -0.5, mouth open when CJV or CLV >= 0.15), against the hand label. A
wrong-expression frame is one where the AUs show another state than the
label says, for a state whose label is clear.

    python3 tools/states/fit_states.py --bin build/release --build build/states [--fits direct state-aware]
"""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import person  # noqa: E402
import states_data as sd  # noqa: E402

COLUMNS = ["ecl", "ecr", "mo", "emo", "shp", "fr"]


def shown(au):
    """Label codes of what the AUs show (the synth rule)."""
    emo = (au["LCV"] + au["RCV"]) / 2
    return {"fr": int((au["LBI"] + au["RBI"]) / 2 >= 0.5),
            "ecl": int(au["REC"] >= 0.5),  # the image's left eye is the person's right
            "ecr": int(au["LEC"] >= 0.5),
            "emo": 1 if emo >= 0.5 else (-1 if emo <= -0.5 else 0),
            "shp": 1 if au["DCH"] >= 0.5 else (-1 if au["DCH"] <= -0.5 else 0),
            "mo": int(au["CJV"] >= 0.15 or au["CLV"] >= 0.15)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--bin", default="build/release")
    ap.add_argument("--build", default="build/states")
    ap.add_argument("--fits", nargs="+", default=["direct", "state-aware"])
    a = ap.parse_args()
    labels = sd.video_labels(a.data)
    clips = sorted({l["clip"] for l in labels})
    wrong = {f: {c: 0 for c in COLUMNS} for f in a.fits}
    counted = {c: 0 for c in COLUMNS}
    frames_any = {f: 0 for f in a.fits}
    total_any = 0
    out_dir = os.path.join(a.build, "fit_states")
    os.makedirs(out_dir, exist_ok=True)
    recs = {}
    for clip in clips:
        stem = sd.clip_stem(clip)
        model = os.path.join(a.build, "heldout_models", str(person.fold_of(stem)), "state_model.bin")
        if not os.path.exists(model):
            sys.exit(f"fit_states.py: no held-out model {model} (train.py --heldout)")
        for fit in a.fits:
            rec = os.path.join(out_dir, f"{stem}.{fit}.jsonl")
            subprocess.run([os.path.join(a.bin, "firmware", "app", "mien-device"), "--camera",
                            "file:" + os.path.join(a.data, "videos", clip), "--record", rec, "--fit", fit,
                            "--states", "personal", "--state-model", model, "--quiet"], check=True)
            recs[(clip, fit)] = {r["seq"]: r for r in map(json.loads, open(rec))}
    for l in labels:
        rows = {f: recs[(l["clip"], f)].get(int(l["frame"])) for f in a.fits}
        if any(r is None or not r["face"] for r in rows.values()):
            continue
        shows = {f: shown(rows[f]["au"]) for f in a.fits}
        any_clear = False
        bad = {f: False for f in a.fits}
        for c in COLUMNS:
            v = (l.get(c) or "").strip()
            if v in ("?", ""):
                continue
            any_clear = True
            counted[c] += 1
            for f in a.fits:
                if shows[f][c] != int(v):
                    wrong[f][c] += 1
                    bad[f] = True
        if any_clear:
            total_any += 1
            for f in a.fits:
                frames_any[f] += bad[f]
    print("| fit | " + " | ".join(COLUMNS) + " | frames with any wrong expression |")
    print("|---|" + "---|" * (len(COLUMNS) + 1))
    for f in a.fits:
        print(f"| {f} | " + " | ".join(f"{100 * wrong[f][c] / max(counted[c], 1):.1f} %" for c in COLUMNS) +
              f" | {frames_any[f]} of {total_any} ({100 * frames_any[f] / max(total_any, 1):.1f} %) |")
    print("\nlabelled frames per state: " + ", ".join(f"{c} {counted[c]}" for c in COLUMNS))


if __name__ == "__main__":
    main()
