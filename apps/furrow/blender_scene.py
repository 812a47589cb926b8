# furrow export-blender: rebuilds a furrow render's scene in Blender (Cycles) from the JSON that
# `furrow export-blender` embeds below. Run:
#   blender -b --factory-startup -P scene.py -- [--output F.exr] [--samples N] [--noise T] [--threads N] [--seed S]
# The mapping of every furrow setting to Blender's is in docs/render.md#blender.
import json
import math
import os
import sys
import time

import bpy
from mathutils import Matrix, Vector

CONFIG = json.loads(FURROW_CONFIG_JSON)


def arguments():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    out = {"output": os.path.join(CONFIG["folder"], "cycles.exr"), "samples": CONFIG["render"]["max_samples"],
           "noise": None, "threads": 0, "seed": CONFIG["render"]["seed"]}
    i = 0
    while i < len(argv):
        key = argv[i]
        if key in ("--output", "--samples", "--noise", "--threads", "--seed") and i + 1 < len(argv):
            value = argv[i + 1]
            out[key[2:]] = value if key == "--output" else (float(value) if key == "--noise" else int(value))
            i += 2
        else:
            raise SystemExit("scene.py: unknown argument " + key)
    return out


def furrow_to_blender():
    # furrow's world is Y up, +Z out of the face; Blender's is Z up: (x, y, z) -> (x, -z, y), what
    # Blender's OBJ importer does with forward -Z, up Y.
    return Matrix(((1, 0, 0, 0), (0, 0, -1, 0), (0, 1, 0, 0), (0, 0, 0, 1)))


def image(path, colorspace):
    img = bpy.data.images.load(path, check_existing=True)
    img.colorspace_settings.name = colorspace
    return img


def dielectric(m, spec):
    """furrow's smooth dielectric (the cornea): a sharp Glass BSDF for camera rays and the rays that
    only passed dielectrics since, a Transparent BSDF for shadow rays and for rays after a diffuse or
    glossy bounce, as furrow's path tracer passes them straight through (docs/render.md#eyes)."""
    nt = m.node_tree
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    glass = nt.nodes.new("ShaderNodeBsdfGlass")
    glass.distribution = "SHARP"
    glass.inputs["IOR"].default_value = spec["ior"]
    glass.inputs["Color"].default_value = (1, 1, 1, 1)
    clear = nt.nodes.new("ShaderNodeBsdfTransparent")
    path = nt.nodes.new("ShaderNodeLightPath")
    fac = path.outputs["Is Shadow Ray"]
    for depth in ("Diffuse Depth", "Glossy Depth"):
        seen = nt.nodes.new("ShaderNodeMath")
        seen.operation = "GREATER_THAN"
        seen.inputs[1].default_value = 0.5
        nt.links.new(path.outputs[depth], seen.inputs[0])
        either = nt.nodes.new("ShaderNodeMath")
        either.operation = "MAXIMUM"
        nt.links.new(fac, either.inputs[0])
        nt.links.new(seen.outputs["Value"], either.inputs[1])
        fac = either.outputs["Value"]
    mix = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(fac, mix.inputs["Fac"])
    nt.links.new(glass.outputs["BSDF"], mix.inputs[1])
    nt.links.new(clear.outputs["BSDF"], mix.inputs[2])
    nt.links.new(mix.outputs["Shader"], out.inputs["Surface"])
    return m


def material(spec):
    m = bpy.data.materials.new(spec["name"])
    m.use_nodes = True
    nt = m.node_tree
    nt.nodes.clear()
    if spec.get("transmissive"):
        return dielectric(m, spec)
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    mix = nt.nodes.new("ShaderNodeMixShader")
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Roughness"].default_value = 0.0  # Lambert
    glossy = nt.nodes.new("ShaderNodeBsdfGlossy")
    glossy.distribution = "GGX"
    glossy.inputs["Roughness"].default_value = spec["roughness"]  # Cycles squares it: alpha = r^2
    glossy.inputs["Color"].default_value = (1, 1, 1, 1)
    fresnel = nt.nodes.new("ShaderNodeFresnel")
    fresnel.inputs["IOR"].default_value = spec["ior"]
    weight = nt.nodes.new("ShaderNodeMath")
    weight.operation = "MULTIPLY"
    weight.inputs[1].default_value = spec["specular"]
    nt.links.new(fresnel.outputs["Fac"], weight.inputs[0])
    nt.links.new(weight.outputs["Value"], mix.inputs["Fac"])
    nt.links.new(diffuse.outputs["BSDF"], mix.inputs[1])
    nt.links.new(glossy.outputs["BSDF"], mix.inputs[2])
    nt.links.new(mix.outputs["Shader"], out.inputs["Surface"])
    if spec.get("albedo_map"):
        tex = nt.nodes.new("ShaderNodeTexImage")
        tex.image = image(spec["albedo_map"], "Linear")
        tex.interpolation = "Linear"
        tex.extension = "REPEAT"
        nt.links.new(tex.outputs["Color"], diffuse.inputs["Color"])
    else:
        diffuse.inputs["Color"].default_value = (*spec["albedo"], 1.0)
    if spec.get("bump"):
        # furrow's bump (docs/render.md#bump): the displacement bends the (undisplaced) shading normal
        height = nt.nodes.new("ShaderNodeTexImage")
        height.image = image(spec["bump"]["map"], "Non-Color")
        height.interpolation = "Linear"
        height.extension = "EXTEND"
        bump = nt.nodes.new("ShaderNodeBump")
        bump.inputs["Strength"].default_value = 1.0
        bump.inputs["Distance"].default_value = spec["bump"]["distance"]
        nt.links.new(height.outputs["Color"], bump.inputs["Height"])
        for node in (diffuse, glossy, fresnel):
            nt.links.new(bump.outputs["Normal"], node.inputs["Normal"])
    return m


