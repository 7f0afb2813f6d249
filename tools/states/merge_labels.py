#!/usr/bin/env python3
"""Appends labellers' CSV parts (label_sheets.py's format) to the project's
hand-label files in tools/states/labels/, keeping the first label of a file
that is already there.

    merge_labels.py --task eyes build/states/labels_parts/R1.csv [...]"""
import argparse
import csv
import os

HEADERS = {"mouth": ["emo", "shp"], "lips": ["mo"], "brows": ["fr"], "eyes": ["ecl", "ecr"], "face": ["asym"]}
LABELS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "labels")
CODES = {"-1", "0", "1", "?"}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", required=True, choices=sorted(HEADERS))
    ap.add_argument("parts", nargs="+")
    a = ap.parse_args()
    path = os.path.join(LABELS, a.task + ".csv")
    cols = HEADERS[a.task]
    with open(path) as f:
        seen = {r["file"] for r in csv.DictReader(l for l in f if not l.startswith("#"))}
    added = 0
    with open(path, "a") as out:
        for part in a.parts:
            with open(part) as f:
                for r in csv.DictReader(f):
                    codes = [(r.get(c) or "").strip() for c in cols]
                    if any(v not in CODES for v in codes):
                        raise SystemExit(f"{part}: bad code in {r}")
                    if r["file"] in seen:
                        continue
                    seen.add(r["file"])
                    out.write(r["file"] + "," + ",".join(codes) + "\n")
                    added += 1
    print(f"{path}: {added} added, {len(seen)} in all")


if __name__ == "__main__":
    main()
