#!/usr/bin/env bash
# CTest `sequence`: haze render over frame sequences, run as a user types it. Frames found from
# the input's pattern or --frames, every token form, missing and existing frames, outputs that
# would collide, frames whose grids differ, a scene whose volume.file is a pattern, and one
# camera for all frames. Each frame of a sequence is byte for byte the render of its file alone
# (when the frames' bounds agree).
# usage: test_sequence.sh HAZE VOLUME_DIR
set -uo pipefail
haze=$1
volumes=$2
source "$(dirname "$0")/support/lib.sh"
cd "$tmp" || exit 1
flags=(--res 40x24 --quiet)
fresh() { # a folder with smoke.0001/2/3/5.vdb, all the same sphere
  rm -rf seq && mkdir seq
  for f in 1 2 3 5; do cp "$volumes/fog_sphere.vdb" "seq/smoke.000$f.vdb"; done
}

# Frames from the files the pattern matches; each equals its file rendered alone.
fresh
"$haze" render 'seq/smoke.####.vdb' -o 'seq/out.####.exr' "${flags[@]}" 2>err.txt ||
  fail "a #### sequence: $(cat err.txt)"
for f in 1 2 3 5; do
  [ -f "seq/out.000$f.exr" ] || fail "frame $f not written"
  "$haze" render "seq/smoke.000$f.vdb" -o "alone.exr" "${flags[@]}" || fail "frame $f alone"
  cmp -s "seq/out.000$f.exr" alone.exr || fail "frame $f differs from its file rendered alone"
done
[ ! -e seq/out.0004.exr ] || fail "a frame with no file was rendered"
[ ! -s err.txt ] || fail "a sequence off a terminal printed: $(cat err.txt)"

# Every token form, in the input and in the outputs.
for form in '%04d' '$F4' '####'; do
  fresh
  "$haze" render "seq/smoke.$form.vdb" -o "seq/o.$form.exr" --png "seq/p.$form.png" \
    --frames 2,3 "${flags[@]}" || fail "form $form"
  for f in 2 3; do
    [ -f "seq/o.000$f.exr" ] && [ -f "seq/p.000$f.png" ] || fail "form $form: frame $f missing"
  done
  [ ! -e seq/o.0001.exr ] || fail "form $form: --frames 2,3 rendered frame 1"
done
fresh
for f in 1 2 3 5; do mv "seq/smoke.000$f.vdb" "seq/smoke.$f.vdb"; done
"$haze" render 'seq/smoke.$F.vdb' -o 'seq/o.$F.exr' "${flags[@]}" || fail "form \$F"
[ -f seq/o.5.exr ] && [ -f seq/o.1.exr ] || fail "form \$F: unpadded frames missing"

# Steps: 1-5x2 is 1, 3, 5.
fresh
"$haze" render 'seq/smoke.####.vdb' -o 'seq/s.####.exr' --frames 1-5x2 "${flags[@]}" ||
  fail "--frames 1-5x2"
[ -f seq/s.0001.exr ] && [ -f seq/s.0003.exr ] && [ -f seq/s.0005.exr ] &&
  [ ! -e seq/s.0002.exr ] || fail "--frames 1-5x2 rendered the wrong frames: $(ls seq)"

# A missing frame stops the run before any frame is written, unless --skip-missing.
fresh
expect 1 "frame 4: seq/smoke.0004.vdb: no such file" \
  "$haze" render 'seq/smoke.####.vdb' -o 'seq/m.####.exr' --frames 1-5 "${flags[@]}"
ls seq | grep -q '^m\.' && fail "a missing frame left outputs: $(ls seq)"
expect 0 "skipped 1 missing frame (--skip-missing): 4" \
  "$haze" render 'seq/smoke.####.vdb' -o 'seq/m.####.exr' --frames 1-5 --skip-missing "${flags[@]}"
[ "$(ls seq | grep -c '^m\.')" -eq 4 ] || fail "--skip-missing: $(ls seq)"

# --skip-existing leaves complete frames alone and renders the rest.
fresh
echo keep >seq/k.0002.exr
expect 0 "1 of 4 frames were already written (--skip-existing)" \
  "$haze" render 'seq/smoke.####.vdb' -o 'seq/k.####.exr' --skip-existing "${flags[@]}"
[ "$(cat seq/k.0002.exr)" = keep ] || fail "--skip-existing rewrote frame 2"
[ -f seq/k.0001.exr ] && [ -f seq/k.0005.exr ] || fail "--skip-existing skipped frames to render"

# Bad sequences: each one line, the right exit code, nothing written.
fresh
expect 2 "-o seq/one.exr: no frame token (####, %04d or \$F4) for a sequence of 4 frames" \
  "$haze" render 'seq/smoke.####.vdb' -o seq/one.exr "${flags[@]}"
expect 2 "--png seq/one.png: no frame token" \
  "$haze" render 'seq/smoke.####.vdb' -o 'seq/o.####.exr' --png seq/one.png "${flags[@]}"
expect 1 "fluid_####.vdb: no file matches the pattern" \
  "$haze" render 'seq/fluid_####.vdb' -o 'seq/o.####.exr' "${flags[@]}"
expect 2 "seq/smoke.0001.vdb names no frame (####, %04d or \$F4): say which frames with --frames" \
  "$haze" render seq/smoke.0001.vdb -o 'seq/o.####.exr' "${flags[@]}"
