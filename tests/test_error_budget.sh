#!/usr/bin/env bash
# CTest `error_budget`: the `haze render` error budget flags and `haze error-report` end to end:
# exit codes and one-line errors, the CSV's columns, the plot, the report's ranking on constant
# tiles (exact's error against the reference, there the closed form, is ~0), and the budget's
# choice in --stats and in the EXR header (read back with OpenImageIO).
# usage: test_error_budget.sh HAZE VOLUME_DIR
set -uo pipefail
haze=$1
volumes=$2
source "$(dirname "$0")/support/lib.sh"
# expect_line CODE MESSAGE CMD...: lib.sh's expect, and MESSAGE (unless empty) is stderr's one
# line; with MESSAGE empty, only the exit code is checked.
expect_line() {
  local code=$1 msg=$2
  shift 2
  if [ -n "$msg" ]; then
    expect "$code" "$msg" "$@"
    [ "$(wc -l <"$tmp/err.txt")" -eq 1 ] || fail "$*: stderr is not one line"
    return
  fi
  "$@" >"$tmp/out.txt" 2>"$tmp/err.txt"
  local rc=$?
  [ "$rc" -eq "$code" ] || fail "$*: exit $rc, expected $code ($(head -c 300 "$tmp/err.txt"))"
}

# 1. Usage and bad input.
expect_line 2 "" "$haze" error-report
grep -q "usage: haze error-report" "$tmp/err.txt" || fail "no usage without an input"
expect_line 0 "" "$haze" error-report --help
grep -q "usage: haze error-report" "$tmp/out.txt" || fail "--help: no usage on stdout"
expect_line 2 "--budget 'tiny'" "$haze" error-report "$volumes/cloud.vdb" --budget tiny
mkdir "$tmp/folder"
expect_line 2 "--plot '$tmp/folder': not a regular file" "$haze" error-report "$volumes/cloud.vdb" \
  --plot "$tmp/folder"
expect_line 2 "--budget '-1'" "$haze" error-report "$volumes/cloud.vdb" --budget -1
expect_line 2 "-o: the report writes --csv and --plot" "$haze" error-report "$volumes/cloud.vdb" -o x.exr
expect_line 2 "--csv needs a value" "$haze" error-report "$volumes/cloud.vdb" --csv
expect_line 1 "$tmp/missing.vdb" "$haze" error-report "$tmp/missing.vdb" --csv "$tmp/m.csv" \
  --plot "$tmp/m.png"
[ ! -e "$tmp/m.csv" ] && [ ! -e "$tmp/m.png" ] || fail "a failed report left files"
printf 'not a vdb' >"$tmp/bad.vdb"
expect_line 1 "$tmp/bad.vdb" "$haze" error-report "$tmp/bad.vdb" --csv "$tmp/m.csv" --plot "$tmp/m.png"
[ ! -e "$tmp/m.csv" ] || fail "a failed report left a CSV"
expect_line 2 "--quality and --max-error" "$haze" render "$volumes/cloud.vdb" -o "$tmp/x.exr" \
  --quality final --max-error 1e-3
expect_line 2 "--quality 'best'" "$haze" render "$volumes/cloud.vdb" -o "$tmp/x.exr" --quality best
expect_line 2 "--max-error '0'" "$haze" render "$volumes/cloud.vdb" -o "$tmp/x.exr" --max-error 0
echo '{"volume": {"file": "'"$volumes"'/cloud.vdb"}, "render": {"quality": "best"}}' >"$tmp/q.json"
expect_line 1 "render.quality" "$haze" render "$tmp/q.json" -o "$tmp/x.exr"
echo '{"volume": {"file": "'"$volumes"'/cloud.vdb"}, "render": {"quality": "final",
  "max_error": 1e-3}}' >"$tmp/q.json"
expect_line 1 "give one, not both" "$haze" render "$tmp/q.json" -o "$tmp/x.exr"
[ ! -e "$tmp/x.exr" ] || fail "a refused render wrote its output"

# 2. The report on constant tiles: the CSV's columns, exact's error ~0, march's error falling with
# its step, every level named, and a PNG.
expect_line 0 "" "$haze" error-report "$volumes/tiles.vdb" --res 40x24 --budget 1e-3 \
  --csv "$tmp/r.csv" --plot "$tmp/r.png" --threads 2
