"""Cross-check of texres experiment in Blender Cycles (independent renderer).

blender -b -P bench/quality_blender.py -- SCENE.gltf OUT.png W H SPP EX,EY,EZ TX,TY,TZ YFOV_DEG [ENV.exr]

Imports the glTF, places a camera at E looking at T (glTF's Y-up coordinates,
converted to Blender's Z-up), lights the scene with ENV (or a grey world),
and renders with Cycles on the CPU, seed 0, no denoising, the 'Standard'
view transform (plain sRGB), into an 8-bit PNG. Run it on the original and
on the baked scene and compare the two with texres compare.
"""
import sys

import numpy

numpy.bool = bool  # Blender 3.4's glTF importer still uses the removed alias
import bpy
from mathutils import Vector

argv = sys.argv[sys.argv.index("--") + 1:]
scene_path, out_path = argv[0], argv[1]
w, h, spp = int(argv[2]), int(argv[3]), int(argv[4])
eye = [float(x) for x in argv[5].split(",")]
target = [float(x) for x in argv[6].split(",")]
yfov = float(argv[7])
env = argv[8] if len(argv) > 8 else None

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=scene_path)
sc = bpy.context.scene


def to_blender(p):
    return Vector((p[0], -p[2], p[1]))


cam_data = bpy.data.cameras.new("texres")
cam_data.sensor_fit = "VERTICAL"
cam_data.angle_y = yfov * 3.141592653589793 / 180
cam_data.clip_start = 0.001
cam = bpy.data.objects.new("texres", cam_data)
sc.collection.objects.link(cam)
cam.location = to_blender(eye)
cam.rotation_mode = "QUATERNION"
cam.rotation_quaternion = (to_blender(target) - to_blender(eye)).to_track_quat("-Z", "Y")
sc.camera = cam

world = bpy.data.worlds.new("texres")
sc.world = world
world.use_nodes = True
nodes = world.node_tree.nodes
bg = nodes["Background"]
if env:
    tex = nodes.new("ShaderNodeTexEnvironment")
    tex.image = bpy.data.images.load(env)
    world.node_tree.links.new(tex.outputs["Color"], bg.inputs["Color"])
else:
    bg.inputs["Color"].default_value = (0.6, 0.6, 0.6, 1)

sc.render.engine = "CYCLES"
sc.cycles.device = "CPU"
sc.cycles.samples = spp
sc.cycles.use_denoising = False
sc.cycles.seed = 0
sc.cycles.use_adaptive_sampling = False
sc.render.resolution_x, sc.render.resolution_y = w, h
sc.render.resolution_percentage = 100
sc.view_settings.view_transform = "Standard"
sc.view_settings.look = "None"
sc.render.image_settings.file_format = "PNG"
sc.render.image_settings.color_mode = "RGB"
sc.render.image_settings.color_depth = "8"
sc.render.filepath = out_path
bpy.ops.render.render(write_still=True)
