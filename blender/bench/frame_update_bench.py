"""Frame-update time of the furrow Tension add-on in Blender, next to the published add-on's timings
(shared/reference/mesh-tension/timings.json). docs/benchmarks.md has the figures.

    PYTHONPATH=<build>/python blender -b --factory-startup --python blender/bench/frame_update_bench.py -- [frames]

For sphere7k_wave (7,682 v) and sphere100k_wave (100,002 v), rest OBJ + a shape key to the deformed OBJ,
its value animated so that every frame differs, at 0 + 0 and at 2 stretch + 2 compression iterations: the median of
`scene.frame_set(f)` over the frames (both handlers, the depsgraph evaluations, writing both vertex
groups and the colour attribute), the median of the add-on's own work inside the handler (what the
published add-on's perform_tension_operations measures), and frame_set with the add-on disabled; next to
the published add-on's figures at the same iterations: perform_tension_operations, its computation alone
(that less set_tension_groups_and_map, the writing) and its frame_set (measured at 0 + 0 only).
"""
import json
import os
import pathlib
import statistics
import sys
import time

import bpy
import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from obj_mesh import read_obj  # noqa: E402
shared = pathlib.Path(os.environ.get("FURROW_SHARED", HERE.parents[2] / "shared"))
REF = shared / "reference" / "mesh-tension"
argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
frames = int(argv[0]) if argv else 10

bpy.ops.preferences.addon_enable(module="furrow_tension")
engine = sys.modules["furrow_tension.engine"]
import furrow  # noqa: E402

timings = json.loads((REF / "timings.json").read_text())


def addon_median(mesh, it, key):
    for run in timings["runs"]:
        if run["mesh"] == mesh and run["stretch_iterations"] == it and run["compress_iterations"] == it and key in run:
            return run[key][0]
    return None


def build(name):
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    verts, faces = read_obj(REF / "meshes" / f"{name}_rest.obj")
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Deform")
    d, _ = read_obj(REF / "meshes" / f"{name}_deformed.obj")
    key.data.foreach_set("co", np.asarray(d, dtype=np.float32).ravel())
    for f in range(1, frames + 3):  # a different shape-key value on every frame
        key.value = f / (frames + 2)
        key.keyframe_insert("value", frame=f)
    return obj


results = {"machine": os.uname().nodename, "cpu": "", "blender": bpy.app.version_string,
           "furrow": furrow.__version__, "frames": frames, "meshes": []}
try:
    results["cpu"] = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
except (OSError, StopIteration):
    pass
scene = bpy.context.scene
for name in ("sphere7k_wave", "sphere100k_wave"):
    for it in (0, 2):
        obj = build(name)
        scene.frame_set(1)
        disabled = []
        for f in range(2, frames + 2):
            t = time.perf_counter()
            scene.frame_set(f)
            disabled.append(time.perf_counter() - t)
        props = obj.data.tension_props
        props.stretch_iterations = it
        props.compress_iterations = it
        props.enabled = True
        scene.frame_set(1)  # builds the evaluator and the groups once
        inner = []
        original = engine.update_object

        def timed(*a, **k):
            t0 = time.perf_counter()
            status = original(*a, **k)
            inner.append(time.perf_counter() - t0)
            return status

        engine.update_object = timed
        enabled = []
        for f in range(2, frames + 2):
            t = time.perf_counter()
            scene.frame_set(f)
            enabled.append(time.perf_counter() - t)
        engine.update_object = original
        assert len(inner) == frames, inner
        w = np.array([obj.vertex_groups["tension_compress"].weight(i) for i in range(0, len(obj.data.vertices), 97)])
        assert w.max() > 0, "no tension written"
        perform = addon_median(name, it, "perform_tension_operations_s")
        writing = addon_median(name, it, "set_tension_groups_and_map_s")
        entry = {
            "mesh": name, "vertices": len(obj.data.vertices), "iterations": f"{it}+{it}",
            "frame_set_s": statistics.median(enabled), "update_s": statistics.median(inner),
            "frame_set_addon_disabled_s": statistics.median(disabled),
            # the published add-on at the same iterations (None where the reference did not measure it)
            "published_perform_tension_operations_s": perform,
            "published_computation_s": perform - writing if perform is not None and writing is not None else None,
            "published_frame_set_s": addon_median(name, it, "frame_set_addon_enabled_s"),
            "published_perform_tension_operations_1+1_s": addon_median(name, 1, "perform_tension_operations_s"),
        }
        results["meshes"].append(entry)
        print(json.dumps(entry))
print(json.dumps(results, indent=1))
sys.stdout.flush()
os._exit(0)
