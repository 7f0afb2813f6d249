#!/usr/bin/env python3
"""A contact sheet of an avatar driven by the demo clip: the frames of the
emulated camera's script where its ground truth shows each expression most
(smile, wink, frown, pout, stretch, raised brows, open jaw, a turned head,
and the face at rest), each tile the camera's frame and the avatar as
mien-host drew it from the device's stream at that frame.

    tools/setup/demo.sh          # build/demo/{truth,host}.jsonl, input.avi
    python3 tools/avatars/avatar_sheet.py --host-bin build/release/host/mien-host \\
        --demo build/demo --avatar config/avatars/godette.vrm --out docs/images/godette_demo.png

Needs python3-pil (tools/setup/install-deps.sh installs it)."""
import argparse
import json
import os
import subprocess
import sys
import tempfile

from PIL import Image, ImageDraw

# label, score of a truth frame (largest wins), least score to be shown
PICKS = [
    ("at rest", lambda a, p: -sum(abs(v) for v in a.values()) - abs(p["ry"]) - abs(p["rx"]), -1e9),
    ("smile", lambda a, p: a["LCV"] + a["RCV"], 0.6),
    ("wink (left eye)", lambda a, p: a["LEC"] - a["REC"], 0.5),
    ("blink", lambda a, p: min(a["LEC"], a["REC"]), 0.5),
    ("frown", lambda a, p: a["LBI"] + a["RBI"], 0.6),
    ("pout", lambda a, p: -a["DCH"], 0.3),
    ("stretch", lambda a, p: a["DCH"], 0.3),
    ("brows up", lambda a, p: a["LBV"] + a["RBV"], 0.6),
    ("jaw open", lambda a, p: a["CJV"], 0.4),
    ("head turned", lambda a, p: abs(p["ry"]), 0.2),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--host-bin", required=True, help="mien-host")
    ap.add_argument("--demo", default="build/demo", help="the demo's output folder")
    ap.add_argument("--avatar", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--scale", type=float, default=0.5, help="of each 1280x480 tile")
    a = ap.parse_args()

    truth = [json.loads(l) for l in open(os.path.join(a.demo, "truth.jsonl"))]
    picks = []
    for label, score, least in PICKS:
        best = max(truth, key=lambda r: score(r["au"], r["pose"]))
        if score(best["au"], best["pose"]) >= least and best["seq"] not in [s for _, s in picks]:
            picks.append((label, best["seq"]))
    with tempfile.TemporaryDirectory() as tmp:
        r = subprocess.run([a.host_bin, "--replay", os.path.join(a.demo, "host.jsonl"), "--speed", "max",
                            "--avatar", a.avatar, "--render", "offscreen:" + tmp,
                            "--side-by-side", os.path.join(a.demo, "input.avi"), "--quiet"],
                           capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit("avatar_sheet: mien-host: " + r.stderr.strip())
        frames = sorted(f for f in os.listdir(tmp) if f.endswith(".png"))
        tiles = []
        for label, seq in picks:
            if seq >= len(frames):
                continue
            im = Image.open(os.path.join(tmp, frames[seq])).convert("RGB")
            im = im.resize((int(im.width * a.scale), int(im.height * a.scale)), Image.LANCZOS)
            d = ImageDraw.Draw(im)
            d.rectangle([0, 0, im.width, 16], fill=(0, 0, 0))
            d.text((4, 2), f"{label}: frame {seq}", fill=(255, 255, 255))
            tiles.append(im)
    if not tiles:
        sys.exit("avatar_sheet: no frame to show")
    cols = 2
    w, h = tiles[0].size
    rows = (len(tiles) + cols - 1) // cols
    sheet = Image.new("RGB", (w * cols, h * rows), (40, 40, 40))
    for i, t in enumerate(tiles):
        sheet.paste(t, ((i % cols) * w, (i // cols) * h))
    sheet.save(a.out, optimize=True)
    print(f"avatar_sheet: {a.out}: {len(tiles)} frames ({', '.join(l for l, _ in picks)})")


if __name__ == "__main__":
    main()
