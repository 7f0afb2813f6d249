#!/usr/bin/env python3
"""Hand labelling of talking-head clip frames: numbered contact sheets of
face crops, made from the landmarks that mien-device's own chain found
(mien-states-features chain), and the CSV the labels go into.

    clip_sheets.py make --data ../shared/data --chain build/states/chain --out build/states/clip_sheets \\
        [--every 4] [--every-long 12] [--frames FILE] [--exclude tools/states/labels/clips/more.csv]
    clip_sheets.py blind --index build/states/clip_sheets/index.csv --count 90 --out build/states/clip_blind

`make` picks frames of ../shared/data/videos/more/ (every --every-th frame,
every --every-long-th of clips longer than 600 frames; or the clip,frame
pairs of --frames), skips those already labelled, and draws sheets of six
tiles, each the face (3.4 interocular distances square) with both eyes
enlarged below it. Tiles keep a clip's frames in order, so a labeller sees
the person's other frames as a viewer of the video would. index.csv lists
tile id, clip and frame; the labeller writes one line per tile,

    id,ecl,ecr,mo,emo,shp,fr,asym

in the codes of ../shared/data/labels/videos.csv (IMAGE sides: ecl is the
eye on the image's left, the person's right; ? where unsure). `blind` draws
a shuffled sample of already-made tiles on new sheets with new numbers, for
a second labeller who must not see the first one's codes."""
import argparse
import csv
import os
import random

import cv2
import numpy as np

TILE, EYES_H, COLS, ROWS = 320, 110, 3, 2


def read_landmarks(path):
    """frame -> 68x2 pixel landmarks (the chain's raw Q15_16 / 2^16)."""
    out = {}
    if not os.path.exists(path):
        return out
    with open(path) as f:
        for line in f:
            v = line.strip().split(",")
            out[int(v[0])] = np.array(v[1:], dtype=np.float64).reshape(68, 2) / 65536.0
    return out


def labelled(paths, frames_json):
    """(clip, frame) pairs that a labels CSV (with clip,frame columns, or ids
    into a frames JSON) already covers."""
    import json
    done = set()
    for p in paths:
        if not os.path.exists(p):
            continue
        rows = list(csv.DictReader(line for line in open(p) if not line.startswith("#")))
        for r in rows:
            if "clip" in r:
                done.add((r["clip"], int(r["frame"])))
    if frames_json and os.path.exists(frames_json):
        for fr in json.load(open(frames_json)):
            done.add((fr["clip"].replace(".mp4", ""), fr["frame"]))
    return done


def crop(img, lm):
    """The face (square, 3.4 D, level eyes) and both eyes enlarged below."""
    er, el = lm[36:42].mean(0), lm[42:48].mean(0)
    d = np.linalg.norm(el - er)
    ang = np.degrees(np.arctan2(el[1] - er[1], el[0] - er[0]))
    centre = (er + el) / 2 + np.array([0, 0.9 * d])
    side = 3.4 * d
    m = cv2.getRotationMatrix2D((float(centre[0]), float(centre[1])), ang, TILE / side)
    m[:, 2] += np.array([TILE / 2, TILE / 2]) - centre
    face = cv2.warpAffine(img, m, (TILE, TILE), flags=cv2.INTER_CUBIC, borderMode=cv2.BORDER_CONSTANT)
    # Eyes: a 2.4 D x 0.83 D strip about the eye line.
    se = TILE / (2.4 * d)
    me = cv2.getRotationMatrix2D((float((er[0] + el[0]) / 2), float((er[1] + el[1]) / 2)), ang, se)
    me[:, 2] += np.array([TILE / 2, EYES_H / 2]) - (er + el) / 2
    eyes = cv2.warpAffine(img, me, (TILE, EYES_H), flags=cv2.INTER_CUBIC)
    return np.vstack([face, eyes])


