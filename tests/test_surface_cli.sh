#!/usr/bin/env bash
# CTest `surface_cli`: haze render draws a level set as its surface by default. Read back with
# OpenImageIO (an independent reader): the orthographic depth of the generated sphere (radius 1
# at (0.1, -0.05, 0)) is the closed form 5 - sqrt(1 - r^2); alpha is 1 on it and 0 off it;
# matte gives the color exactly; --spp antialiases the silhouette; the header says what was drawn.
# Bad input is one line naming the file, exit 1, and no output.
# usage: test_surface_cli.sh HAZE VOLUME_DIR
set -euo pipefail
haze=$1
vols=$2
source "$(dirname "$0")/support/lib.sh"
fail() { echo "FAIL: $*"; exit 1; } # this suite stops at its first failure

"$haze" render "$vols/sphere_ls.vdb" -o "$tmp/d.exr" --quiet --res 64x64 --ortho 3 \
  --eye 0,0,5 --lookat 0,0,0 || fail "default render"
"$haze" render "$vols/sphere_ls.vdb" -o "$tmp/m.exr" --quiet --res 64x64 --ortho 3 \
  --eye 0,0,5 --lookat 0,0,0 --shader matte --surface-color 0.25,0.5,0.75 || fail "matte"
"$haze" render "$vols/sphere_ls.vdb" -o "$tmp/a.exr" --quiet --res 64x64 --ortho 3 \
  --eye 0,0,5 --lookat 0,0,0 --shader matte --spp 16 || fail "spp 16"

/usr/bin/python3 - "$tmp" <<'PY'
import math, sys
import OpenImageIO as oiio
tmp = sys.argv[1]
def load(name):
    inp = oiio.ImageInput.open(f"{tmp}/{name}")
    spec = inp.spec()
    px = inp.read_image(format="float")
    inp.close()
    return spec, px, list(spec.channelnames)
spec, d, ch = load("d.exr")
A, Z, R = ch.index("A"), ch.index("Z"), ch.index("R")
surf = spec.getattribute("haze:surface")
assert surf and "isovalue=0" in surf and "shader=diffuse" in surf and "level set" in surf, surf
# Pixel (i, j) center in world: x = (i + 0.5) / 64 * 3 - 1.5, y = 1.5 - (j + 0.5) / 64 * 3.
worst, hits, misses = 0.0, 0, 0
for j in range(64):
    for i in range(64):
        x = (i + 0.5) / 64 * 3 - 1.5
        y = 1.5 - (j + 0.5) / 64 * 3
        r2 = (x - 0.1) ** 2 + (y + 0.05) ** 2
        a, z = d[j][i][A], d[j][i][Z]
        if r2 < 0.95 ** 2:
            assert a == 1.0, (i, j, a)
            worst = max(worst, abs(z - (5 - math.sqrt(1 - r2))))
            assert d[j][i][R] > 0.0, (i, j)
            hits += 1
        elif r2 > 1.05 ** 2:
            assert a == 0.0 and z > 1e38, (i, j, a, z)
            misses += 1
assert worst < 2e-3, worst
assert hits > 1000 and misses > 1000
_, m, ch = load("m.exr")
for j in range(64):
    for i in range(64):
        if m[j][i][A] == 1.0:
            assert [round(float(v), 6) for v in m[j][i][:3]] == [0.25, 0.5, 0.75], m[j][i]
_, s, ch = load("a.exr")
partial = sum(1 for j in range(64) for i in range(64) if 0.0 < s[j][i][A] < 1.0)
assert partial > 20, partial
print(f"surface_cli: depth within {worst:.2e} of the sphere, {partial} antialiased edge pixels")
PY

# Bad input: one line naming the file, exit 1, no output.
expect_error() {
  local what=$1 pattern=$2
  shift 2
  rm -f "$tmp/bad.exr"
  set +e
  "$haze" render "$@" -o "$tmp/bad.exr" --quiet 2>"$tmp/err"
  local rc=$?
  set -e
  [ "$rc" -eq 1 ] || fail "$what: exit $rc, expected 1"
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "$what: not one line: $(cat "$tmp/err")"
  grep -q -- "$pattern" "$tmp/err" || fail "$what: '$(cat "$tmp/err")' lacks '$pattern'"
  [ ! -e "$tmp/bad.exr" ] || fail "$what: wrote an output"
  echo "ok: $what: $(cat "$tmp/err")"
}
expect_error "isovalue outside the values" "sphere_ls.vdb.*isovalue 5 is outside" \
  "$vols/sphere_ls.vdb" --isovalue 5
expect_error "no narrow band" "empty_ls.vdb.*no narrow band" "$vols/empty_ls.vdb"
expect_error "fog as a surface" "fog_sphere.vdb.*fog volume, not a level set" \
  "$vols/fog_sphere.vdb" --use surface
expect_error "level set as density" "sphere_ls.vdb.*background" "$vols/sphere_ls.vdb" --use density
expect_error "fog of a fog volume" "fog_sphere.vdb.*not a level set" "$vols/fog_sphere.vdb" --use fog
