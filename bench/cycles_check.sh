#!/bin/sh
# Cycles cross-check (bench/README.md): the original scene against texres's default bake and a
# uniform cap of 256, rendered in Blender Cycles by bench/quality_blender.py at 320x180 and two
# sample counts; the bakes and the view (SCENE.json from texres estimate --json) must be in /tmp/cy.
cd /tmp/cy
T=/work/main/build/texres
for s in SheenChair DamagedHelmet; do
  set -- $(python3 -c "
import json;d=json.load(open('$s.json'));v=d['view'];e=v['eye'];f=v['forward'];print(','.join(map(str,e)), ','.join(str(e[i]+f[i]) for i in range(3)), v['yfov_deg'])")
  E=$1; TG=$2; FOV=$3
  orig=$(ls /work/shared/scenes/$s/glTF/*.gltf)
  for spp in 128 512; do
    for cfg in orig def cap256; do
      if [ $cfg = orig ]; then f=$orig; else f=$(ls $s-$cfg/*.gltf | head -1); fi
      blender -b -P /work/main/bench/quality_blender.py -- "$f" $s-$cfg-$spp.png 320 180 $spp $E $TG $FOV > /dev/null 2>&1
    done
    for cfg in def cap256; do
      m=$($T compare $s-orig-$spp.png $s-$cfg-$spp.png 2>/dev/null | grep -o "mse [0-9.]*" | head -1)
      echo "$s $cfg spp=$spp $m"
    done
  done
done
