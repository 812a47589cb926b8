"""Headless Blender test of the furrow Tension add-on (run by CTest):

    blender -b --factory-startup --python blender/tests/addon_test.py

with PYTHONPATH naming the furrow module's folder (<build>/python), FURROW_CLI the furrow executable and
FURROW_SHARED (or FURROW_TEST_SHARED_DIR) the shared/ folder. For every reference mesh and case of
shared/reference/mesh-tension, a shape-keyed Blender mesh with the add-on enabled produces, on frame
change, the same vertex-group weights as `furrow tension` on the same OBJ files (exactly) and as the
published add-on (within 1e-6); the colour attribute holds the weights' bytes; a real SimpleDeform
modifier under a Subdivision Surface (suspended while reading) gives the same weights as the reference's
evaluated mesh; and an animation render updates the groups from the render depsgraph.
Exits 0 when every check passed, 1 otherwise.
"""
import csv
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import traceback

import bpy
import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
ADDON_PARENT = HERE.parent  # blender/, which holds furrow_tension/ and obj_mesh.py
sys.path.insert(0, str(ADDON_PARENT))
from obj_mesh import read_obj  # noqa: E402

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL:", message)


def shared_dir():
    for var in ("FURROW_SHARED", "FURROW_TEST_SHARED_DIR"):
        if os.environ.get(var):
            return pathlib.Path(os.environ[var])
    return HERE.parents[2] / "shared"


REF = shared_dir() / "reference" / "mesh-tension"
CLI = os.environ.get("FURROW_CLI", "")


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def enable_addon():
    bpy.ops.preferences.addon_enable(module="furrow_tension")
    import furrow_tension  # noqa: F401  (enabled above)
    return sys.modules["furrow_tension.engine"]


def clear_scene():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for me in list(bpy.data.meshes):
        bpy.data.meshes.remove(me)


def shape_keyed_object(name, rest_obj, deformed_obj):
    verts, faces = read_obj(rest_obj)
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    me.update()
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Deform")
    dverts, _ = read_obj(deformed_obj)
    key.data.foreach_set("co", np.asarray(dverts, dtype=np.float32).ravel())
    key.value = 1.0
    return obj


def group_weights(obj, name, n):
    """Per-vertex weight in the group (float32, as Blender stores it), NaN where the vertex is not in it."""
    vg = obj.vertex_groups.get(name)
    out = np.full(n, np.nan, dtype=np.float32)
    if vg is None:
        return out
    gi = vg.index
    for v in obj.data.vertices:
        for g in v.groups:
            if g.group == gi:
                out[v.index] = g.weight
    return out


def write_deformed_obj(rest_obj, positions, path):
    """The rest OBJ's faces with `positions` (what the add-on read) as its vertices, %.9g (exact float32)."""
    with open(path, "w") as out:
        for p in positions:
            out.write("v %.9g %.9g %.9g\n" % tuple(float(x) for x in p))
        for line in open(rest_obj):
            if line.startswith("f "):
                out.write(line)


def column(rows, name):
    """A weight column as float32 (the CSVs print float32 weights with 9 digits), NaN where empty."""
    return np.array([np.float32(r[name]) if r[name] != "" else np.nan for r in rows], dtype=np.float32)


def same(a, b):
    return a.shape == b.shape and np.array_equal(np.isnan(a), np.isnan(b)) and np.array_equal(
        np.nan_to_num(a), np.nan_to_num(b))


