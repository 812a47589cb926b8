#!/usr/bin/env python3
"""Share of each segmentation class among a dataset's head pixels, side by side with another.

The head's pixels are those of classes 1 to 14 (skin and the face's parts, eyes, mouth, hair, beard;
not background, clothing, glasses, headwear, facewear or "ignore"); the face's are classes 1 to 11
(without the neck, which clothing covers in part, and hair and beard, which cover skin). Reads
`*_seg.png` label images in Face Synthetics' numbering from each folder given (a furrow dataset's
`out/`, or Face Synthetics' `dataset_100/`), and prints a Markdown table: one column per folder and
set, the mean over its images of each class's share (percent), and the images' count.

Usage: PYTHONPATH=build/python bench/segmentation_shares.py NAME=DIR [NAME=DIR ...] [--limit N]
"""
import argparse
import glob
import os
import sys

import numpy as np

import furrow

HEAD = list(range(1, 15))
FACE = list(range(1, 12))


def shares(folder, limit, classes):
    paths = sorted(glob.glob(os.path.join(folder, "**", "*_seg.png"), recursive=True))[:limit]
    if not paths:
        sys.exit(f"error: {folder}: no *_seg.png files")
    rows = []
    for p in paths:
        seg = np.asarray(furrow.read_image8(p))[:, :, 0]
        counts = np.bincount(seg.ravel(), minlength=256)
        among = counts[classes].sum()
        if among == 0:
            continue
        rows.append(counts[HEAD] / among)
    return np.mean(rows, axis=0) * 100, len(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", help="NAME=DIR")
    ap.add_argument("--limit", type=int, default=10**9, help="at most this many images per folder")
    a = ap.parse_args()
    cols = []
    for spec in a.folders:
        name, _, folder = spec.partition("=")
        if not folder:
            sys.exit(f"error: '{spec}': expected NAME=DIR")
        cols.append((name + ", head", *shares(folder, a.limit, HEAD)))
        cols.append((name + ", face", *shares(folder, a.limit, FACE)))
    print("| class | " + " | ".join(f"{n} ({k} images)" for n, _, k in cols) + " |")
    print("|---|" + "---|" * len(cols))
    for i, c in enumerate(HEAD):
        cells = [f"{s[i]:.1f}" if (c in FACE or n.endswith("head")) else "-" for n, s, _ in cols]
        print(f"| {c} {furrow.segment_class_name(c)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
