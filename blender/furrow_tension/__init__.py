"""furrow Tension: live mesh tension in Blender through furrow's C++ module (docs/blender.md).

The published "Mesh Tension" add-on (Chirag Raman, after Steve Miller; MIT) computes per-vertex tension in
Python; this add-on has its panel, its parameters (strength, bias, stretch and compression iterations,
vertex mask, always update), its outputs (vertex groups tension_stretch / tension_compress and the
tension_map colour attribute) and its property names (mesh.tension_props), so files made with it keep
their settings, and computes them with furrow's TensionEvaluator: the same values, hundreds of times
faster. It updates on frame change (viewport playback and rendering), on depsgraph updates with
"Always Update", and bakes the current frame's wrinkle maps through furrow's synthesis.
"""

bl_info = {
    "name": "furrow Tension",
    "author": "furrow contributors",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Object Data > Tension Maps",
    "description": "Live mesh tension (vertex groups and a colour attribute) and wrinkle-map baking through furrow",
    "doc_url": "https://github.com/furrow/furrow/blob/main/docs/blender.md",
    "category": "Mesh",
}

import bpy
from bpy.app.handlers import persistent

from . import engine


def _prefs():
    addon = bpy.context.preferences.addons.get(__package__)
    return addon.preferences if addon else None


def module_path():
    p = _prefs()
    return p.module_path if p else ""


class FurrowTensionPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    module_path: bpy.props.StringProperty(
        name="furrow module folder",
        description="Folder holding furrow.cpython-*.so (a build's python/ folder); empty: PYTHONPATH or site-packages",
        subtype="DIR_PATH", default="")

    def draw(self, context):
        col = self.layout.column()
        col.prop(self, "module_path")
        mod = engine.furrow_module(self.module_path)
        col.label(text=f"furrow {mod.__version__} loaded" if mod else engine.import_error(),
                  icon="CHECKMARK" if mod else "ERROR")


def _tag(self, context):
    # A parameter changed: recompute now (the viewport's depsgraph), as the published add-on does.
    obj = context.object if context else None
    if obj is not None and obj.type == "MESH" and obj.data.tension_props.enabled:
        try:
            engine.update_object(obj, context.evaluated_depsgraph_get(), module_path())
        except Exception as e:  # never break the UI from a property callback
            print("furrow tension:", e)


class TensionProps(bpy.types.PropertyGroup):
    """The published add-on's parameters, with its names, defaults and soft ranges. Bias has the add-on's
    sign (weights clamp(strength*t - bias)); furrow's own bias is its negative."""
    enabled: bpy.props.BoolProperty(name="Enabled", default=False, update=_tag,
                                    description="Compute tension maps for this mesh")
    strength: bpy.props.FloatProperty(name="Strength", default=1.0, soft_min=-5.0, soft_max=5.0, update=_tag)
    bias: bpy.props.FloatProperty(name="Bias", default=0.0, soft_min=-1.0, soft_max=1.0, update=_tag)
    stretch_iterations: bpy.props.IntProperty(name="Stretch Iterations", default=0, soft_min=-4, soft_max=4,
                                              update=_tag,
                                              description="> 0 spreads the stretch map, < 0 shrinks it")
    compress_iterations: bpy.props.IntProperty(name="Compress Iterations", default=0, soft_min=-4, soft_max=4,
                                               update=_tag,
                                               description="> 0 spreads the compression map, < 0 shrinks it")
    vertex_mask: bpy.props.StringProperty(name="Vertex Mask", default="", update=_tag,
                                          description="Vertex group of the vertices that take part (empty: all)")
    always_update: bpy.props.BoolProperty(name="Always Update", default=False,
                                          description="Also update on every scene change, not only on frame change")


class MESH_OT_furrow_tension_update(bpy.types.Operator):
    """Recompute the tension maps of the active mesh now (re-reads the vertex mask and the topology)"""
    bl_idname = "mesh.furrow_tension_update"
    bl_label = "Update Tension"

    @classmethod
    def poll(cls, context):
        return context.object is not None and context.object.type == "MESH"

    def execute(self, context):
        obj = context.object
        engine.suspend(obj)
        context.view_layer.update()
        try:
            status = engine.update_object(obj, context.evaluated_depsgraph_get(), module_path(), force=True)
        finally:
            engine.restore(obj)
        self.report({"INFO"}, "furrow tension: " + status)
        return {"FINISHED"}


class MESH_OT_furrow_bake_wrinkle_maps(bpy.types.Operator):
    """Bake the current frame's wrinkle maps (albedo, displacement, weights) through furrow's synthesis"""
    bl_idname = "mesh.furrow_bake_wrinkle_maps"
    bl_label = "Bake Wrinkle Maps"

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == "MESH" and bool(obj.furrow_identity_dir)

    def execute(self, context):
        obj = context.object
        out = obj.furrow_wrinkle_output or "//wrinkles_{frame:04d}"
        out = out.replace("{frame:04d}", f"{context.scene.frame_current:04d}")
        try:
            paths = engine.bake_wrinkle_maps(obj, context.evaluated_depsgraph_get(), obj.furrow_identity_dir, out,
                                             module_path())
        except Exception as e:
            self.report({"ERROR"}, f"furrow: {e}")
            return {"CANCELLED"}
        for path in paths.values():  # show them in Blender (reloaded if already loaded)
            img = bpy.data.images.load(path, check_existing=True)
            img.reload()
        self.report({"INFO"}, "furrow: wrote " + ", ".join(paths))
        return {"FINISHED"}