def run_case(obj, case, mask_group, tmp):
    props = obj.data.tension_props
    props.strength = case["strength"]
    props.bias = case["bias"]                      # the add-on's sign, as its panel shows it
    props.stretch_iterations = case["stretch_iterations"]
    props.compress_iterations = case["compress_iterations"]
    props.vertex_mask = mask_group
    props.enabled = True
    scene = bpy.context.scene
    scene.frame_set(2)
    scene.frame_set(1)                             # the add-on's frame_change handlers do the work
    n = len(obj.data.vertices)
    w_s = group_weights(obj, "tension_stretch", n)
    w_c = group_weights(obj, "tension_compress", n)

    label = f"{case['mesh']}/{case['case']}"
    # furrow tension on the same meshes: the rest OBJ and the positions the add-on read from the
    # depsgraph (Blender blends a shape key in float32, basis + 1.0 * (key - basis), which can differ from
    # the key's own coordinates in the last bit), with the parameters as Blender stores them (float32).
    read = engine.state_of(obj).last_positions
    check(read is not None, f"{label}: the add-on did not evaluate")
    if read is None:
        return
    rest_obj = REF / "meshes" / f"{case['mesh']}_rest.obj"
    write_deformed_obj(rest_obj, read, tmp / "deformed.obj")
    ref_deformed = np.asarray(read_obj(REF / "meshes" / f"{case['mesh']}_deformed.obj")[0], dtype=np.float32)
    check(np.max(np.abs(read - ref_deformed)) <= 1e-5, f"{label}: the evaluated mesh is not the reference's deformed mesh")
    args = [CLI, "tension", str(rest_obj), str(tmp / "deformed.obj"), "--strength", repr(float(props.strength)),
            "--addon-bias", repr(float(props.bias)), "--stretch-iterations", str(case["stretch_iterations"]),
            "--compress-iterations", str(case["compress_iterations"]), "-o", str(tmp / "cli.csv"), "--force"]
    if mask_group:
        args += ["--mask", str(REF / "mask_left_half.json")]
    run = subprocess.run(args, capture_output=True, text=True)
    check(run.returncode == 0, f"{label}: furrow tension failed: {run.stderr}")
    rows = read_csv(tmp / "cli.csv")
    cli_s, cli_c = column(rows, "w_stretch"), column(rows, "w_compress")
    check(same(w_s, cli_s), f"{label}: tension_stretch differs from furrow tension "
                            f"(max {np.nanmax(np.abs(w_s - cli_s))})")
    check(same(w_c, cli_c), f"{label}: tension_compress differs from furrow tension "
                            f"(max {np.nanmax(np.abs(w_c - cli_c))})")

    ref = read_csv(REF / case["csv"])
    ref_s, ref_c = column(ref, "stretch_weight"), column(ref, "compress_weight")
    check(np.array_equal(np.isnan(w_s), np.isnan(ref_s)), f"{label}: group membership differs from the add-on")
    check(np.nanmax(np.abs(w_s - ref_s)) <= 1e-6 and np.nanmax(np.abs(w_c - ref_c)) <= 1e-6,
          f"{label}: weights differ from the published add-on by more than 1e-6")

    # The colour attribute: bytes of (w_compress, w_stretch, 0, 1) on every corner, (0,0,0,0) outside the mask.
    attr = obj.data.color_attributes.get("tension_map")
    check(attr is not None and attr.domain == "CORNER" and attr.data_type == "BYTE_COLOR", f"{label}: tension_map")
    if attr is not None:
        cols = np.empty(len(obj.data.loops) * 4, dtype=np.float32)
        attr.data.foreach_get("color_srgb", cols)
        cols = cols.reshape(-1, 4)
        lv = np.empty(len(obj.data.loops), dtype=np.int32)
        obj.data.loops.foreach_get("vertex_index", lv)
        expect_r = np.nan_to_num(cli_c)[lv]
        expect_g = np.nan_to_num(cli_s)[lv]
        check(np.max(np.abs(cols[:, 0] - expect_r)) <= 0.5 / 255 + 1e-6 and
              np.max(np.abs(cols[:, 1] - expect_g)) <= 0.5 / 255 + 1e-6, f"{label}: colours are not the weights")
        outside = np.isnan(cli_c)[lv]
        check(not outside.any() or np.all(cols[outside] == 0), f"{label}: colours outside the mask not 0")


engine = None


