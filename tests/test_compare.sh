#!/usr/bin/env bash
# CTest `compare`: the `haze compare` contract, on renders made with `haze render` and on tiny
# hand-written EXRs with known values (perl, which Debian always has, packs their bytes).
# usage: test_compare.sh HAZE VOLUME_DIR
set -euo pipefail
haze=$1
volumes=$2
source "$(dirname "$0")/support/lib.sh"

render() { # out.exr [flags]: the default cloud at 48x27
  local out=$1
  shift
  "$haze" render "$volumes/cloud.vdb" -o "$out" --res 48x27 --quiet "$@"
}
render "$tmp/a.exr"
render "$tmp/b.exr"
render "$tmp/thick.exr" --sigma 40
render "$tmp/small.exr" --res 24x27

# 1. The same render twice is bit-identical: every error is 0.
"$haze" compare "$tmp/a.exr" "$tmp/b.exr" --json >"$tmp/same.json" || fail "same: exit $?"
for k in rgb_rmse alpha_rmse max_abs frac_over_1e-3; do
  v=$(field "$k" "$tmp/same.json")
  check_num "\"$v\" != \"\" && $v == 0" || fail "same: $k is '$v', expected 0"
done
mean_a=$(field mean_a "$tmp/same.json")
check_num "$mean_a > 0" || fail "same: mean_a is '$mean_a'; the cloud should be visible"

# 2. Another extinction changes the image: RMSE well above float noise, means differ.
"$haze" compare "$tmp/a.exr" "$tmp/thick.exr" --json --diff "$tmp/diff.png" >"$tmp/diff.json" ||
  fail "different: exit $?"
v=$(field rgb_rmse "$tmp/diff.json")
check_num "$v > 1e-3" || fail "different sigma: rgb_rmse '$v' should exceed 1e-3"
v=$(field alpha_rmse "$tmp/diff.json")
check_num "$v > 1e-3" || fail "different sigma: alpha_rmse '$v' should exceed 1e-3"
[ "$(head -c 8 "$tmp/diff.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] ||
  fail "--diff did not write a PNG"

# 3. Sizes must match: one line naming the odd file, exit 1, nothing on stdout.
set +e
"$haze" compare "$tmp/a.exr" "$tmp/small.exr" >"$tmp/out.txt" 2>"$tmp/err.txt"
rc=$?
set -e
[ "$rc" -eq 1 ] || fail "size mismatch: exit $rc, expected 1"
grep -q "small.exr: size 24x27 differs from 48x27" "$tmp/err.txt" ||
  fail "size mismatch: message was '$(cat "$tmp/err.txt")'"
[ "$(wc -l <"$tmp/err.txt")" -eq 1 ] || fail "size mismatch: more than one line on stderr"
[ ! -s "$tmp/out.txt" ] || fail "size mismatch: printed a report anyway"

# 4. A channel one file lacks is an error naming that file; usage errors exit 2.
set +e
"$haze" compare "$tmp/a.exr" "$tmp/b.exr" --channels R,Q 2>"$tmp/err.txt" >/dev/null
rc=$?
"$haze" compare "$tmp/a.exr" >/dev/null 2>&1
rc2=$?
set -e
if [ "$rc" -ne 1 ] || ! grep -q "a.exr: no channel 'Q'" "$tmp/err.txt"; then
  fail "missing channel: exit $rc, '$(cat "$tmp/err.txt")'"
fi
[ "$rc2" -eq 2 ] || fail "one image only: exit $rc2, expected 2"

