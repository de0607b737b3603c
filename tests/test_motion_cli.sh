#!/usr/bin/env bash
# CTest `motion_cli`: motion blur as a user types it. A blurred render of the generated puff (its
# `vel` grid fills the air around the smoke) differs from the unblurred one and reaches pixels the
# unblurred one leaves empty; a closed shutter is the unblurred render byte for byte; and each bad
# input is one line naming the file and the problem, a non-zero exit and no output: a velocity
# grid that is not vec3, one with a NaN voxel, a missing one (naming Houdini's and Blender's
# names), a shutter that opens after it closes (flag and scene key), and a sequence frame without
# the velocity grid (refused before any frame renders).
# usage: test_motion_cli.sh HAZE VOLUME_DIR
set -uo pipefail
haze=$1
volumes=$2
source "$(dirname "$0")/support/lib.sh"
cd "$tmp" || exit 1
# refuse CODE NEEDLE CMD...: lib.sh's expect, with one line on stderr and no out.exr.
refuse() {
  rm -f out.exr
  expect "$@"
  [ "$(wc -l <"$tmp/err.txt")" -eq 1 ] || fail "${*:3}: more than one line: $(cat "$tmp/err.txt")"
  [ ! -e out.exr ] || fail "${*:3}: wrote out.exr"
}
puff=$volumes/puff/puff.0012.vdb
flags=(--res 64x36 --spp 4 --model emission_absorption --quiet --eye 0,2,-14 --lookat 0,2,0)

# Blurred, unblurred and closed; coverage is where alpha > 0.
"$haze" render "$puff" -o still.exr "${flags[@]}" || fail "unblurred render"
"$haze" render "$puff" -o closed.exr "${flags[@]}" --velocity-grid vel --shutter 0,0 ||
  fail "closed shutter"
cmp -s still.exr closed.exr || fail "a closed shutter changed the image"
"$haze" render "$puff" -o blur.exr "${flags[@]}" --velocity-grid vel --shutter -3,3 ||
  fail "blurred render"
exrheader_says=$(/usr/bin/python3 -c "import OpenImageIO as o, sys; print(o.ImageInput.open(sys.argv[1]).spec().get_string_attribute('haze:motion_blur'))" blur.exr)
[ "$exrheader_says" = "shutter -3,3 frames at 24 fps; velocity 'vel'" ] ||
  fail "the header's haze:motion_blur says '$exrheader_says'"
/usr/bin/python3 - still.exr blur.exr <<'PY' || fail "the blur did not reach beyond the smoke"
import sys
import OpenImageIO as oiio
def alpha(p):
    px = oiio.ImageBuf(p).get_pixels(oiio.FLOAT)
    return px[:, :, 3]
a, b = alpha(sys.argv[1]), alpha(sys.argv[2])
grown = int(((b > 1e-3) & (a <= 1e-6)).sum())
print("pixels the blur reached:", grown, "of", int((a > 1e-6).sum()), "covered unblurred")
sys.exit(0 if grown > 0 and abs(float(b.sum()) - float(a.sum())) / float(a.sum()) < 0.5 else 1)
PY

# Frames per second: the file's "fps" metadata (12) unless --fps says otherwise.
f12=$volumes/velocity_fps12.vdb
"$haze" render "$f12" -o fps_file.exr "${flags[@]}" --velocity-grid vel --shutter -2,2 &&
  "$haze" render "$f12" -o fps_12.exr "${flags[@]}" --velocity-grid vel --shutter -2,2 --fps 12 &&
  "$haze" render "$f12" -o fps_24.exr "${flags[@]}" --velocity-grid vel --shutter -2,2 --fps 24 ||
  fail "renders at a file's fps"
cmp -s fps_file.exr fps_12.exr || fail "the file's fps metadata (12) was not used"
cmp -s fps_file.exr fps_24.exr && fail "--fps 24 did not change a blur at 12 fps"

# Bad input.
refuse 1 "a velocity grid must be vec3s or vec3d" \
  "$haze" render "$puff" -o out.exr "${flags[@]}" --velocity-grid density
refuse 1 "velocity_nan.vdb: grid 'vel': 1 value is not finite" \
  "$haze" render "$volumes/velocity_nan.vdb" -o out.exr "${flags[@]}" --velocity-grid vel
refuse 1 "Houdini names the velocity 'vel', Blender 'velocity'" \
  "$haze" render "$puff" -o out.exr "${flags[@]}" --velocity-grid velocity
refuse 2 "--shutter '1,0': expected OPEN,CLOSE" \
  "$haze" render "$puff" -o out.exr "${flags[@]}" --velocity-grid vel --shutter 1,0
cat >bad_shutter.json <<JSON
{"volume": {"file": "$puff", "velocity_grid": "vel"}, "render": {"shutter": [0.5, -0.5]}}
JSON
refuse 1 "bad_shutter.json: render.shutter: expected [open, close] in frames, open <= close" \
  "$haze" render bad_shutter.json -o out.exr --quiet
mkdir seq
refuse 1 "frame 2: $volumes/velocity_gap/puff.0002.vdb: no velocity grid 'vel'" \
  "$haze" render "$volumes/velocity_gap/puff.####.vdb" -o 'seq/f.####.exr' "${flags[@]}" \
  --velocity-grid vel
[ -z "$(ls seq)" ] || fail "a frame was written before the sequence was refused: $(ls seq)"

finish motion_cli