header="family,knob,knob_value,estimator,shadow_estimator,shadows,step_voxels,shadow_step_voxels,"
header+="scatter_step_voxels,spp,rgb_rmse,alpha_rmse,work,time_s,front,budget"
[ "$(head -1 "$tmp/r.csv")" = "$header" ] || fail "CSV header: $(head -1 "$tmp/r.csv")"
col() { # the value of column NAME in the row whose family and knob_value are given
  awk -F, -v f="$1" -v k="$2" -v c="$3" 'NR == 1 { for (i = 1; i <= NF; ++i) n[$i] = i; next }
    $1 == f && $3 == k { print $(n[c]); exit }' "$tmp/r.csv"
}
e=$(col exact 0 rgb_rmse)
a=$(col exact 0 alpha_rmse)
check_num "$e < 1e-6 && $a < 1e-6" || fail "exact on tiles: rmse $e, alpha $a, expected ~0"
prev=1
for s in 4 2 1 0.5 0.25; do
  v=$(col march "$s" alpha_rmse)
  check_num "$v <= $prev" || fail "march step $s: alpha rmse $v above the coarser step's $prev"
  prev=$v
done
check_num "$(col march 4 alpha_rmse) > 10 * $(col march 0.25 alpha_rmse)" ||
  fail "march's error does not fall with its step"
[ "$(grep -c ',1$' "$tmp/r.csv")" -eq 4 ] || fail "expected 4 budget rows (3 levels and 1e-3)"
for level in draft preview final budget; do
  grep -qE "^  $level +rmse <=" "$tmp/out.txt" || fail "the report names no best for $level"
done
[ "$(head -c 8 "$tmp/r.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] ||
  fail "the plot is not a PNG"

# 3. The budget in --stats and the header; fixed is the old default; pinned flags stay (self-lit:
# the default look's light would leave shadows to choose). 96x54: over 4096 pixels, so the budget
# calibrates (a smaller frame is its own probe and renders as the reference, part 4).
"$haze" render "$volumes/cloud.vdb" -o "$tmp/b.exr" --res 96x54 --model emission_absorption --quiet --stats \
  --quality final 2>"$tmp/stats"
grep -q '"budget":{"quality":"final","max_error":0.0005,"calibrated":true,"met":true' \
  "$tmp/stats" || fail "--stats lacks the budget: $(cat "$tmp/stats")"
grep -q '"budget_s":' "$tmp/stats" || fail "--stats lacks budget_s"
/usr/bin/python3 - "$tmp/b.exr" <<'PY' || fail "haze:budget missing from the EXR header"
import sys
import OpenImageIO as oiio
spec = oiio.ImageInput.open(sys.argv[1]).spec()
text = spec.getattribute("haze:budget")
assert text and text.startswith("final rgb_rmse<=0.0005: march step"), text
PY
"$haze" render "$volumes/cloud.vdb" -o "$tmp/f.exr" --res 64x36 --model emission_absorption --quiet --quality fixed
"$haze" render "$volumes/cloud.vdb" -o "$tmp/o.exr" --res 64x36 --model emission_absorption --quiet --estimator march \
  --step 0.5
"$haze" compare "$tmp/f.exr" "$tmp/o.exr" | grep -q "rgb rmse 0$" ||
  fail "--quality fixed is not march at step 0.5"
"$haze" render "$volumes/cloud.vdb" -o "$tmp/p.exr" --res 64x36 --model emission_absorption --quiet --stats \
  --estimator march --step 0.7 2>"$tmp/stats"
grep -q '"calibrated":false' "$tmp/stats" && grep -q '"chosen":"march step 0.7"' "$tmp/stats" ||
  fail "pinned estimator and step were not kept: $(cat "$tmp/stats")"

# A sequence has one configuration, the budget's choice on its key frame (the middle one present,
# its frames over 4096 pixels so that it is calibrated):
# frames of different data all carry that frame's choice, probe error included, which a frame
# rendered alone does not; a farm task (--frame) chooses on the same key frame.
mkdir -p "$tmp/seq"
cp "$volumes/fog_sphere.vdb" "$tmp/seq/v.0001.vdb"
cp "$volumes/cloud.vdb" "$tmp/seq/v.0002.vdb"
cp "$volumes/fog_sphere.vdb" "$tmp/seq/v.0003.vdb"
"$haze" render "$tmp/seq/v.####.vdb" -o "$tmp/seq/o.####.exr" --res 96x54 --quiet ||
  fail "a budgeted sequence"
