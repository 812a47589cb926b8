"""Renders a picture (default jawOpen_tension.png in the working folder) headlessly: ICT-FaceKit's neutral with a jawOpen shape
key, the furrow Tension add-on enabled (2 compression iterations), a material that shows the add-on's
tension_map colour attribute (red = compression, green = stretch) over grey, Cycles on the CPU.

    PYTHONPATH=<build>/python blender -b --factory-startup --python blender/examples/render_screenshot.py -- OUT.png
"""
import math
import os
import pathlib
import sys

import bpy
import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
shared = pathlib.Path(os.environ.get("FURROW_SHARED", HERE.parents[2] / "shared"))
ICT = shared / "data" / "ict-facekit" / "FaceXModel"
argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
out = argv[0] if argv else "jawOpen_tension.png"

bpy.ops.preferences.addon_enable(module="furrow_tension")
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)


def read_obj(path, with_faces=True):
    verts, faces = [], []
    for line in open(path):
        if line.startswith("v "):
            verts.append(tuple(float(x) for x in line.split()[1:4]))
        elif with_faces and line.startswith("f "):
            faces.append([int(c.split("/")[0]) - 1 for c in line.split()[1:]])
    return verts, faces


verts, faces = read_obj(ICT / "generic_neutral_mesh.obj")
me = bpy.data.meshes.new("ict")
me.from_pydata(verts, [], faces)
for p in me.polygons:
    p.use_smooth = True
obj = bpy.data.objects.new("ict", me)
bpy.context.scene.collection.objects.link(obj)
obj.rotation_euler = (math.pi / 2, 0, 0)  # ICT-FaceKit is Y up, +Z out of the face
obj.shape_key_add(name="Basis")
key = obj.shape_key_add(name="jawOpen")
jaw, _ = read_obj(ICT / "jawOpen.obj", with_faces=False)
key.data.foreach_set("co", np.asarray(jaw, dtype=np.float32).ravel())
key.value = 1.0
props = me.tension_props
props.compress_iterations = 2
props.enabled = True

mat = bpy.data.materials.new("tension")
mat.use_nodes = True
nt = mat.node_tree
bsdf = nt.nodes["Principled BSDF"]
attr = nt.nodes.new("ShaderNodeVertexColor")
attr.layer_name = "tension_map"
sep = nt.nodes.new("ShaderNodeSeparateColor")
nt.links.new(attr.outputs["Color"], sep.inputs["Color"])
skin = (0.35, 0.33, 0.32, 1)
mix_r = nt.nodes.new("ShaderNodeMixRGB")
mix_r.inputs["Color1"].default_value = skin
mix_r.inputs["Color2"].default_value = (0.9, 0.02, 0.02, 1)
mix_g = nt.nodes.new("ShaderNodeMixRGB")
mix_g.inputs["Color2"].default_value = (0.02, 0.8, 0.05, 1)
# The shader sees the bytes decoded to linear; x^(1/2.2) gives back about the weight.
for channel, mix in (("Red", mix_r), ("Green", mix_g)):
    pw = nt.nodes.new("ShaderNodeMath")
    pw.operation = "POWER"
    pw.inputs[1].default_value = 1 / 2.2
    nt.links.new(sep.outputs[channel], pw.inputs[0])
    gain = nt.nodes.new("ShaderNodeMath")  # weights of 0.4 and more show at full colour
    gain.operation = "MULTIPLY"
    gain.use_clamp = True
    gain.inputs[1].default_value = 2.5
    nt.links.new(pw.outputs[0], gain.inputs[0])
    nt.links.new(gain.outputs[0], mix.inputs["Fac"])
nt.links.new(mix_r.outputs["Color"], mix_g.inputs["Color1"])
nt.links.new(mix_g.outputs["Color"], bsdf.inputs["Base Color"])
bsdf.inputs["Roughness"].default_value = 0.6
me.materials.append(mat)

scene = bpy.context.scene
cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
scene.collection.objects.link(cam)
cam.location = (36, -60, 2)
cam.rotation_euler = (math.radians(86), 0, math.radians(31))
cam.data.lens = 60
scene.camera = cam
light = bpy.data.objects.new("key", bpy.data.lights.new("key", "SUN"))
light.data.energy = 1.6
light.rotation_euler = (math.radians(60), 0, math.radians(20))
scene.collection.objects.link(light)
scene.world = bpy.data.worlds.new("w")
scene.world.color = (0.25, 0.25, 0.27)
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 24
scene.cycles.use_denoising = False
scene.render.resolution_x, scene.render.resolution_y = 640, 640
scene.render.use_lock_interface = True
scene.render.filepath = out
scene.frame_set(1)  # the add-on writes the groups and the colour attribute
bpy.ops.render.render(write_still=True)
print("wrote", out)
sys.stdout.flush()
os._exit(0)