def main():
    global engine
    engine = enable_addon()
    check("furrow_tension" in bpy.context.preferences.addons, "the add-on is not enabled")
    check(engine.furrow_module() is not None, "furrow module: " + engine.import_error())
    if failures:
        return
    check(bool(CLI) and os.path.exists(CLI), "FURROW_CLI must name the furrow executable")
    check(REF.exists(), f"missing {REF}: set FURROW_SHARED")
    if failures:
        return
    cases = json.loads((REF / "cases.json").read_text())["cases"]
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="furrow_blender_"))
    done = 0
    for mesh_name in dict.fromkeys(c["mesh"] for c in cases):
        if mesh_name == "sphere100k_wave":
            continue  # the benchmark covers it (blender/bench/frame_update_bench.py)
        clear_scene()
        obj = shape_keyed_object(mesh_name, REF / "meshes" / f"{mesh_name}_rest.obj",
                                 REF / "meshes" / f"{mesh_name}_deformed.obj")
        mask_group = ""
        for case in (c for c in cases if c["mesh"] == mesh_name):
            if case["vertex_mask"]:
                if obj.vertex_groups.get("left_half") is None:
                    idx = json.loads((REF / "mask_left_half.json").read_text())["mask_vertex_indices"]
                    obj.vertex_groups.new(name="left_half").add(idx, 1.0, "REPLACE")
                mask_group = "left_half"
                # A fresh object for the masked case: vertices outside the mask must never have been written.
                for name in ("tension_stretch", "tension_compress"):
                    if obj.vertex_groups.get(name):
                        obj.vertex_groups.remove(obj.vertex_groups[name])
                engine.forget_all()
            run_case(obj, case, mask_group, tmp)
            mask_group = ""
            done += 1
    print(f"furrow blender test: {done} reference cases compared")

    # Modifiers: a real SimpleDeform BEND (the reference's cyl_bend) under a Subdivision Surface, which
    # the add-on suspends while it reads the deformed positions (the published add-on's rule).
    clear_scene()
    verts, faces = read_obj(REF / "meshes" / "cyl_bend_rest.obj")
    me = bpy.data.meshes.new("cyl_mod")
    me.from_pydata(verts, [], faces)
    obj = bpy.data.objects.new("cyl_mod", me)
    bpy.context.scene.collection.objects.link(obj)
    bend = obj.modifiers.new("bend", "SIMPLE_DEFORM")
    bend.deform_method, bend.deform_axis, bend.angle = "BEND", "X", np.pi / 2
    obj.modifiers.new("subsurf", "SUBSURF").levels = 1
    case = next(c for c in cases if c["mesh"] == "cyl_bend" and c["case"] == "mix_c")
    run_case(obj, case, "", tmp)
    check(obj.modifiers["subsurf"].show_viewport and obj.modifiers["subsurf"].show_render,
          "the Subdivision Surface modifier was not restored")

    # Render time: an animation render (Cycles, 2 tiny frames) updates the groups through the render
    # depsgraph; the shape key is keyed 0 at frame 1 and 1 at frame 2.
    clear_scene()
    obj = shape_keyed_object("sphere_scale", REF / "meshes" / "sphere_scale_rest.obj",
                             REF / "meshes" / "sphere_scale_deformed.obj")
    key = obj.data.shape_keys.key_blocks["Deform"]
    key.value = 0.0
    key.keyframe_insert("value", frame=1)
    key.value = 1.0
    key.keyframe_insert("value", frame=2)
    obj.data.tension_props.enabled = True
    scene = bpy.context.scene
    scene.frame_set(1)
    check(np.nanmax(group_weights(obj, "tension_compress", len(obj.data.vertices))) == 0.0,
          "frame 1 (shape key 0) has tension")
    modes = []
    at_frame_2 = []  # the groups as the render depsgraph's update left them at frame 2
    original = engine.update_object

    def spy(o, depsgraph, *a, **k):
        modes.append(depsgraph.mode)
        result = original(o, depsgraph, *a, **k)
        if depsgraph.mode == "RENDER" and depsgraph.scene.frame_current == 2:
            at_frame_2.append(group_weights(o, "tension_compress", len(o.data.vertices)))
        return result

    engine.update_object = spy
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.cycles.device = "CPU"
    scene.render.resolution_x = scene.render.resolution_y = 16
    scene.render.use_lock_interface = True
    scene.frame_start, scene.frame_end = 1, 2
    scene.render.filepath = str(tmp / "render_")
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    scene.collection.objects.link(cam)
    cam.location = (0, -5, 0)
    cam.rotation_euler = (np.pi / 2, 0, 0)
    scene.camera = cam
    bpy.ops.render.render(animation=True)
    engine.update_object = original
    check("RENDER" in modes, f"no update from the render depsgraph (modes seen: {modes})")
    # (After an animation render Blender goes back to the frame it started at, and the viewport
    # update puts frame 1's groups back: what frame 2 was rendered with is checked as it happened.)
    check(len(at_frame_2) > 0, "the render depsgraph never updated the groups at frame 2")
    rows = read_csv(REF / "outputs" / "sphere_scale__default.csv")
    if at_frame_2:
        check(np.nanmax(np.abs(at_frame_2[-1] - column(rows, "compress_weight"))) <= 1e-6,
              "while rendering frame 2 the groups did not hold frame 2's tension")

    bake_check(tmp)


