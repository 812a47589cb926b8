"""The published Mesh Tension add-on's time on ICT-FaceKit (neutral -> jawOpen), split as the reference
timings of the wave spheres are (shared/reference/mesh-tension/timings.json): its whole per-object
evaluation (perform_tension_operations), the initial tension (compute_tension), the propagation
(both propagate_tension calls) and the writing of its results through Blender (set_tension_groups_and_map).
docs/benchmarks.md uses it to compare furrow with the add-on's computation alone.

    blender -b --factory-startup --python blender/bench/published_addon_timing.py -- \\
        MESH_TENSION_PY ICT_DIR [repetitions]

MESH_TENSION_PY is the add-on's file, mesh_tension.py of https://github.com/chiragraman/mesh-tension
(version 1.5.6, commit c18bef0, the one the reference used; MIT). furrow does not ship it: this script
loads it from where the user put it and drives it as the reference did (lock interface on, the
mesh's tension_props set, scene.frame_set(1) to run its handlers once, then perform_tension_operations
called directly with the current depsgraph, timed by wrapping the module's functions).
The mesh is ICT-FaceKit's generic_neutral_mesh.obj (positions and faces only, OBJ order), with a shape
key to jawOpen.obj at value 1. Prints one JSON object per iteration setting, then all of them.
"""
import importlib.util
import json
import os
import pathlib
import statistics
import sys
import time

import bpy
import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
from obj_mesh import read_obj  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
if len(argv) < 2:
    sys.exit("usage: blender -b --factory-startup --python published_addon_timing.py -- MESH_TENSION_PY ICT_DIR [repetitions]")
addon_path, ict = pathlib.Path(argv[0]), pathlib.Path(argv[1])
repetitions = int(argv[2]) if len(argv) > 2 else 3
for p in (addon_path, ict / "generic_neutral_mesh.obj", ict / "jawOpen.obj"):
    if not p.exists():
        sys.exit(f"error: {p} does not exist")

spec = importlib.util.spec_from_file_location("mesh_tension", addon_path)
addon = importlib.util.module_from_spec(spec)
sys.modules["mesh_tension"] = addon
spec.loader.exec_module(addon)
addon.register()


def build():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    verts, faces = read_obj(ict / "generic_neutral_mesh.obj")
    me = bpy.data.meshes.new("ict")
    me.from_pydata(verts, [], faces)
    obj = bpy.data.objects.new("ict", me)
    bpy.context.scene.collection.objects.link(obj)
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="jawOpen")
    deformed, _ = read_obj(ict / "jawOpen.obj")
    key.data.foreach_set("co", np.asarray(deformed, dtype=np.float32).ravel())
    key.value = 1.0
    return obj


timed = {}
originals = {name: getattr(addon, name) for name in ("compute_tension", "propagate_tension", "set_tension_groups_and_map")}


def wrap(name):
    original = originals[name]

    def run(*a, **k):
        t = time.perf_counter()
        out = original(*a, **k)
        timed.setdefault(name, []).append(time.perf_counter() - t)
        return out

    setattr(addon, name, run)


scene = bpy.context.scene
scene.render.use_lock_interface = True
results = []
for it in (0, 1):
    obj = build()
    props = obj.data.tension_props
    props.stretch_iterations = it
    props.compress_iterations = it
    props.enabled = True
    scene.frame_set(1)  # the add-on's handlers: pristine bmesh, mask, groups, colours
    for name in ("compute_tension", "propagate_tension", "set_tension_groups_and_map"):
        wrap(name)
    whole, parts = [], {"compute_tension": [], "propagate_tension": [], "set_tension_groups_and_map": []}
    for _ in range(repetitions):
        timed.clear()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        t = time.perf_counter()
        addon.perform_tension_operations(obj, depsgraph)
        whole.append(time.perf_counter() - t)
        for name in parts:
            parts[name].append(sum(timed.get(name, [0.0])))
    for name, original in originals.items():  # unwrap for the next setting
        setattr(addon, name, original)
    w = [obj.vertex_groups["tension_compress"].weight(i) for i in range(0, len(obj.data.vertices), 97)]
    assert max(w) > 0, "the add-on wrote no compression"
    entry = {"mesh": "ict_jawOpen", "vertices": len(obj.data.vertices), "edges": len(obj.data.edges),
             "stretch_iterations": it, "compress_iterations": it, "repetitions": repetitions,
             "perform_tension_operations_s": statistics.median(whole),
             **{name + "_s": statistics.median(v) for name, v in parts.items()}}
    entry["computation_s"] = entry["perform_tension_operations_s"] - entry["set_tension_groups_and_map_s"]
    results.append(entry)
    print(json.dumps(entry))
    sys.stdout.flush()
print(json.dumps({"blender": bpy.app.version_string, "machine": os.uname().nodename, "runs": results}, indent=1))
sys.stdout.flush()
os._exit(0)
