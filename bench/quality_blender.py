"""Cross-check of texres experiment in Blender Cycles (independent renderer).

blender -b -P bench/quality_blender.py -- SCENE.gltf OUT.png W H SPP EX,EY,EZ TX,TY,TZ YFOV_DEG [ENV.exr]

Imports the glTF, places a camera at E looking at T (glTF's Y-up coordinates,
converted to Blender's Z-up), lights the scene with ENV (or a grey world) and
the scene's own lights (in texres render's units, below),
and renders with Cycles on the CPU, seed 0, no denoising, the 'Standard'
view transform (plain sRGB), into an 8-bit PNG; the same render's diffuse-colour
pass (the base colour the camera paths see, less metal and transmission, as
Cycles' DiffCol) into OUT-diffcol.png, sRGB-encoded the same way. Run it on the original and
on the baked scene and compare the two with texres compare.
"""
import os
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
# Punctual lights in glTF's numbers as radiometric ones, as texres render reads
# them (a directional light of intensity 3 gives an irradiance of 3, like
# Blender's sun of strength 3). The importer's default, 'SPEC', divides them by
# 683 lm/W, which makes Showroom's sun of 3 a 230th of the grey world below.
bpy.ops.import_scene.gltf(filepath=scene_path, convert_lighting_mode="COMPAT")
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
# the diffuse-colour pass beside the full render, through the compositor
sc.view_layers[0].use_pass_diffuse_color = True
sc.use_nodes = True
tree = sc.node_tree
for n in list(tree.nodes):
    tree.nodes.remove(n)
layers = tree.nodes.new("CompositorNodeRLayers")
tree.links.new(layers.outputs["Image"], tree.nodes.new("CompositorNodeComposite").inputs["Image"])
diffcol = tree.nodes.new("CompositorNodeOutputFile")
diffcol.base_path = os.path.dirname(os.path.abspath(out_path))
diffcol.format.file_format = "PNG"
diffcol.format.color_mode = "RGB"
diffcol.format.color_depth = "8"
stem = os.path.splitext(os.path.basename(out_path))[0] + "-diffcol"
diffcol.file_slots[0].path = stem + "#"
tree.links.new(layers.outputs["DiffCol"], diffcol.inputs[0])
bpy.ops.render.render(write_still=True)
written = os.path.join(diffcol.base_path, "%s%d.png" % (stem, sc.frame_current))
os.replace(written, os.path.join(diffcol.base_path, stem + ".png"))