# 5. Known values, NaN and inf. 4x1 images, channels A,B,G,R (FLOAT, uncompressed):
#    R in X = 0 0 0 NaN, in Y = 0.5 0 0 0; G in X = 0 0 0 0, in Y = 0 0 0 inf; B and A 0.
#    R: pixels 0-2 compared, errors 0.5 0 0: rmse sqrt(0.25/3), max 0.5, 1/3 of them > 1e-2,
#    one non-finite sample in X. G: 3 compared, all 0; one non-finite in Y. RGB pooled: 3 + 3 + 4
#    finite pairs, squared error 0.25: sqrt(0.025).
write_exr() { # out.exr R0..R3 G0..G3 (B and A are 0)
  perl -e '
    my ($out, @v) = @ARGV;
    my %c = (R => [@v[0..3]], G => [@v[4..7]], B => [0,0,0,0], A => [0,0,0,0]);
    sub attr { my ($n, $t, $d) = @_; return "$n\0$t\0" . pack("V", length $d) . $d; }
    my $ch = join("", map { "$_\0" . pack("VCx3VV", 2, 0, 1, 1) } sort keys %c) . "\0";
    my $box = pack("V4", 0, 0, 3, 0);
    my $h = pack("V", 20000630) . pack("V", 2) . attr("channels", "chlist", $ch)
          . attr("compression", "compression", "\0") . attr("dataWindow", "box2i", $box)
          . attr("displayWindow", "box2i", $box) . attr("lineOrder", "lineOrder", "\0")
          . attr("pixelAspectRatio", "float", pack("f<", 1))
          . attr("screenWindowCenter", "v2f", pack("f<f<", 0, 0))
          . attr("screenWindowWidth", "float", pack("f<", 1)) . "\0";
    my $px = join("", map { my $k = $_; join("", map { $_ eq "nan" ? pack("V", 0x7fc00000)
             : $_ eq "inf" ? pack("V", 0x7f800000) : pack("f<", $_) } @{$c{$k}}) } sort keys %c);
    my $line = pack("V", 0) . pack("V", length $px) . $px;
    open(my $f, ">:raw", $out) or die "$out: $!";
    print $f $h . pack("Q<", length($h) + 8) . $line;
  ' "$@"
}
write_exr "$tmp/x.exr" 0 0 0 nan 0 0 0 0
write_exr "$tmp/y.exr" 0.5 0 0 0 0 0 0 inf
"$haze" compare "$tmp/x.exr" "$tmp/y.exr" --json --diff "$tmp/bad.png" >"$tmp/bad.json" ||
  fail "non-finite: exit $?"
r=$(perl -ne 'print $1 if /"R":\{([^}]*)\}/' "$tmp/bad.json")
g=$(perl -ne 'print $1 if /"G":\{([^}]*)\}/' "$tmp/bad.json")
echo "{$r}" >"$tmp/r.json"
echo "{$g}" >"$tmp/g.json"
check_num "$(field rmse "$tmp/r.json") - sqrt(0.25 / 3) < 1e-7 && sqrt(0.25 / 3) - $(field rmse "$tmp/r.json") < 1e-7" ||
  fail "R rmse '$(field rmse "$tmp/r.json")', expected sqrt(0.25/3)"
check_num "$(field max_abs "$tmp/r.json") == 0.5" || fail "R max_abs, expected 0.5"
check_num "$(field frac_over_1e-2 "$tmp/r.json") * 3 - 1 < 1e-9 && 1 - $(field frac_over_1e-2 "$tmp/r.json") * 3 < 1e-9" ||
  fail "R frac_over_1e-2 '$(field frac_over_1e-2 "$tmp/r.json")', expected 1/3"
check_num "$(field nonfinite_a "$tmp/r.json") == 1 && $(field nonfinite_b "$tmp/r.json") == 0" ||
  fail "R non-finite counts"
check_num "$(field compared "$tmp/r.json") == 3" || fail "R compared, expected 3"
check_num "$(field mean_b "$tmp/r.json") == 0.125" || fail "R mean_b, expected 0.125"
check_num "$(field rmse "$tmp/g.json") == 0 && $(field nonfinite_b "$tmp/g.json") == 1" ||
  fail "G: expected rmse 0 and one non-finite sample in Y"
v=$(field rgb_rmse "$tmp/bad.json")
check_num "$v - sqrt(0.025) < 1e-7 && sqrt(0.025) - $v < 1e-7" ||
  fail "rgb_rmse '$v', expected sqrt(0.025)"
if grep -qi nan "$tmp/bad.json"; then fail "NaN leaked into the JSON"; fi

finish compare
