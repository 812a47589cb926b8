"""The add-on's work, kept apart from the UI: read a Blender mesh into numpy, evaluate tension through
the furrow module, write the vertex groups and the colour attribute, bake wrinkle maps.

Everything that crosses into furrow is a C-contiguous float32 numpy array filled with foreach_get, so
the C++ side reads Blender's coordinates in place (no per-vertex Python).
"""
import os
import sys

import bpy
import numpy as np

STRETCH_GROUP = "tension_stretch"
COMPRESS_GROUP = "tension_compress"
COLOR_ATTRIBUTE = "tension_map"
SKIP_SUFFIX = "SKIPTENSION"

# Modifiers that change the vertex count or order ("generate" modifiers): suspended while the
# deformed positions are read, as the published add-on does.
GENERATIVE = {
    "ARRAY", "BEVEL", "BOOLEAN", "BUILD", "DECIMATE", "EDGE_SPLIT", "NODES", "MASK", "MIRROR", "MULTIRES",
    "REMESH", "SCREW", "SKIN", "SOLIDIFY", "SUBSURF", "TRIANGULATE", "VOLUME_TO_MESH", "WELD", "WIREFRAME",
    "MESH_TO_VOLUME",
}

_furrow = None
_import_error = ""


def furrow_module(module_path=""):
    """The furrow module, imported once: from `module_path` (the add-on preference) when given, else from
    sys.path (PYTHONPATH, or an install into site-packages). None with import_error() set on failure."""
    global _furrow, _import_error
    if _furrow is not None:
        return _furrow
    if module_path:
        path = bpy.path.abspath(module_path)
        if path not in sys.path:
            sys.path.insert(0, path)
    try:
        import furrow  # noqa: PLC0415
    except ImportError as e:
        _import_error = (f"cannot import the furrow module ({e}); set its folder in the add-on's preferences "
                         "(the build's python/ folder) or PYTHONPATH, or install it (docs/blender.md)")
        return None
    _furrow = furrow
    _import_error = ""
    return _furrow


def import_error():
    return _import_error


def suspended_modifiers(obj):
    """The modifiers the published add-on switches off while it reads the deformed mesh: generative ones,
    those driven by the tension groups (no feedback), and those whose name ends in SKIPTENSION."""
    out = []
    for mod in obj.modifiers:
        if not (mod.show_viewport or mod.show_render):
            continue
        group = getattr(mod, "vertex_group", "")
        if mod.type in GENERATIVE or group in (STRETCH_GROUP, COMPRESS_GROUP) or mod.name.endswith(SKIP_SUFFIX):
            out.append(mod)
    return out


class ObjectState:
    """What is kept per object between frames: the evaluator (topology precomputed once), the mask, and
    what was last written (so unchanged weights are not written again)."""

    def __init__(self):
        self.signature = None
        self.rest = None
        self.loop_vertices = None
        self.evaluator = None
        self.options_key = None
        self.mask_key = None
        self.mask = None            # int32 vertex indices, or None for every vertex
        self.result = None          # the TensionResult reused frame after frame
        self.last_positions = None
        self.written = {}           # group name -> float32 weights last written (per vertex)
        self.saved_modifiers = []   # (modifier name, show_viewport, show_render)


_states = {}


def state_of(obj):
    key = obj.as_pointer()
    s = _states.get(key)
    if s is None:
        s = _states[key] = ObjectState()
    return s


def forget_all():
    _states.clear()