class DATA_PT_furrow_tension(bpy.types.Panel):
    """The published add-on's panel, in the same place."""
    bl_label = "Tension Maps"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "data"

    @classmethod
    def poll(cls, context):
        return context.object is not None and context.object.type == "MESH"

    def draw_header(self, context):
        self.layout.prop(context.object.data.tension_props, "enabled", text="")

    def draw(self, context):
        obj = context.object
        props = obj.data.tension_props
        layout = self.layout
        layout.active = props.enabled
        col = layout.column()
        col.prop(props, "strength")
        col.prop(props, "bias")
        col.prop(props, "stretch_iterations")
        col.prop(props, "compress_iterations")
        col.prop_search(props, "vertex_mask", obj, "vertex_groups")
        col.prop(props, "always_update")
        col.operator(MESH_OT_furrow_tension_update.bl_idname, icon="FILE_REFRESH")
        if engine.furrow_module(module_path()) is None:
            col.label(text=engine.import_error(), icon="ERROR")
        box = layout.box()
        box.label(text="Wrinkle maps (furrow synthesis)")
        box.prop(obj, "furrow_identity_dir")
        box.prop(obj, "furrow_wrinkle_output")
        box.operator(MESH_OT_furrow_bake_wrinkle_maps.bl_idname, icon="RENDER_STILL")


def _enabled_objects(scene):
    for obj in scene.objects:
        if obj.type == "MESH" and obj.data.tension_props.enabled:
            yield obj


@persistent
def frame_change_pre(scene, depsgraph=None):
    for obj in _enabled_objects(scene):
        engine.suspend(obj)


_busy = False


@persistent
def frame_change_post(scene, depsgraph=None):
    """After the depsgraph evaluated the new frame (viewport or render: the depsgraph passed here is the
    one being shown or rendered), read each enabled mesh's deformed positions, write the outputs, and put
    the suspended modifiers back; Blender then re-evaluates the objects with the new weights."""
    global _busy
    if _busy:
        return
    _busy = True
    try:
        if depsgraph is None:
            depsgraph = bpy.context.evaluated_depsgraph_get()
        path = module_path()
        for obj in _enabled_objects(scene):
            try:
                engine.update_object(obj, depsgraph, path)
            except Exception as e:
                print(f"furrow tension: {obj.name}: {e}")
            finally:
                engine.restore(obj)
    finally:
        _busy = False


@persistent
def depsgraph_update_post(scene, depsgraph):
    """With Always Update: recompute meshes whose geometry changed (shape-key sliders, edits, drivers).
    Our own writes also arrive here; update_object skips them (same positions and options)."""
    global _busy
    if _busy:
        return
    objs = [o for o in _enabled_objects(scene) if o.data.tension_props.always_update]
    if not objs:
        return
    changed = {u.id.original for u in depsgraph.updates if u.is_updated_geometry}
    _busy = True
    try:
        for obj in objs:
            if obj in changed or obj.data in changed:
                try:
                    engine.update_object(obj, depsgraph, module_path())
                except Exception as e:
                    print(f"furrow tension: {obj.name}: {e}")
    finally:
        _busy = False


@persistent
def load_post(*_args):
    engine.forget_all()


classes = (FurrowTensionPreferences, TensionProps, MESH_OT_furrow_tension_update, MESH_OT_furrow_bake_wrinkle_maps,
           DATA_PT_furrow_tension)
handlers = (("frame_change_pre", frame_change_pre), ("frame_change_post", frame_change_post),
            ("depsgraph_update_post", depsgraph_update_post), ("load_post", load_post))


def register():
    for c in classes:
        bpy.utils.register_class(c)
    bpy.types.Mesh.tension_props = bpy.props.PointerProperty(type=TensionProps)
    bpy.types.Object.furrow_identity_dir = bpy.props.StringProperty(
        name="Identity", subtype="DIR_PATH", default="",
        description="furrow identity directory (identity.json): neutral mesh, UV layout and the six wrinkle maps")
    bpy.types.Object.furrow_wrinkle_output = bpy.props.StringProperty(
        name="Output", subtype="DIR_PATH", default="//wrinkles_{frame:04d}",
        description="Folder for the baked maps ({frame:04d} becomes the frame number)")
    for name, fn in handlers:
        lst = getattr(bpy.app.handlers, name)
        if fn not in lst:
            lst.append(fn)


def unregister():
    for name, fn in handlers:
        lst = getattr(bpy.app.handlers, name)
        if fn in lst:
            lst.remove(fn)
    del bpy.types.Object.furrow_wrinkle_output
    del bpy.types.Object.furrow_identity_dir
    del bpy.types.Mesh.tension_props
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
    engine.forget_all()
