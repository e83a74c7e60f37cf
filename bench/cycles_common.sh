# Shared by bench/cycles_check.sh and bench/calibrate_cycles.sh (sourced, with T = the texres
# binary and WORK = the work folder set): the Python with numpy for Blender's glTF importer,
# the Blender script, a scene's file, the MSE of two pictures and a bake's view for Blender.
J=python3; [ -x /usr/bin/python3 ] && J=/usr/bin/python3  # Debian's, with python3-numpy
PY=$(cd "$(dirname "$0")" && pwd)/quality_blender.py

scene_file() { # scene_file SHARED SCENE: the scene's glTF
    ls "$1/scenes/$2/"*.gltf "$1/scenes/$2/glTF/"*.gltf 2>/dev/null | head -1
}

mse() { # mse A.png B.png: texres compare's MSE
    "$T" compare "$1" "$2" --json "$WORK/cmp.json" >/dev/null
    $J -c "import json; print(json.load(open('$WORK/cmp.json'))['mse'])"
}

report_view() { # report_view REPORT.json: "EX,EY,EZ TX,TY,TZ YFOV_DEG", the view it was made for
    $J -c "
import json; v = json.load(open('$1'))['view']; e = v['eye']; f = v['forward']
print(','.join(map(str, e)), ','.join(str(e[i] + f[i]) for i in range(3)), v['yfov_deg'])"
}