"$haze" render "$tmp/seq/v.####.vdb" -o "$tmp/seq/t.####.exr" --res 96x54 --quiet --frame 3 ||
  fail "one frame of a budgeted sequence"
"$haze" render "$tmp/seq/v.0001.vdb" -o "$tmp/seq/alone.exr" --res 96x54 --quiet ||
  fail "a frame alone"
/usr/bin/python3 - "$tmp/seq" <<'PY' || fail "the sequence's frames do not share one configuration"
import sys
import OpenImageIO as oiio
d = sys.argv[1]
def attrs(name):
    spec = oiio.ImageInput.open(f"{d}/{name}.exr").spec()
    return spec.getattribute("haze:budget"), spec.getattribute("haze:estimator")
frames = [attrs(f"o.000{f}") for f in (1, 2, 3)]
assert frames[0][0] and frames[0][0].startswith("preview"), frames[0]
assert frames[0] == frames[1] == frames[2], frames
assert attrs("t.0003") == frames[0], (attrs("t.0003"), frames[0])
assert attrs("alone")[0] != frames[0][0], ("a frame alone chose as the sequence", attrs("alone"))
PY

# 4. The calibration's cost on a tiny frame, in work units from --stats: a frame of at most 4096
# pixels would be its own probe, whose calibration renders this frame's reference, a dozen trials
# and then the frame (8 to 40 times the frame's work on the bundled scenes and real files); so it
# renders as the reference without calibrating: no calibration work, all the frame's work that of
# the reference alone, and its image the reference's (error 0, within every level).
"$haze" render "$volumes/cloud.vdb" -o "$tmp/tiny.exr" --res 64x40 --quiet --stats 2>"$tmp/tiny.json" ||
  fail "a tiny budgeted frame"
"$haze" render "$volumes/cloud.vdb" -o "$tmp/tiny_ref.exr" --res 64x40 --quiet --stats \
  --estimator reference --shadows marched --reference-subdivisions 1 2>"$tmp/tiny_ref.json" ||
  fail "a tiny reference frame"
/usr/bin/python3 - "$tmp/tiny.json" "$tmp/tiny_ref.json" <<'PY' || fail "a tiny frame's calibration"
import json, sys
tiny, ref = (json.loads(open(p).read().strip().splitlines()[-1]) for p in sys.argv[1:3])
b = tiny["budget"]
assert b["small_frame"] and b["chosen"] == "reference", b
assert b["calibrate_work"] <= 0.25 * tiny["work"], (b["calibrate_work"], tiny["work"])
assert b["calibrate_work"] + tiny["work"] <= 1.0001 * ref["work"], (b, tiny["work"], ref["work"])
PY
"$haze" compare "$tmp/tiny.exr" "$tmp/tiny_ref.exr" | grep -q "rgb rmse 0$" ||
  fail "a tiny frame is not its reference"

# 5. The budget bounds the error as the image is seen, after its exposure: at +3 EV (8 times
# brighter) the RGB RMSE against the reference at the same exposure is still within the level,
# and --stats says the gain it measured with (self-lit: the same holds for the default look's
# auto-exposure, which bench/budget checks on the real files).
for ev in 0 3; do
  "$haze" render "$volumes/cloud.vdb" -o "$tmp/e$ev.exr" --res 96x54 --quiet --stats \
    --model emission_absorption --exposure "$ev" --quality preview 2>"$tmp/e$ev.json" ||
    fail "--exposure $ev"
  "$haze" render "$volumes/cloud.vdb" -o "$tmp/e${ev}_ref.exr" --res 96x54 --quiet \
    --model emission_absorption --exposure "$ev" --estimator reference ||
    fail "reference at --exposure $ev"
  rmse=$("$haze" compare "$tmp/e$ev.exr" "$tmp/e${ev}_ref.exr" --json |
    /usr/bin/python3 -c 'import json, sys; print(json.load(sys.stdin)["rgb_rmse"])')
  check_num "$rmse <= 2e-3" || fail "--exposure $ev: rgb rmse $rmse over the preview budget 2e-3"
done
grep -q '"rgb_gain":1,' "$tmp/e0.json" && grep -q '"rgb_gain":8,' "$tmp/e3.json" ||
  fail "--stats: the budget's gain is not the exposure's: $(grep -o '"rgb_gain":[^,]*' "$tmp"/e?.json)"

finish error_budget
