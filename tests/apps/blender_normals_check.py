# Run by cli_render_tests inside Blender: builds an exported --baked scene (scene.py's build(), without
# rendering) and prints how far the normals Cycles shades with (the mesh's corner normals) are from the
# OBJ's `vn`, which are furrow's. Usage:
#   blender -b --factory-startup --python blender_normals_check.py -- SCENE_DIR
# Prints "normals: corners N matched M mean_deg X p99_deg Y over_1deg K".
import os
import runpy
import sys

import numpy as np

scene_dir = sys.argv[sys.argv.index("--") + 1]
module = runpy.run_path(os.path.join(scene_dir, "scene.py"), run_name="furrow_normals_check")
scene = module["build"]()
obj = next(o for o in scene.objects if o.type == "MESH")
mesh = obj.data
mesh.calc_normals_split()
n = len(mesh.loops)
corner_normals = np.zeros(3 * n)
mesh.loops.foreach_get("normal", corner_normals)
corner_normals = corner_normals.reshape(-1, 3)
corner_vertex = np.zeros(n, dtype=np.int64)
mesh.loops.foreach_get("vertex_index", corner_vertex)
co = np.zeros(3 * len(mesh.vertices), dtype=np.float32)
mesh.vertices.foreach_get("co", co)
co = co.reshape(-1, 3)

positions, normals = [], []
with open(os.path.join(scene_dir, "mesh.obj")) as f:
    for line in f:
        if line.startswith("v "):
            positions.append([float(t) for t in line.split()[1:4]])
        elif line.startswith("vn "):
            normals.append([float(t) for t in line.split()[1:4]])
positions = np.array(positions, dtype=np.float32)  # as Blender parses them
normals = np.array(normals)
normals /= np.linalg.norm(normals, axis=1, keepdims=True)
# the deletion of hidden faces renumbers the vertices: match them by position (the object's transform
# carries the axis change, the vertices keep the OBJ's coordinates); co-located vertices are left out
index = {}
for i, p in enumerate(map(tuple, positions)):
    index[p] = -1 if p in index else i
obj_vertex = np.array([index.get(tuple(p), -1) for p in co])
matched = obj_vertex[corner_vertex]
ok = matched >= 0
cosines = np.einsum("ij,ij->i", corner_normals[ok], normals[matched[ok]])
angles = np.degrees(np.arccos(np.clip(cosines, -1, 1)))
print("normals: corners %d matched %d mean_deg %.5f p99_deg %.5f over_1deg %d"
      % (n, int(ok.sum()), angles.mean(), np.percentile(angles, 99), int((angles > 1).sum())))
