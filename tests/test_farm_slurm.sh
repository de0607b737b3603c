#!/usr/bin/env bash
# CTest `farm_slurm`: haze farm slurm on a real single-node Slurm cluster started here
# (tests/slurm_cluster.sh, torn down on exit). A 3-frame sequence split into 2 regions per frame
# is submitted as a 6-task array, waited for, and each merged frame must be byte for byte the
# frame of a local `haze render` of the same sequence. Rerunning the array after deleting one
# frame renders only that frame; a Slurm that is not there is one line. Skips (77) without root
# or Slurm. Bounded: every wait has a timeout.
# usage: test_farm_slurm.sh HAZE VOLUME_DIR
set -uo pipefail
haze=$1
volumes=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/support/lib.sh"
on_exit() { bash "$here/slurm_cluster.sh" down "$tmp/cluster" >/dev/null 2>&1; }
conf=$(timeout 60 bash "$here/slurm_cluster.sh" up "$tmp/cluster")
rc=$?
if [ $rc -eq 77 ]; then
  echo "farm_slurm: skipped (no Slurm or not root)"
  exit 77
fi
[ $rc -eq 0 ] || { echo "FAIL: the Slurm cluster did not start (exit $rc)"; exit 1; }
export SLURM_CONF=$conf
mkdir "$tmp/work" && cd "$tmp/work" || exit 1
cp "$volumes/fog_sphere.vdb" smoke.0001.vdb
cp "$volumes/cloud.vdb" smoke.0002.vdb
cp "$volumes/fog_sphere.vdb" smoke.0003.vdb
flags=(--res 48x30 --spp 2 --exposure 0) # regions: an exposure of the whole frame
"$haze" render 'smoke.####.vdb' -o 'local.####.exr' "${flags[@]}" --quiet || fail "local render"

# 3 frames x 2 regions, waited for (sbatch --wait), merged by the last region of each frame.
mkdir farm
timeout 180 "$haze" farm slurm 'smoke.####.vdb' -o 'farm/f.####.exr' --regions 2 --wait \
  --job-name hazetest -- "${flags[@]}" >submit.txt 2>&1 || fail "the farm job: $(cat submit.txt)"
for f in 1 2 3; do
  cmp -s "farm/f.000$f.exr" "local.000$f.exr" ||
    fail "frame $f from the farm differs from the local render"
done
ls farm | grep -q part && fail "region parts left behind: $(ls farm)"
[ "$(ls farm/haze-farm.hazetest/logs | wc -l)" -eq 6 ] ||
  fail "not 6 task logs: $(ls farm/haze-farm.hazetest/logs)"

# Rerunning finishes only what is missing: frame 2 is rendered again, 1 and 3 are left alone.
rm farm/f.0002.exr
touch -d '2000-01-01' farm/f.0001.exr farm/f.0003.exr
timeout 180 "$haze" farm slurm 'smoke.####.vdb' -o 'farm/f.####.exr' --regions 2 --wait \
  --job-name hazetest -- "${flags[@]}" >submit.txt 2>&1 || fail "the rerun: $(cat submit.txt)"
cmp -s farm/f.0002.exr local.0002.exr || fail "frame 2 rerun differs from the local render"
[ "$(stat -c %Y farm/f.0001.exr)" = "$(date -d 2000-01-01 +%s)" ] || fail "the rerun redid frame 1"
# With --skip-existing nothing is left to submit.
"$haze" farm slurm 'smoke.####.vdb' -o 'farm/f.####.exr' -- "${flags[@]}" --skip-existing \
  >submit.txt 2>&1 || fail "a finished sequence: $(cat submit.txt)"
grep -q "nothing to render" submit.txt || fail "a finished sequence was submitted: $(cat submit.txt)"

# A bad sequence fails at submission, before any task: one line, no job.
"$haze" farm slurm 'fluid_####.vdb' -o 'farm/g.####.exr' --wait >submit.txt 2>&1
[ $? -eq 1 ] && grep -q "fluid_####.vdb: no file matches the pattern" submit.txt ||
  fail "a pattern that matches nothing: $(cat submit.txt)"

# A Slurm that does not answer, and one that is not installed.
bash "$here/slurm_cluster.sh" down "$tmp/cluster" >/dev/null 2>&1
timeout 120 "$haze" farm slurm 'smoke.####.vdb' -o 'farm/h.####.exr' -- "${flags[@]}" \
  >submit.txt 2>&1
[ $? -eq 1 ] && grep -q "haze farm: sbatch failed" submit.txt ||
  fail "an unreachable Slurm: $(cat submit.txt)"
PATH=/nonexistent "$haze" farm slurm 'smoke.####.vdb' -o 'farm/h.####.exr' -- "${flags[@]}" \
  >submit.txt 2>&1
[ $? -eq 1 ] && grep -q "cannot run sbatch: No such file or directory (is Slurm installed?" \
  submit.txt || fail "no Slurm: $(cat submit.txt)"

finish farm_slurm
