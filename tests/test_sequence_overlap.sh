#!/usr/bin/env bash
# CTest `sequence_overlap`: a sequence loads frame N+1 while frame N renders, and that changes
# nothing but the time. Every frame is byte for byte the render made with --no-overlap, on 1 and
# 2 threads, for a .vdb pattern and for a scene whose volume.file is one; --stats says which
# frames took the overlapped load (all but the first; none with --no-overlap, none when every
# frame reads the same file); a frame whose file is corrupt fails with the same line, the same
# exit code and the same frames written as without the overlap.
# usage: test_sequence_overlap.sh HAZE VOLUME_DIR
set -uo pipefail
haze=$1
volumes=$2
source "$(dirname "$0")/support/lib.sh"
cd "$tmp" || exit 1
mkdir seq
for f in 1 2 3 4 5; do cp "$volumes/puff/puff.000$f.vdb" seq/; done
flags=(--res 64x36 --quiet --stats)

# overlapped STATS: the load_overlapped values of the frames, in order ("false true true").
overlapped() { grep -o '"load_overlapped":[a-z]*' "$1" | cut -d: -f2 | tr '\n' ' ' | sed 's/ $//'; }

# same DIR_A DIR_B FRAMES...: each frame's EXR is byte for byte the same in both.
same() {
  local a=$1 b=$2 f
  shift 2
  for f in "$@"; do
    [ -f "$a/f.000$f.exr" ] || { fail "$a: frame $f not written"; continue; }
    cmp -s "$a/f.000$f.exr" "$b/f.000$f.exr" || fail "$a and $b differ at frame $f"
  done
}

# A .vdb pattern, lit (the default look), on 1 and 2 threads, with and without the overlap.
for t in 1 2; do
  for mode in on off; do
    mkdir "vdb_${t}_$mode"
    extra=()
    [ "$mode" = off ] && extra=(--no-overlap)
    "$haze" render 'seq/puff.####.vdb' -o "vdb_${t}_$mode/f.####.exr" --threads "$t" \
      "${flags[@]}" "${extra[@]}" 2>"vdb_${t}_$mode.txt" || fail "vdb $t $mode: $(cat "vdb_${t}_$mode.txt")"
  done
  same "vdb_${t}_on" "vdb_${t}_off" 1 2 3 4 5
  got=$(overlapped "vdb_${t}_on.txt")
  [ "$got" = "false true true true true" ] || fail "$t threads: overlapped loads '$got'"
  got=$(overlapped "vdb_${t}_off.txt")
  [ "$got" = "false false false false false" ] || fail "$t threads, --no-overlap: '$got'"
done
same vdb_1_on vdb_2_on 1 2 3 4 5 # and the thread count changes nothing either

# A scene whose volume.file is a pattern (resolved beside the scene), under a placement.
cat >seq/puff.json <<'JSON'
{"volume": {"file": "puff.####.vdb", "placement": {"rotate_deg": [0, 30, 0], "translate": [0.5, 0, 0]}},
 "camera": {"eye": [0, 1, -6], "lookat": [0, 1, 0], "fov_deg": 40},
 "material": {"model": "single_scatter", "sigma_per_voxel": 0.3, "albedo": [0.9, 0.9, 0.9]},
 "lights": [{"type": "directional", "direction": [-1, -1, -0.5], "intensity": 3},
            {"type": "ambient", "intensity": 0.2}]}
JSON
for mode in on off; do
  mkdir "scene_$mode"
  extra=()
  [ "$mode" = off ] && extra=(--no-overlap)
  "$haze" render seq/puff.json -o "scene_$mode/f.####.exr" --frames 2-5 "${flags[@]}" \
    "${extra[@]}" 2>"scene_$mode.txt" || fail "scene $mode: $(cat "scene_$mode.txt")"
done
same scene_on scene_off 2 3 4 5
got=$(overlapped scene_on.txt)
[ "$got" = "false true true true" ] || fail "scene: overlapped loads '$got'"

# A scene of one volume rendered at several frames: nothing to load ahead.
sed 's/puff.####.vdb/puff.0001.vdb/' seq/puff.json >seq/still.json
mkdir still
"$haze" render seq/still.json -o 'still/f.####.exr' --frames 1-3 "${flags[@]}" 2>still.txt ||
  fail "one volume: $(cat still.txt)"
got=$(overlapped still.txt)
[ "$got" = "false false false" ] || fail "one volume at 3 frames: overlapped loads '$got'"

# Frame 4's density data corrupt (its metadata intact, so the check before frame 1 passes; not
# frame 3, the middle one, which the error budget reads first to choose for the whole sequence):
# the overlapped load's error is the frame's own, as without the overlap.
/usr/bin/python3 - seq/puff.0004.vdb <<'PY'
import sys
d = bytearray(open(sys.argv[1], 'rb').read())
# Mid-way through the density grid's own data: after its name's second mention (the grid's
# header; the first is the file's descriptor), before the next grid's name (the velocity).
start = d.find(b"density", d.find(b"density") + 1)
end = d.find(b"vel", start)
at = (start + (end if end > 0 else len(d))) // 2
for i in range(at, at + 256):
    d[i] ^= 0x5A
open(sys.argv[1], 'wb').write(d)
PY
for mode in on off; do
  mkdir "bad_$mode"
  extra=()
  [ "$mode" = off ] && extra=(--no-overlap)
  "$haze" render 'seq/puff.####.vdb' -o "bad_$mode/f.####.exr" --res 64x36 --quiet \
    "${extra[@]}" 2>"bad_$mode.txt"
  echo $? >"bad_$mode.rc"
done
[ "$(cat bad_on.rc)" = 1 ] || fail "a corrupt frame exited $(cat bad_on.rc), not 1"
cmp -s bad_on.txt bad_off.txt || fail "a corrupt frame: '$(cat bad_on.txt)' vs '$(cat bad_off.txt)'"
grep -qF "seq/puff.0004.vdb" bad_on.txt || fail "a corrupt frame's line names no file: $(cat bad_on.txt)"
same bad_on bad_off 1 2 3
[ ! -e bad_on/f.0004.exr ] && [ ! -e bad_on/f.0005.exr ] || fail "frames after the corrupt one written"
[ -z "$(ls bad_on | grep -v '^f\.000[123]\.exr$')" ] || fail "left behind: $(ls bad_on)"

finish sequence_overlap
