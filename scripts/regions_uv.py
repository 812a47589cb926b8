#!/usr/bin/env python3
"""Draws furrow's face parts (docs/regions.md#parts) on ICT-FaceKit's UV layout: the picture in the docs.

Each face of the face's UV tile (M_Face) is filled with the colour of its segmentation class (the part
at least half its corners belong to, as render/face_scene.h face_segments decides) on ICT-FaceKit's
mean neutral, over a grey wireframe-free background. Generated from ICT-FaceKit (MIT); furrow's own
region definitions.

Usage: PYTHONPATH=build/python scripts/regions_uv.py [FURROW_DATA] OUT.png [--size 512]
"""
import argparse
import json
import os

import numpy as np

import furrow

# Face Synthetics' classes as furrow's docs colour them (background, skin, nose, eyes, brows, ears,
# mouth, lips, neck)
PART_COLOURS = {"nose": (230, 60, 50), "top_lip": (250, 140, 40), "bottom_lip": (40, 130, 240),
                "brow_right": (60, 220, 230), "brow_left": (250, 230, 50), "ear_right": (140, 60, 250),
                "ear_left": (240, 60, 240), "mouth_interior": (110, 20, 20), "neck": (140, 140, 30)}
SKIN = (205, 175, 145)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", nargs="?", default=os.environ.get("FURROW_DATA", "../shared/data"))
    ap.add_argument("out")
    ap.add_argument("--size", type=int, default=512)
    a = ap.parse_args()
    ict = os.path.join(a.data, "ict-facekit", "FaceXModel")
    mesh = furrow.read_obj(os.path.join(ict, "generic_neutral_mesh.obj"))
    ibug = json.load(open(os.path.join(ict, "vertex_indices.json")))["idx_to_landmark_verts"]
    _, labels = furrow.face_parts(mesh, ibug, ["M_Face"], ["M_BackHead"])
    names = furrow.face_part_names()
    face_material = mesh.material_names.index("M_Face")
    off = np.asarray(mesh.face_offsets)
    fv = np.asarray(mesh.face_vertices)
    fuv = np.asarray(mesh.face_uvs)
    uv = np.asarray(mesh.uvs)
    mats = np.asarray(mesh.face_materials)
    S = a.size
    img = np.full((S, S, 3), 60, np.uint8)
    ys, xs = np.mgrid[0:S, 0:S]
    for f in np.nonzero(mats == face_material)[0]:
        corners = range(off[f], off[f + 1])
        lab = [labels[fv[c]] for c in corners]
        best = max(set(lab), key=lab.count)
        colour = PART_COLOURS[names[best]] if best >= 0 and 2 * lab.count(best) >= len(lab) else SKIN
        p = np.array([[uv[fuv[c], 0] * S, (1 - uv[fuv[c], 1]) * S] for c in corners])
        for k in range(1, len(p) - 1):  # fan triangles
            t = np.array([p[0], p[k], p[k + 1]])
            x0, y0 = np.floor(t.min(0)).astype(int)
            x1, y1 = np.ceil(t.max(0)).astype(int)
            x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, S - 1), min(y1, S - 1)
            if x1 < x0 or y1 < y0:
                continue
            px = xs[y0:y1 + 1, x0:x1 + 1] + 0.5
            py = ys[y0:y1 + 1, x0:x1 + 1] + 0.5
            d = (t[1, 1] - t[2, 1]) * (t[0, 0] - t[2, 0]) + (t[2, 0] - t[1, 0]) * (t[0, 1] - t[2, 1])
            if abs(d) < 1e-12:
                continue
            l0 = ((t[1, 1] - t[2, 1]) * (px - t[2, 0]) + (t[2, 0] - t[1, 0]) * (py - t[2, 1])) / d
            l1 = ((t[2, 1] - t[0, 1]) * (px - t[2, 0]) + (t[0, 0] - t[2, 0]) * (py - t[2, 1])) / d
            inside = (l0 >= -1e-9) & (l1 >= -1e-9) & (1 - l0 - l1 >= -1e-9)
            img[y0:y1 + 1, x0:x1 + 1][inside] = colour
    furrow.write_image(a.out, furrow.Image8(np.ascontiguousarray(img)), furrow.Overwrite.allow)
    print("wrote", a.out)


if __name__ == "__main__":
    main()