def mesh_arrays(mesh):
    """Rest positions (#V, 3) float32 and the topology as furrow wants it (face_offsets, face_vertices)."""
    nv, nl, npoly = len(mesh.vertices), len(mesh.loops), len(mesh.polygons)
    rest = np.empty(nv * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", rest)
    loop_vertices = np.empty(nl, dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", loop_vertices)
    starts = np.empty(npoly, dtype=np.int32)
    totals = np.empty(npoly, dtype=np.int32)
    mesh.polygons.foreach_get("loop_start", starts)
    mesh.polygons.foreach_get("loop_total", totals)
    if npoly and np.array_equal(starts[1:], (starts + totals)[:-1]) and starts[0] == 0:
        offsets = np.concatenate([starts, [nl]]).astype(np.int32)
        face_vertices = loop_vertices
    else:  # polygons not stored in loop order: gather them
        offsets = np.concatenate([[0], np.cumsum(totals)]).astype(np.int32)
        face_vertices = np.concatenate([loop_vertices[s:s + t] for s, t in zip(starts, totals)]) if npoly else loop_vertices
    return rest.reshape(nv, 3), offsets, face_vertices, loop_vertices


def mask_vertices(obj, name):
    """Vertices in the vertex group `name`, whatever their weight (the add-on's rule), or None when no
    group has that name (every vertex)."""
    vg = obj.vertex_groups.get(name) if name else None
    if vg is None:
        return None
    gi = vg.index
    out = [v.index for v in obj.data.vertices if any(g.group == gi for g in v.groups)]
    return np.array(out, dtype=np.int32)


def options_for(props, furrow):
    # The panel shows the published add-on's bias; furrow follows the paper's sign: b = -bias.
    return furrow.TensionOptions(strength=props.strength, bias=-props.bias,
                                 stretch_iterations=props.stretch_iterations,
                                 compress_iterations=props.compress_iterations)


def deformed_positions(obj, depsgraph, nv):
    """The depsgraph-evaluated positions (shape keys and modifiers, object-local), (#V, 3) float32, or None
    when the evaluated mesh has another vertex count (a generative modifier that is not suspended)."""
    ev = obj.evaluated_get(depsgraph)
    me = ev.data if ev.type == "MESH" else None
    if me is None or len(me.vertices) != nv:
        return None
    out = np.empty(nv * 3, dtype=np.float32)
    me.vertices.foreach_get("co", out)
    return out.reshape(nv, 3)


def _write_group(obj, name, weights, members, state):
    """Weights of `members` (int32 indices) into the vertex group `name`; only the ones that changed since
    the last write of this group, equal values in one call each for 0 and 1."""
    vg = obj.vertex_groups.get(name)
    previous = state.written.get(name)
    if vg is None:
        vg = obj.vertex_groups.new(name=name)
        previous = None
    w = weights[members]
    if previous is not None and previous.shape == weights.shape:
        changed = previous[members] != w
        idx, w = members[changed], w[changed]
    else:
        idx = members
    add = vg.add
    for value in (0.0, 1.0):
        sel = w == value
        if sel.any():
            add(idx[sel].tolist(), value, "REPLACE")
    other = (w != 0.0) & (w != 1.0)
    for i, x in zip(idx[other].tolist(), w[other].tolist()):
        add((i,), x, "REPLACE")
    state.written[name] = weights.copy()


def _write_colors(mesh, result, in_mask, loop_vertices):
    """The colour attribute: (w_compress, w_stretch, 0, 1) on every corner of a masked vertex, (0, 0, 0, 0)
    outside the mask; BYTE_COLOR on the face corners as the published add-on stores it."""
    attr = mesh.color_attributes.get(COLOR_ATTRIBUTE)
    if attr is not None and (attr.domain != "CORNER" or attr.data_type != "BYTE_COLOR"):
        mesh.color_attributes.remove(attr)
        attr = None
    if attr is None:
        attr = mesh.color_attributes.new(COLOR_ATTRIBUTE, "BYTE_COLOR", "CORNER")
    per_vertex = np.zeros((len(in_mask), 4), dtype=np.float32)
    per_vertex[:, 0] = result.w_compress
    per_vertex[:, 1] = result.w_stretch
    per_vertex[:, 3] = 1.0
    per_vertex[~in_mask] = 0.0
    # color_srgb stores the values as they are (byte = value * 255), as the add-on's vertex colours do.
    attr.data.foreach_set("color_srgb", per_vertex[loop_vertices].ravel())


def update_object(obj, depsgraph, module_path="", force=False):
    """Evaluates and writes the tension of one enabled mesh object. Returns a short status string."""
    furrow = furrow_module(module_path)
    if furrow is None:
        return import_error()
    mesh = obj.data
    props = mesh.tension_props
    state = state_of(obj)
    nv = len(mesh.vertices)
    # The topology is read again when the counts change (or on Update); the rest positions (the mesh
    # datablock's own coordinates, the basis for shape keys) are compared every frame.
    signature = (mesh.as_pointer(), nv, len(mesh.loops), len(mesh.polygons))
    rest = np.empty(nv * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", rest)
    rest = rest.reshape(nv, 3)
    if (force or state.signature != signature or state.evaluator is None or not np.array_equal(state.rest, rest)):
        rest, offsets, face_vertices, loop_vertices = mesh_arrays(mesh)
        rest_mesh = furrow.Mesh(rest, offsets, face_vertices)
        state.evaluator = furrow.TensionEvaluator(rest_mesh)
        state.signature, state.rest, state.loop_vertices = signature, rest, loop_vertices
        state.options_key = state.mask_key = None
        state.result = furrow.TensionResult()
        state.last_positions = None
        state.written = {}
    mask_key = (props.vertex_mask, obj.vertex_groups.get(props.vertex_mask) is not None)
    if force or mask_key != state.mask_key:
        state.mask = mask_vertices(obj, props.vertex_mask)
        state.mask_key = mask_key
        state.options_key = None
    options_key = (props.strength, props.bias, props.stretch_iterations, props.compress_iterations, mask_key)
    options_changed = options_key != state.options_key
    if options_changed:
        options = options_for(props, furrow)
        if state.mask is not None:
            options.vertex_mask = state.mask
        state.evaluator.set_options(options)
        state.options_key = options_key
    deformed = deformed_positions(obj, depsgraph, nv)
    if deformed is None:
        return "the evaluated mesh has another vertex count (a generative modifier): update on frame change"
    if (not force and not options_changed and state.last_positions is not None
            and np.array_equal(state.last_positions, deformed)):
        return "unchanged"
    result = state.evaluator.evaluate(deformed, out=state.result)
    state.last_positions = deformed
    in_mask = result.in_mask
    members = np.arange(nv, dtype=np.int32) if state.mask is None else np.flatnonzero(in_mask).astype(np.int32)
    _write_group(obj, STRETCH_GROUP, result.w_stretch, members, state)
    _write_group(obj, COMPRESS_GROUP, result.w_compress, members, state)
    _write_colors(mesh, result, in_mask, state.loop_vertices)
    mesh.update()
    return "updated"


def suspend(obj):
    """Switches the suspended modifiers off (frame_change_pre), remembering how they were."""
    state = state_of(obj)
    if state.saved_modifiers:
        return
    for mod in suspended_modifiers(obj):
        state.saved_modifiers.append((mod.name, mod.show_viewport, mod.show_render))
        mod.show_viewport = False
        mod.show_render = False


def restore(obj):
    """Puts the suspended modifiers back (frame_change_post, after the tension was read)."""
    state = state_of(obj)
    for name, viewport, render in state.saved_modifiers:
        mod = obj.modifiers.get(name)
        if mod is not None:
            mod.show_viewport, mod.show_render = viewport, render
    state.saved_modifiers = []


def bake_wrinkle_maps(obj, depsgraph, identity_dir, output_dir, module_path=""):
    """The current frame's wrinkle maps of `obj` through furrow's synthesis: the identity directory gives
    the neutral mesh (the rest), its UV layout and the six maps; the object's evaluated mesh is the
    expression. Writes albedo.png (sRGB), displacement.exr, w_compress.png, w_expand.png into output_dir
    and returns their paths."""
    furrow = furrow_module(module_path)
    if furrow is None:
        raise RuntimeError(import_error())
    identity = furrow.load_identity(bpy.path.abspath(identity_dir))
    props = obj.data.tension_props
    nv = identity.neutral.vertex_count()
    if nv != len(obj.data.vertices):
        raise ValueError(f"the identity's neutral mesh has {nv} vertices; {obj.name} has {len(obj.data.vertices)}")
    deformed = deformed_positions(obj, depsgraph, nv)
    if deformed is None:
        raise ValueError(f"the evaluated mesh of {obj.name} has another vertex count (disable generative modifiers)")
    options = furrow.SynthesisOptions(tension=options_for(props, furrow),
                                      texels=furrow.TexelMapOptions(materials=identity.uv_materials))
    synth = furrow.WrinkleSynthesizer(identity.neutral, identity.maps, options)
    frame = synth.synthesize(deformed)
    out = bpy.path.abspath(output_dir)
    os.makedirs(out, exist_ok=True)
    allow = furrow.Overwrite.allow
    paths = {k: os.path.join(out, k) for k in ("albedo.png", "displacement.exr", "w_compress.png", "w_expand.png")}
    albedo = furrow.to_srgb(frame.albedo)
    furrow.write_image(paths["albedo.png"], albedo, identity.albedo_format if identity.albedo_format in (
        furrow.PixelFormat.uint8, furrow.PixelFormat.uint16) else furrow.PixelFormat.uint16, allow)
    furrow.write_image(paths["displacement.exr"], frame.displacement, furrow.PixelFormat.float32, allow)
    furrow.write_image(paths["w_compress.png"], frame.w_compress, furrow.PixelFormat.uint8, allow)
    furrow.write_image(paths["w_expand.png"], frame.w_expand, furrow.PixelFormat.uint8, allow)
    return paths
