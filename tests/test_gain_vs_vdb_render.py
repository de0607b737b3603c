"""haze's --gain against vdb_render's -gain on the same lit fog sphere: the same brightening.

Both render the generated fog sphere (78 voxels across) with one directional light and the same
camera and per-voxel coefficients, at gain 0 and 0.2 (vdb_render: -cutoff 0, steps of half a voxel
so that its shadow sums approach the integral; haze: exact, with exact shadows). The model differs
in how each integrates (vdb_render sums rectangles, haze integrates the cells), so the images are
compared through their brightening, gain 0.2 over gain 0: its mean over the image must agree to
1%, and per pixel (where alpha > 0.2) its median to 1%. Measured: 1.531 against 1.533, median
0.15%. Skipped (77) when vdb_render is not installed.

  test_gain_vs_vdb_render.py HAZE VOLUME_DIR
"""
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import OpenImageIO as oiio

RES = "64x48"
CAMERA = [("translate", "eye", "0,0,200"), ("lookat", "lookat", "0,0,0"), ("up", "up", "0,1,0"),
          ("focal", "focal", "50"), ("aperture", "aperture", "41.2136")]
MEDIUM = [("absorb", "0.02,0.02,0.02"), ("scatter", "0.08,0.08,0.08"),
          ("light", "1,1,0.5,0.7,0.7,0.7"), ("cutoff", "0")]


def pixels(path):
    buf = oiio.ImageBuf(path)
    if buf.has_error:
        raise RuntimeError(f"{path}: {buf.geterror()}")
    return buf.get_pixels(oiio.FLOAT)


def vdb_render(volume, out, gain):
    cmd = ["vdb_render", volume, out, "-res", RES, "-step", "0.5", "-shadowstep", "0.5",
           "-gain", str(gain), "-cpus", "2"]
    for flag, _, v in CAMERA:
        cmd += ["-" + flag, v]
    for flag, v in MEDIUM:
        cmd += ["-" + flag, v]
    subprocess.run(cmd, check=True, capture_output=True)
    return pixels(out)


def haze(exe, volume, out, gain):
    cmd = [exe, "render", volume, "-o", out, "--res", RES, "--quality", "fixed", "--estimator",
           "exact", "--shadow-estimator", "exact", "--exposure", "0", "--density-scale", "1",
           "--threads", "2", "--quiet", "--gain", str(gain)]
    for _, flag, v in CAMERA:
        cmd += ["--" + flag, v]
    for flag, v in MEDIUM:
        cmd += ["--" + flag, v]
    subprocess.run(cmd, check=True, capture_output=True)
    return pixels(out)


def main():
    exe, volumes = sys.argv[1], sys.argv[2]
    if shutil.which("vdb_render") is None:
        print("vdb_render not installed (libopenvdb-tools) - skipped")
        return 77
    volume = os.path.join(volumes, "fog_sphere.vdb")
    with tempfile.TemporaryDirectory() as d:
        v0, v2 = (vdb_render(volume, os.path.join(d, f"v{g}.exr"), g) for g in (0, 0.2))
        h0, h2 = (haze(exe, volume, os.path.join(d, f"h{g}.exr"), g) for g in (0, 0.2))
    ok = True
    mean_v = v2[..., :3].mean() / v0[..., :3].mean()
    mean_h = h2[..., :3].mean() / h0[..., :3].mean()
    print(f"brightening by gain 0.2, mean RGB: vdb_render {mean_v:.4f}, haze {mean_h:.4f}")
    if not (mean_v > 1.1 and abs(mean_h / mean_v - 1) < 0.01):
        print("FAIL: the mean brightening differs by more than 1% (or vdb_render's is none)")
        ok = False
    mask = v0[..., 3] > 0.2
    if mask.sum() < 100 or not np.all(h0[..., 0][mask] > 0) or not np.all(v0[..., 0][mask] > 0):
        print(f"FAIL: {mask.sum()} lit pixels, some black")
        return 1
    ratio = (h2[..., 0][mask] / h0[..., 0][mask]) / (v2[..., 0][mask] / v0[..., 0][mask])
    med = float(np.median(np.abs(ratio - 1)))
    print(f"per pixel ({mask.sum()} with alpha > 0.2): median |haze/vdb_render - 1| of the "
          f"brightening {med:.4f}, largest {float(np.abs(ratio - 1).max()):.4f}")
    if not med < 0.01:
        print("FAIL: the per-pixel brightening differs by more than 1% (median)")
        ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
