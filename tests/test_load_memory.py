#!/usr/bin/env python3
"""CTest `load_memory`: loading a grid costs about one grid of memory, not OpenVDB's and haze's
copies together, nor the file's bytes beside OpenVDB's grid.

test_load_memory.py HAZE BENCH_UPSAMPLE VOLUME_DIR

A fully dense box (the generated 128^3 noise box upsampled 2x by OpenVDB: 80 MB in OpenVDB, a
59 MB file) is rendered at 16x9, and its --stats peak_rss_bytes less that of a render of a tiny
file (the process's own libraries and buffers) must stay within 1.3x OpenVDB's memUsage() of the
grid. Converting without freeing OpenVDB's leaves behind peaks near 2x (both trees at once);
holding the file's bytes while OpenVDB parses them near 1.7x. Memory, not time: the numbers do not
depend on the machine's load.
"""
import json
import os
import subprocess
import sys
import tempfile


def peak(haze, vdb, out):
    p = subprocess.run([haze, "render", vdb, "-o", out, "--res", "16x9", "--estimator", "march",
                        "--step", "4", "--threads", "2", "--quiet", "--stats"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"load_memory: haze render {vdb} exited {p.returncode}: {p.stderr.strip()}")
    stats = json.loads([ln for ln in p.stderr.splitlines() if ln.startswith("{")][-1])
    return stats["peak_rss_bytes"]


def main():
    haze, upsample, volumes = sys.argv[1:4]
    with tempfile.TemporaryDirectory() as tmp:
        box = os.path.join(tmp, "dense.vdb")
        subprocess.run([upsample, os.path.join(volumes, "noise_box.vdb"), box, "2"], check=True,
                       stdout=subprocess.DEVNULL)
        info = json.loads(subprocess.run([haze, "info", box, "--json"], capture_output=True,
                                         text=True, check=True).stdout)["grids"][0]
        openvdb = info["openvdb_memory_bytes"]
        out = os.path.join(tmp, "o.exr")
        base = min(peak(haze, os.path.join(volumes, "root_tile.vdb"), out) for _ in range(2))
        big = min(peak(haze, box, out) for _ in range(2))
    ratio = (big - base) / openvdb
    print(f"load_memory: dense box: OpenVDB {openvdb / 1e6:.1f} MB, haze tree "
          f"{info['memory_bytes'] / 1e6:.1f} MB; peak {big / 2**20:.1f} MiB against "
          f"{base / 2**20:.1f} MiB for a tiny file: {ratio:.2f}x OpenVDB's grid")
    if info["memory_bytes"] > openvdb:
        sys.exit(f"load_memory: haze's tree ({info['memory_bytes']} B) is larger than OpenVDB's "
                 f"memUsage ({openvdb} B)")
    if ratio > 1.3:
        sys.exit(f"load_memory: the load peaks at {ratio:.2f}x OpenVDB's grid (at most 1.3x)")


if __name__ == "__main__":
    main()
