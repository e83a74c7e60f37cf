#!/usr/bin/env python3
"""Scenes for calibrating the kinds no shared scene maps (docs/estimate.md,
"Sensitivities"): clearcoat roughness and normal, sheen colour and roughness,
specular and specular colour. Each is a shared scene with one material given
that kind's texture, made from a map of the scene that already varies there:

  ToyCarCoat   ToyCar's car paint: clearcoatRoughnessTexture from its
               occlusion-roughness-metallic map (G) at clearcoatRoughnessFactor
               0.5, clearcoatNormalTexture from its normal map
  ToyCarSheen  ToyCar's fabric: sheenColorTexture from its base colour
               (sheenColorFactor 1), sheenRoughnessTexture an RGBA copy whose
               alpha is that base colour's luminance
  ToyCarSpecular ToyCar's car paint: specularColorTexture from its base
               colour, specularTexture an RGBA copy whose alpha is the base
               colour's luminance stretched to 0..255

and ToyCarCoatSun, ToyCarSheenSun and ToyCarSpecularSun, the same under Showroom's key light
(a sun), as delta lights show a roughness or a specular map more than a sky.

A kind's texture is a file of its own (a link, or the RGBA copy), so that
calibrate_cycles.sh, which holds every other kind's textures at their size,
cuts it alone. Written under OUT/scenes/NAME/ (bench/calibrate_cycles.sh takes
OUT as its SHARED); the shared scenes are only read.

  bench/calibration_scenes.py [SHARED] [OUT]
"""
import json
import os
import sys

import numpy as np
from PIL import Image

SHARED = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "../shared")
OUT = os.path.abspath(sys.argv[2] if len(sys.argv) > 2 else "/tmp/texres-calibration")


def scene(name):
    src = os.path.join(SHARED, "scenes", name, "glTF")
    gltf = [f for f in os.listdir(src) if f.endswith(".gltf")][0]
    with open(os.path.join(src, gltf)) as f:
        return src, gltf, json.load(f)


def write(name, src, gltf, doc, extra):
    """The scene under OUT/scenes/NAME: every file of src linked, the new
    images (name -> PIL image or a file of src to link) added, doc written."""
    dst = os.path.join(OUT, "scenes", name)
    os.makedirs(dst, exist_ok=True)
    for f in os.listdir(src):
        if f != gltf and not os.path.exists(os.path.join(dst, f)):
            os.symlink(os.path.join(src, f), os.path.join(dst, f))
    for f, img in extra.items():
        p = os.path.join(dst, f)
        if os.path.lexists(p):
            os.remove(p)
        if isinstance(img, str):
            os.symlink(os.path.join(src, img), p)
        else:
            img.save(p)
    with open(os.path.join(dst, name + ".gltf"), "w") as f:
        json.dump(doc, f, indent=1)


def add_texture(doc, uri, like):
    """A new image and texture (sampler as texture `like`'s): its index."""
    doc["images"].append({"uri": uri})
    t = dict(doc["textures"][like])
    t["source"] = len(doc["images"]) - 1
    t.pop("name", None)
    doc["textures"].append(t)
    return len(doc["textures"]) - 1


def material(doc, name):
    return next(m for m in doc["materials"] if m.get("name") == name)


def with_alpha(path, stretch=False):
    """path's RGB with its luminance as alpha (stretched to 0..255)."""
    rgb = Image.open(path).convert("RGB")
    lum = np.asarray(rgb.convert("L"), dtype=np.float64)
    if stretch and lum.max() > lum.min():
        lum = (lum - lum.min()) * 255.0 / (lum.max() - lum.min())
    a = Image.fromarray(np.clip(np.rint(lum), 0, 255).astype(np.uint8))
    return Image.merge("RGBA", (*rgb.split(), a))


def uses(doc, extension):
    used = doc.setdefault("extensionsUsed", [])
    if extension not in used:
        used.append(extension)


def with_sun(doc):
    """doc with Showroom's key light (a directional light of intensity 3, the
    same rotation) added to its scene: the lit case of a kind's sensitivity."""
    doc.setdefault("extensions", {})["KHR_lights_punctual"] = {"lights": [{"type": "directional", "intensity": 3}]}
    uses(doc, "KHR_lights_punctual")
    doc["nodes"].append({"name": "Key Light",
                         "rotation": [-0.13959079166529637, -0.6590063691119785, -0.12632793024247307, 0.7281938412213848],
                         "extensions": {"KHR_lights_punctual": {"light": 0}}})
    doc["scenes"][doc.get("scene", 0)]["nodes"].append(len(doc["nodes"]) - 1)
    return doc


def image_uri(doc, texture):
    return doc["images"][doc["textures"][texture]["source"]]["uri"]


def write_both(name, src, gltf, doc, extra):
    """NAME as it is, and NAMESun under Showroom's sun."""
    write(name, src, gltf, doc, extra)
    write(name + "Sun", src, gltf, with_sun(doc), extra)


# ToyCar's car paint: a rough and bumpy coat
src, gltf, doc = scene("ToyCar")
car = material(doc, "ToyCar")
orm = car["pbrMetallicRoughness"]["metallicRoughnessTexture"]["index"]
nrm = car["normalTexture"]["index"]
cc = car["extensions"]["KHR_materials_clearcoat"]
cc["clearcoatRoughnessFactor"] = 0.5
cc["clearcoatRoughnessTexture"] = {"index": add_texture(doc, "cc_roughness.png", orm)}
cc["clearcoatNormalTexture"] = {"index": add_texture(doc, "cc_normal.png", nrm)}
write_both("ToyCarCoat", src, gltf, doc, {"cc_roughness.png": image_uri(doc, orm), "cc_normal.png": image_uri(doc, nrm)})

# ToyCar's fabric: a patterned sheen
src, gltf, doc = scene("ToyCar")
fab = material(doc, "Fabric")
bc = fab["pbrMetallicRoughness"]["baseColorTexture"]["index"]
bc_uri = image_uri(doc, bc)
sh = fab["extensions"]["KHR_materials_sheen"]
sh["sheenColorFactor"] = [1, 1, 1]
sh["sheenRoughnessFactor"] = 1
sh["sheenColorTexture"] = {"index": add_texture(doc, "sheen_color.png", bc)}
sh["sheenRoughnessTexture"] = {"index": add_texture(doc, "sheen_roughness.png", bc)}
write_both("ToyCarSheen", src, gltf, doc,
           {"sheen_color.png": bc_uri, "sheen_roughness.png": with_alpha(os.path.join(src, bc_uri))})

# ToyCar's car paint: a specular strength and colour that follow its livery
src, gltf, doc = scene("ToyCar")
car = material(doc, "ToyCar")
bc = car["pbrMetallicRoughness"]["baseColorTexture"]["index"]
bc_uri = image_uri(doc, bc)
car["extensions"]["KHR_materials_specular"] = {
    "specularTexture": {"index": add_texture(doc, "spec_strength.png", bc)},
    "specularColorTexture": {"index": add_texture(doc, "spec_color.png", bc)},
}
uses(doc, "KHR_materials_specular")
write_both("ToyCarSpecular", src, gltf, doc,
           {"spec_strength.png": with_alpha(os.path.join(src, bc_uri), stretch=True), "spec_color.png": bc_uri})
print(OUT)