def build():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    g = CONFIG["geometry"]
    bpy.ops.wm.obj_import(filepath=g["mesh"], forward_axis="NEGATIVE_Z", up_axis="Y")
    obj = bpy.context.selected_objects[0]
    mesh = obj.data
    # the displaced vertices, by index in the OBJ (before hidden faces go and renumber them)
    if g["mode"] == "modifiers" and g.get("displacement"):
        group = obj.vertex_groups.new(name="furrow displaced")
        group.add(g["displaced_vertices"], 1.0, "REPLACE")
    # materials: the imported slots carry the OBJ's usemtl names; give each furrow's node tree
    specs = {m["name"]: m for m in CONFIG["materials"]}
    for slot in obj.material_slots:
        name = slot.material.name if slot.material else ""
        base = name.split(".")[0]
        spec = specs.get(base)
        if spec is not None:
            slot.material = material(spec)
    # hidden materials: delete their faces (furrow leaves them out of the scene)
    hidden = {i for i, slot in enumerate(obj.material_slots)
              if slot.material is None or not specs.get(slot.material.name.split(".")[0], {"visible": True})["visible"]}
    if hidden:
        import bmesh
        bm = bmesh.new()
        bm.from_mesh(mesh)
        bmesh.ops.delete(bm, geom=[f for f in bm.faces if f.material_index in hidden], context="FACES")
        bm.to_mesh(mesh)
        bm.free()
    # smooth shading that keeps the OBJ's normals: Blender stores custom normals relative to each
    # corner's normal space, which the faces' smooth flags decide, so turning faces smooth after the
    # import would turn the normals with it (by 5 degrees on average, 26 at the 99th percentile);
    # read them, turn the faces smooth, set them again
    custom = None
    if mesh.has_custom_normals:
        mesh.calc_normals_split()
        custom = [0.0] * (3 * len(mesh.loops))
        mesh.loops.foreach_get("normal", custom)
    mesh.polygons.foreach_set("use_smooth", [True] * len(mesh.polygons))
    if custom is not None:
        mesh.normals_split_custom_set([custom[i:i + 3] for i in range(0, len(custom), 3)])
    if g["mode"] == "modifiers":
        sub = obj.modifiers.new("furrow subdivision", "SUBSURF")
        sub.subdivision_type = "CATMULL_CLARK"
        sub.levels = sub.render_levels = g["level"]
        sub.quality = 3
        sub.uv_smooth = "PRESERVE_BOUNDARIES"
        sub.boundary_smooth = "ALL"
        sub.use_limit_surface = True
        sub.use_creases = True
        if g.get("displacement"):
            tex = bpy.data.textures.new("furrow displacement", "IMAGE")
            tex.image = image(g["displacement"], "Non-Color")
            tex.extension = "EXTEND"
            tex.use_interpolation = True
            tex.filter_type = "BOX"
            tex.filter_size = 0.1
            disp = obj.modifiers.new("furrow displacement", "DISPLACE")
            disp.texture = tex
            disp.texture_coords = "UV"
            disp.direction = "NORMAL"
            disp.mid_level = g["mid_level"]
            disp.strength = g["scale"]
            disp.vertex_group = group.name
            if any(spec.get("bump") for spec in CONFIG["materials"]):
                # furrow's bump (docs/render.md#bump) bends the undisplaced surface's normals on the
                # displaced geometry; the Displace modifier leaves the displaced mesh's own. An
                # undisplaced twin (the same mesh and subdivision, hidden from the render) lends its
                # normals, corner by corner, through a Data Transfer modifier after the displacement
                twin = obj.copy()
                twin.name = "furrow undisplaced normals"
                for m in [m for m in twin.modifiers if m.type != "SUBSURF"]:
                    twin.modifiers.remove(m)
                scene.collection.objects.link(twin)
                twin.hide_render = True
                twin.hide_viewport = True
                mesh.use_auto_smooth = True  # custom normals need it; at 180 degrees every edge is smooth
                mesh.auto_smooth_angle = math.pi
                transfer = obj.modifiers.new("furrow undisplaced normals", "DATA_TRANSFER")
                transfer.object = twin
                transfer.use_object_transform = False
                transfer.use_loop_data = True
                transfer.data_types_loops = {"CUSTOM_NORMAL"}
                transfer.loop_mapping = "TOPOLOGY"
    # camera: furrow's (OpenCV) camera axes x right, y down, z forward; Blender's camera looks down -Z, y up
    cam = CONFIG["camera"]
    cam_data = bpy.data.cameras.new("furrow camera")
    cam_obj = bpy.data.objects.new("furrow camera", cam_data)
    scene.collection.objects.link(cam_obj)
    r = Matrix(cam["world_to_camera"]).to_3x3()
    t = Vector([row[3] for row in cam["world_to_camera"][:3]])
    center = -(r.transposed() @ t)
    flip = Matrix(((1, 0, 0), (0, -1, 0), (0, 0, -1)))
    rot = furrow_to_blender().to_3x3() @ r.transposed() @ flip
    cam_obj.matrix_world = Matrix.Translation(furrow_to_blender().to_3x3() @ center) @ rot.to_4x4()
    w, h = cam["resolution"]
    k = cam["K"]
    cam_data.sensor_fit = "HORIZONTAL"
    cam_data.sensor_width = 36.0
    cam_data.lens = k[0][0] * 36.0 / w
    cam_data.shift_x = (0.5 * w - k[0][2]) / max(w, h)
    cam_data.shift_y = (k[1][2] - 0.5 * h) / max(w, h)
    cam_data.clip_start = 0.01
    cam_data.clip_end = 1e5
    scene.camera = cam_obj
    scene.render.resolution_x = w
    scene.render.resolution_y = h
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1
    # environment: equirectangular, rotated about furrow's +Y = Blender's +Z
    env = CONFIG["environment"]
    world = bpy.data.worlds.new("furrow environment")
    scene.world = world
    world.use_nodes = True
    nt = world.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputWorld")
    bg = nt.nodes.new("ShaderNodeBackground")
    bg.inputs["Strength"].default_value = env["strength"]
    tex = nt.nodes.new("ShaderNodeTexEnvironment")
    tex.image = image(env["file"], "Linear")
    tex.interpolation = "Linear"
    tex.projection = "EQUIRECTANGULAR"
    coords = nt.nodes.new("ShaderNodeTexCoord")
    mapping = nt.nodes.new("ShaderNodeMapping")
    mapping.vector_type = "POINT"
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(env["rotation_deg"]))
    nt.links.new(coords.outputs["Generated"], mapping.inputs["Vector"])
    nt.links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
    nt.links.new(tex.outputs["Color"], bg.inputs["Color"])
    nt.links.new(bg.outputs["Background"], out.inputs["Surface"])
    # Cycles, set to furrow's integrator: box filter of one pixel, no clamping, no glossy blur,
    # the same bounce limit for every kind (transmission too: the cornea), no denoiser, linear EXR out
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    rr = CONFIG["render"]
    c.max_bounces = c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = rr["max_bounces"]
    c.volume_bounces = 0
    # the cornea's Transparent BSDF (shadow rays, rays after a bounce) passes them through
    c.transparent_max_bounces = 8
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    c.blur_glossy = 0.0
    c.caustics_reflective = True
    c.pixel_filter_type = "BOX"
    c.filter_width = 1.0
    c.use_denoising = False
    c.seed = rr["seed"]
    scene.render.film_transparent = rr["transparent_background"]
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.color_mode = "RGBA"
    return scene


def main():
    args = arguments()
    scene = build()
    c = scene.cycles
    c.samples = args["samples"]
    c.seed = args["seed"]
    if args["noise"] is None:
        c.use_adaptive_sampling = False
    else:
        c.use_adaptive_sampling = True
        c.adaptive_threshold = args["noise"]
    if args["threads"]:
        scene.render.threads_mode = "FIXED"
        scene.render.threads = args["threads"]
    scene.render.filepath = args["output"]
    start = time.time()
    bpy.ops.render.render(write_still=True)
    print("furrow-export: cycles %.3f s, %d samples, %s" % (time.time() - start, args["samples"], args["output"]))


# `blender -P scene.py` runs it as __main__; a script that loads it (runpy) gets build() and main()
if __name__ == "__main__":
    main()