expect 2 "seq/smoke.0001.vdb names no frame (####, %04d or \$F4), but 3 frames were asked for" \
  "$haze" render seq/smoke.0001.vdb -o 'seq/o.####.exr' --frames 1-3 "${flags[@]}"
expect 2 "--frames '5-1': '5-1': the range ends before it starts" \
  "$haze" render 'seq/smoke.####.vdb' -o 'seq/o.####.exr' --frames 5-1 "${flags[@]}"
cp "$volumes/double.vdb" seq/smoke.0003.vdb
expect 1 "frame 3: seq/smoke.0003.vdb: grid 'density' is double, but float in frame 1" \
  "$haze" render 'seq/smoke.####.vdb' -o 'seq/o.####.exr' "${flags[@]}"
cp "$volumes/vec3_only.vdb" seq/smoke.0003.vdb
expect 1 "frame 3: seq/smoke.0003.vdb: no grid 'density' (frame 1 has it)" \
  "$haze" render 'seq/smoke.####.vdb' -o 'seq/o.####.exr' "${flags[@]}"
ls seq | grep -q '^o\.' && fail "a bad sequence left outputs: $(ls seq)"

# A scene whose volume.file is a pattern; a single frame of a plain .vdb with an -o pattern.
fresh
cat >seq/shot.json <<'EOF'
{"volume": {"file": "smoke.####.vdb"}, "render": {"resolution": [40, 24]}}
EOF
"$haze" render seq/shot.json -o 'seq/shot.####.exr' --quiet || fail "scene with a volume pattern"
[ "$(ls seq | grep -c '^shot\..*\.exr')" -eq 4 ] || fail "scene sequence: $(ls seq)"
"$haze" render seq/smoke.0001.vdb -o 'seq/one.####.exr' --frames 7 "${flags[@]}" ||
  fail "one frame of a plain file"
[ -f seq/one.0007.exr ] || fail "one frame of a plain file: not named by its frame"

# One camera for the whole sequence: frames of different sizes share worldToCamera, framed on
# all of them, where each alone frames itself.
fresh
cp "$volumes/cloud.vdb" seq/smoke.0002.vdb
"$haze" render 'seq/smoke.####.vdb' -o 'seq/c.####.exr' "${flags[@]}" || fail "mixed sizes"
"$haze" render seq/smoke.0002.vdb -o alone2.exr "${flags[@]}"
camera() { /usr/bin/oiiotool --info -v "$1" | grep -i worldToCamera; }
[ -n "$(camera seq/c.0001.exr)" ] || fail "no worldToCamera in the header"
[ "$(camera seq/c.0001.exr)" = "$(camera seq/c.0002.exr)" ] ||
  fail "the camera moved between frames 1 and 2"
[ "$(camera alone2.exr)" != "$(camera seq/c.0002.exr)" ] ||
  fail "frame 2 alone frames itself the same as in the sequence: the test shows nothing"

# --frame: one frame of the sequence (a farm task), framed as in the whole sequence.
"$haze" render 'seq/smoke.####.vdb' -o task2.exr --frame 2 "${flags[@]}" || fail "--frame 2"
cmp -s task2.exr seq/c.0002.exr || fail "--frame 2 differs from frame 2 of the sequence"
expect 2 "--frame 7: not one of the sequence's 4 frames" \
  "$haze" render 'seq/smoke.####.vdb' -o task7.exr --frame 7 "${flags[@]}"
expect 1 "frame 4: seq/smoke.0004.vdb: no such file" \
  "$haze" render 'seq/smoke.####.vdb' -o task4.exr --frames 1-5 --frame 4 "${flags[@]}"
[ ! -e task7.exr ] && [ ! -e task4.exr ] || fail "a bad --frame wrote its output"

# A keyframed camera: the frame at a key is the still render of that key's camera, pixel for
# pixel (OpenImageIO reads both); a frame between keys is neither end.
same_pixels() {
  /usr/bin/python3 -c 'import sys, OpenImageIO as o
a, b = (o.ImageBuf(f).get_pixels(o.FLOAT) for f in sys.argv[1:3])
sys.exit(0 if a.shape == b.shape and (a == b).all() else 1)' "$1" "$2"
}
fresh
cat >seq/orbit.json <<'EOF'
{"volume": {"file": "smoke.0001.vdb"}, "render": {"resolution": [40, 24]},
 "camera": {"keys": [{"frame": 1, "eye": [0, 0, 60], "lookat": [0, 0, 0]},
                     {"frame": 5, "eye": [60, 0, 0]}, {"frame": 9, "eye": [0, 0, -60]}]}}
EOF
cat >seq/still.json <<'EOF'
{"volume": {"file": "smoke.0001.vdb"}, "render": {"resolution": [40, 24]},
 "camera": {"eye": [60, 0, 0], "lookat": [0, 0, 0]}}
EOF
"$haze" render seq/orbit.json -o 'seq/orbit.####.exr' --frames 1-9x2 --quiet || fail "an orbit"
"$haze" render seq/still.json -o seq/still.exr --quiet || fail "the still"
same_pixels seq/orbit.0005.exr seq/still.exr || fail "the orbit at its key differs from the still"
same_pixels seq/orbit.0003.exr seq/still.exr && fail "the orbit between keys is the still"
same_pixels seq/orbit.0003.exr seq/orbit.0001.exr && fail "the orbit does not move"

finish sequence