def bake_check(tmp):
    """The Bake Wrinkle Maps button on ICT-FaceKit's neutral with a jawOpen shape key: the same maps as
    `furrow synth` on the jawOpen OBJ (up to the last bit Blender's shape-key blend can move)."""
    ict = shared_dir() / "data" / "ict-facekit" / "FaceXModel"
    neutral, jaw = ict / "generic_neutral_mesh.obj", ict / "jawOpen.obj"
    identity = tmp / "identity"
    run = subprocess.run([CLI, "make-fixture-identity", "--mesh", str(neutral), "--materials", "M_Face", "--size",
                          "256", "-o", str(identity), "--force"], capture_output=True, text=True)
    check(run.returncode == 0, f"make-fixture-identity failed: {run.stderr}")
    run = subprocess.run([CLI, "synth", "--identity", str(identity), "--expression", str(jaw), "-o",
                          str(tmp / "synth"), "--force"], capture_output=True, text=True)
    check(run.returncode == 0, f"furrow synth failed: {run.stderr}")
    if failures:
        return
    clear_scene()
    obj = shape_keyed_object("ict", neutral, jaw)
    obj.data.tension_props.enabled = True
    obj.furrow_identity_dir = str(identity)
    obj.furrow_wrinkle_output = str(tmp / "baked_{frame:04d}")
    bpy.context.view_layer.objects.active = obj
    bpy.context.scene.frame_set(1)
    result = bpy.ops.mesh.furrow_bake_wrinkle_maps()
    check(result == {"FINISHED"}, f"Bake Wrinkle Maps: {result}")
    baked = tmp / "baked_0001"
    print("furrow blender test: baked", sorted(p.name for p in baked.glob("*")) if baked.exists() else "nothing")
    furrow = engine.furrow_module()
    for name, space in (("albedo.png", furrow.ColorSpace.srgb), ("w_compress.png", furrow.ColorSpace.data),
                        ("w_expand.png", furrow.ColorSpace.data)):
        if not (baked / name).exists():
            check(False, f"Bake Wrinkle Maps did not write {name}")
            continue
        a = np.asarray(furrow.read_image(str(baked / name), space).pixels)
        b = np.asarray(furrow.read_image(str(tmp / "synth" / name), space).pixels)
        check(a.shape == b.shape, f"baked {name}: shape {a.shape}, furrow synth's {b.shape}")
        if a.shape == b.shape:
            diff = np.abs(a.astype(np.float64) - b)
            check(diff.max() <= 2.5 / 255 and np.mean(diff > 0.5 / 255) < 0.001,
                  f"baked {name} differs from furrow synth's (max {diff.max() * 255:.2f} levels)")
            if name == "w_compress.png":
                check(a.max() > 0.1, "baked w_compress is empty: jawOpen compresses the face")


try:
    main()
except Exception:
    traceback.print_exc()
    failures.append("exception")
print(f"furrow blender test: {'FAILED' if failures else 'OK'} ({len(failures)} failures)")
sys.stdout.flush()
os._exit(1 if failures else 0)
