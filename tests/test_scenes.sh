#!/usr/bin/env bash
# CTest `scenes`: every bundled scene renders with the one command the README lists (here at a
# small --res), exits 0, writes its EXR and PNG, and sees its volume (not every ray is culled).
# usage: test_scenes.sh HAZE SCENE_DIR
set -euo pipefail
haze=$1
scenes=$2
source "$(dirname "$0")/support/lib.sh"
count=0
for scene in "$scenes"/*.json; do
  name=$(basename "$scene" .json)
  count=$((count + 1))
  if ! "$haze" render "$scene" -o "$tmp/$name.exr" --png "$tmp/$name.png" --res 48x36 --quiet \
    --stats 2>"$tmp/$name.stats"; then
    fail "$name: $(cat "$tmp/$name.stats")"
    continue
  fi
  rays=$(field rays "$tmp/$name.stats")
  culled=$(field culled_rays "$tmp/$name.stats")
  if [[ ! -s "$tmp/$name.exr" || ! -s "$tmp/$name.png" || "$culled" -ge "$rays" ]]; then
    fail "$name: no image, or nothing in view (rays $rays, culled $culled)"
    continue
  fi
  # The illustration effects are applied in their scenes (and the EXR's haze:material says which)
  # and cost nothing elsewhere.
  illustrated=$(field illustrated_samples "$tmp/$name.stats")
  said=$(grep -ac "illustration=" "$tmp/$name.exr" || true)
  if { [[ $name == illustrate_* ]] && { [[ ! $illustrated -gt 0 ]] || [[ $said == 0 ]]; }; } ||
    { [[ $name != illustrate_* ]] && { [[ $illustrated != 0 ]] || [[ $said != 0 ]]; }; }; then
    fail "$name: illustrated_samples $illustrated"
  else
    echo "ok: $name ($rays rays, $culled culled, $illustrated illustrated)"
  fi
done
if [[ $count -lt 8 ]]; then
  fail "only $count bundled scenes found in $scenes"
fi
finish scenes
