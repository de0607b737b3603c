#!/usr/bin/env bash
# Renders every bundled scene under many estimators and flags, the shared test volumes, and their
# `haze info` text and JSON, with two builds of haze, and compares the outputs byte for byte: the
# check that a refactor changed no image. Not a CTest (it needs two builds).
# usage: tests/identical_renders.sh OLD_BUILD_DIR NEW_BUILD_DIR [SHARED_DATA_DIR]
set -euo pipefail
old=$1 new=$2 shared=${3:-$(dirname "$0")/../../shared/data}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# One copy of the scenes beside the old build's volumes, so that both builds read the same paths
# (the EXR header names the volume file).
mkdir "$tmp/scenes"
cp "$(dirname "$0")"/../scenes/*.json "$old"/volumes/*.vdb "$tmp/scenes/"
variants=("march|--estimator march" "exact|--estimator exact"
          "exact_ss|--estimator exact --scatter-step 1.5" "ratio|--estimator ratio"
          "reference|--estimator reference --reference-subdivisions 2"
          "dense|--traversal dense" "cached|--shadows cached"
          "b2f|--compositing back_to_front" "nearest|--filter nearest --spp 2"
          "tricubic|--filter tricubic" "shadow_exact|--shadow-estimator exact --half")
render_all() { # BUILD OUT
  local haze=$1/haze out=$2 v name flags
  mkdir -p "$out"
  for scene in "$tmp"/scenes/*.json; do
    for v in "${variants[@]}"; do
      name=$(basename "$scene" .json).${v%%|*} flags=${v#*|}
      # shellcheck disable=SC2086
      "$haze" render "$scene" -o "$out/$name.exr" --res 64x40 --quiet $flags 2>"$out/$name.err" ||
        echo "exit $?" >>"$out/$name.err"
    done
  done
  for file in "$shared"/*.vdb "$shared"/real/*.vdb; do
    [ -f "$file" ] || continue
    for v in "${variants[@]:0:5}"; do
      name=vdb_$(basename "$file" .vdb).${v%%|*} flags=${v#*|}
      # shellcheck disable=SC2086
      "$haze" render "$file" -o "$out/$name.exr" --res 64x40 --quiet $flags 2>"$out/$name.err" ||
        echo "exit $?" >>"$out/$name.err"
    done
    name=$(basename "$file" .vdb)
    "$haze" info "$file" >"$out/info_$name.txt" 2>&1 || true
    # Timings differ run to run.
    "$haze" info "$file" --json 2>&1 | sed -E 's/"(read_s|convert_s)":[0-9.e+-]+//g' \
      >"$out/info_json_$name.txt" || true
  done
}
render_all "$old" "$tmp/old"
render_all "$new" "$tmp/new"
compared=0 differ=0
for f in "$tmp"/old/*; do
  compared=$((compared + 1))
  if ! cmp -s "$f" "$tmp/new/$(basename "$f")"; then
    echo "differs: $(basename "$f")"
    differ=$((differ + 1))
  fi
done
echo "identical_renders: $compared outputs compared, $differ differ"
[ "$differ" -eq 0 ]
