#!/usr/bin/env bash
# CTest `merge`: haze merge puts regions of a render back into the whole image, byte for byte the
# file a render of the whole image writes, for every storage (compressions, tiles, half modes;
# lossy ones through lossless parts and --compression, as the farm does), with parts in any order
# and uneven bands; and refuses parts that overlap, leave a hole, come from different renders,
# or an output that is one of the parts, each with one line and nothing written.
# usage: test_merge.sh HAZE VOLUME_DIR
set -uo pipefail
haze=$1
volumes=$2
source "$(dirname "$0")/support/lib.sh"
cd "$tmp" || exit 1
# Storage and bands, not the budget's choice: fixed knobs (the default look below keeps it).
render() { # out [flags]
  local out=$1
  shift
  "$haze" render "$volumes/cloud.vdb" -o "$out" --res 50x31 --spp 2 --exposure 0 --quality fixed \
    --quiet "$@" ||
    fail "render $out $*"
}
# Three uneven bands, merged in another order than they were cut.
for storage in "" "--compression piz" "--compression none" "--tiled 16" "--tiled 8x32" \
  "--half color" "--half all --compression rle"; do
  # shellcheck disable=SC2086
  render whole.exr $storage
  # shellcheck disable=SC2086
  render b1.exr $storage --region 0,0,50,7
  # shellcheck disable=SC2086
  render b2.exr $storage --region 0,7,50,20
  # shellcheck disable=SC2086
  render b3.exr $storage --region 0,20,50,31
  "$haze" merge b3.exr b1.exr b2.exr -o merged.exr || fail "merge ($storage)"
  cmp -s merged.exr whole.exr || fail "the merge differs from the whole render ($storage)"
done
# Lossy: the parts stored losslessly, the merge applies the compression once.
for lossy in "--half all --compression b44" "--half all --compression b44a" "--compression pxr24"; do
  # shellcheck disable=SC2086
  render whole.exr $lossy
  half=${lossy%--compression*}
  # shellcheck disable=SC2086
  render b1.exr $half --region 0,0,50,16
  # shellcheck disable=SC2086
  render b2.exr $half --region 0,16,50,31
  "$haze" merge b1.exr b2.exr -o merged.exr --compression "${lossy##* }" || fail "merge ($lossy)"
  cmp -s merged.exr whole.exr || fail "the merge differs from the whole render ($lossy)"
done
# The default look of a .vdb (no --exposure): the auto-exposure measures a probe of the whole
# frame (160 pixels across, narrower than this image), so every band, on any number of threads,
# is exposed as the whole render is and the merge is byte for byte the whole file.
look() { # out [flags]
  local out=$1
  shift
  "$haze" render "$volumes/cloud.vdb" -o "$out" --res 200x24 --quiet "$@" || fail "render $out $*"
}
look whole.exr --threads 2
look b1.exr --region 0,0,200,9 --threads 1
look b2.exr --region 0,9,200,24 --threads 2
"$haze" merge b2.exr b1.exr -o merged.exr || fail "merge (default look)"
cmp -s merged.exr whole.exr || fail "default look: the merge differs from the whole render"

# Columns work as well as bands.
render whole.exr
render left.exr --region 0,0,20,31
render right.exr --region 20,0,50,31
"$haze" merge right.exr left.exr -o merged.exr && cmp -s merged.exr whole.exr ||
  fail "columns: the merge differs from the whole render"

# Bad parts: one line, exit 1 (2 for usage), no output.
expect() { # code needle args...
  local code=$1 needle=$2
  shift 2
  rm -f out.exr
  "$haze" merge "$@" >/dev/null 2>err.txt
  local rc=$?
  [ "$rc" -eq "$code" ] || fail "merge $*: exit $rc, not $code: $(cat err.txt)"
  grep -qF -- "$needle" err.txt || fail "merge $*: stderr lacks '$needle': $(cat err.txt)"
  [ "$(wc -l <err.txt)" -eq 1 ] || fail "merge $*: more than one line: $(cat err.txt)"
  [ ! -e out.exr ] || fail "merge $*: wrote out.exr"
}
render top.exr --region 0,0,50,16
render low.exr --region 0,15,50,31
render bottom.exr --region 0,16,50,31
render other.exr --region 0,16,50,31 --seed 7
expect 1 "low.exr overlaps top.exr at pixel (0, 15)" top.exr low.exr -o out.exr
expect 1 "the parts leave pixel (0, 16) uncovered: a region is missing" top.exr -o out.exr
expect 1 "other.exr: attribute 'haze:sampling' differs from top.exr's: parts of different renders" \
  top.exr other.exr -o out.exr
render small.exr --region 0,16,50,31 --res 60x31
expect 1 "small.exr: its display window differs from top.exr's" top.exr small.exr -o out.exr
render zipped.exr --region 0,16,50,31 --compression piz
expect 1 "zipped.exr: stored differently from top.exr" top.exr zipped.exr -o out.exr
expect 1 "top.exr: is the part top.exr; refusing to overwrite it" top.exr bottom.exr -o top.exr
expect 1 "nothing.exr" top.exr nothing.exr -o out.exr
expect 2 "no parts given" -o out.exr
expect 2 "no output given" top.exr bottom.exr
expect 2 "--compression 'lzw'" top.exr bottom.exr -o out.exr --compression lzw
"$haze" merge top.exr bottom.exr -o out.exr && cmp -s out.exr whole.exr ||
  fail "the good pair after the bad ones"

finish merge