def draw_sheets(tiles, out, prefix):
    """tiles: list of (id, image); writes prefix_NNN.png sheets."""
    per = COLS * ROWS
    names = []
    for s in range(0, len(tiles), per):
        sheet = np.full((ROWS * (TILE + EYES_H + 4), COLS * (TILE + 4), 3), 255, np.uint8)
        for k, (tid, im) in enumerate(tiles[s:s + per]):
            y, x = (k // COLS) * (TILE + EYES_H + 4), (k % COLS) * (TILE + 4)
            sheet[y:y + TILE + EYES_H, x:x + TILE] = im
            cv2.rectangle(sheet, (x, y), (x + 62, y + 26), (255, 255, 255), -1)
            cv2.putText(sheet, str(tid), (x + 3, y + 21), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 200), 2)
        name = os.path.join(out, f"{prefix}_{s // per:03d}.png")
        cv2.imwrite(name, sheet)
        names.append(name)
    return names


def frames_of(clip_path):
    cap = cv2.VideoCapture(clip_path)
    k = 0
    while True:
        ok, img = cap.read()
        if not ok:
            return
        yield k, img
        k += 1


def make(a):
    os.makedirs(a.out, exist_ok=True)
    more = os.path.join(a.data, "videos", "more")
    done = labelled(a.exclude, os.path.join(a.data, "labels", "more_frames.json"))
    wanted = None
    if a.frames:
        wanted = {}
        for r in csv.DictReader(open(a.frames)):
            wanted.setdefault(r["clip"], set()).add(int(r["frame"]))
    rows, tiles = [], []
    tid = a.first_id
    for name in sorted(os.listdir(more)):
        clip = name[:-4]
        lms = read_landmarks(os.path.join(a.chain, clip, "landmarks.csv"))
        n = sum(1 for _ in frames_of(os.path.join(more, name))) if wanted is None else 0
        step = a.every_long if n > 600 else a.every
        for k, img in frames_of(os.path.join(more, name)):
            pick = k in wanted.get(clip, ()) if wanted is not None else k % step == 0
            if not pick or (clip, k) in done or k not in lms:
                continue
            tiles.append((tid, crop(img, lms[k])))
            rows.append((tid, clip, k))
            tid += 1
    with open(os.path.join(a.out, "index.csv"), "w") as f:
        f.write("id,clip,frame\n")
        for r in rows:
            f.write("%d,%s,%d\n" % r)
    np.save(os.path.join(a.out, "tiles.npy"), np.stack([t for _, t in tiles]))
    names = draw_sheets(tiles, a.out, "sheet")
    print(f"{len(rows)} tiles on {len(names)} sheets in {a.out}")


def blind(a):
    os.makedirs(a.out, exist_ok=True)
    src = os.path.dirname(a.index)
    rows = list(csv.DictReader(open(a.index)))
    tiles = np.load(os.path.join(src, "tiles.npy"), mmap_mode="r")
    rng = random.Random(a.seed)
    pick = rng.sample(range(len(rows)), min(a.count, len(rows)))
    out_rows, drawn = [], []
    for k, i in enumerate(pick):
        drawn.append((a.first_id + k, np.array(tiles[i])))
        out_rows.append((a.first_id + k, rows[i]["id"], rows[i]["clip"], rows[i]["frame"]))
    with open(os.path.join(a.out, "index.csv"), "w") as f:
        f.write("id,source_id,clip,frame\n")
        for r in out_rows:
            f.write("%d,%s,%s,%s\n" % r)
    names = draw_sheets(drawn, a.out, "blind")
    print(f"{len(out_rows)} tiles on {len(names)} sheets in {a.out}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("make")
    m.add_argument("--data", default="../shared/data")
    m.add_argument("--chain", default="build/states/chain")
    m.add_argument("--out", default="build/states/clip_sheets")
    m.add_argument("--every", type=int, default=4)
    m.add_argument("--every-long", type=int, default=12)
    m.add_argument("--frames", help="CSV with clip,frame columns: exactly these frames")
    m.add_argument("--exclude", nargs="*", default=["tools/states/labels/clips/more.csv"])
    m.add_argument("--first-id", type=int, default=0)
    b = sub.add_parser("blind")
    b.add_argument("--index", required=True)
    b.add_argument("--count", type=int, default=90)
    b.add_argument("--seed", type=int, default=7)
    b.add_argument("--first-id", type=int, default=5000)
    b.add_argument("--out", required=True)
    a = ap.parse_args()
    make(a) if a.cmd == "make" else blind(a)


if __name__ == "__main__":
    main()
