#!/usr/bin/python3
"""CTest `compare_windows`: `haze compare` on data windows, multi-part and tiled files, and its
--warn/--fail exit codes, against `oiiotool --diff` (OpenImageIO) on the same pairs.

The files come from `haze render` and from OpenImageIO itself (shifted copies, multi-part files).
Each failure prints one line; the exit code is the number of failures.

usage: test_compare_windows.py HAZE VOLUME_DIR   (Debian's /usr/bin/python3, with OpenImageIO)
"""
import json
import os
import re
import subprocess
import sys

import numpy as np
import OpenImageIO as oiio

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "support"))
from checks import Checks  # noqa: E402

HAZE, VOLUMES = (os.path.abspath(a) for a in sys.argv[1:3])
CLOUD = os.path.join(VOLUMES, "cloud.vdb")
check = Checks("compare_windows")
TMP = check.dir
tmp = check.path


def run(*args):
    p = subprocess.run(list(args), capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def render(out, *flags):
    rc, _, err = run(HAZE, "render", CLOUD, "-o", out, "--res", "48x27", "--quiet", *flags)
    check(rc == 0, f"render {out}: exit {rc}: {err.strip()}")


def compare(a, b, *flags):
    """(exit code, parsed JSON or None, stderr) of haze compare --json."""
    rc, out, err = run(HAZE, "compare", a, b, "--json", *flags)
    try:
        return rc, json.loads(out) if out.strip() else None, err
    except ValueError:
        check(False, f"compare {a} {b}: not JSON: {out!r}")
        return rc, None, err


def oiio_diff(a, b, channels="R,G,B,A"):
    """oiiotool --diff's mean, RMS and max error over channels, on the union of the windows."""
    _, out, _ = run("oiiotool", a, "--ch", channels, b, "--ch", channels, "--diff")
    rms = re.search(r"RMS error = ([0-9.eE+-]+)", out)
    mx = re.search(r"Max error\s+= ([0-9.eE+-]+)", out)
    if rms is None and mx is None and out.strip().endswith("PASS"):
        return 0.0, 0.0  # identical: oiiotool prints no figures
    check(rms is not None and mx is not None, f"oiiotool --diff {a} {b}: no figures in {out!r}")
    return float(rms.group(1)) if rms else None, float(mx.group(1)) if mx else None


def pooled_rmse(part, names):
    """The RMS over the named channels and pixels, as oiiotool pools it."""
    ch = part["channels"]
    total = sum(ch[n]["compared"] for n in names)
    return (sum(ch[n]["rmse"] ** 2 * ch[n]["compared"] for n in names) / total) ** 0.5


def close(x, y, rel=1e-4, abs_=1e-7):
    return abs(x - y) <= rel * max(abs(x), abs(y)) + abs_


def agrees(a, b, what, channels=("R", "G", "B", "A")):
    """haze compare's max |A-B| and pooled RMSE equal oiiotool --diff's on the pair."""
    rc, j, err = compare(a, b, "--channels", ",".join(channels))
    check(rc == 0 and j is not None, f"{what}: exit {rc}: {err.strip()}")
    if j is None:
        return None
    rms, mx = oiio_diff(a, b, ",".join(channels))
    check(mx is not None and close(j["max_abs"], mx),
          f"{what}: max_abs {j['max_abs']} vs oiiotool's {mx}")
    check(rms is not None and close(pooled_rmse(j, channels), rms),
          f"{what}: rmse {pooled_rmse(j, channels)} vs oiiotool's {rms}")
    return j


render(tmp("a.exr"))
render(tmp("thick.exr"), "--sigma", "40")
render(tmp("region.exr"), "--region", "8,4,24,20")
render(tmp("tiled.exr"), "--tiled", "16x8")
render(tmp("tiled_region.exr"), "--tiled", "8", "--region", "8,4,24,20", "--compression", "piz")

# A copy whose data window is shifted by 10 pixels (same display window): not the same image.
subprocess.run(["oiiotool", tmp("a.exr"), "--origin", "+10+0", "-o", tmp("shifted.exr")],
               check=True)
spec = oiio.ImageInput.open(tmp("shifted.exr")).spec()
check((spec.x, spec.full_width) == (10, 48), "oiiotool did not shift the data window")
j = agrees(tmp("a.exr"), tmp("shifted.exr"), "shifted by 10")
if j is not None:
    check(j["rgb_rmse"] > 1e-3, f"shifted by 10: rgb_rmse {j['rgb_rmse']}, expected clearly > 0")
    check(j["window"] == [0, 0, 57, 26], f"shifted by 10: union window {j['window']}")
    check(j["width"] == 58, f"shifted by 10: width {j['width']}")

# Other pairs: a different render, a region against the full frame (zero outside the region),
# tiled against scanline (identical), a tiled region against a scanline region.
agrees(tmp("a.exr"), tmp("thick.exr"), "another sigma")
j = agrees(tmp("a.exr"), tmp("region.exr"), "region vs full")
if j is not None:
    a = oiio.ImageBuf(tmp("a.exr")).get_pixels(oiio.FLOAT)
    outside = a.copy()
    outside[4:20, 8:24, :] = 0
    check(outside[..., 0].max() > 1e-3, "region vs full: nothing visible outside the region")
    check(close(j["channels"]["R"]["max_abs"], float(outside[..., 0].max())),
          "region vs full: R max_abs is not the full render's largest R outside the region")
j = agrees(tmp("a.exr"), tmp("tiled.exr"), "tiled vs scanline", ("R", "G", "B", "A", "Z"))
check(j is not None and j["max_abs"] == 0, "tiled vs scanline: not identical")
j = agrees(tmp("region.exr"), tmp("tiled_region.exr"), "tiled region vs region")
check(j is not None and j["max_abs"] == 0 and j["window"] == [8, 4, 23, 19],
      "tiled region vs region: not identical, or the wrong window")

# Display windows that differ are refused, naming the file, exit 1.
render(tmp("small.exr"), "--res", "24x27")
rc, _, err = compare(tmp("a.exr"), tmp("small.exr"))
check(rc == 1 and "small.exr: size 24x27 differs from 48x27" in err, f"sizes: {rc} {err!r}")

# ---- Multi-part files --------------------------------------------------------------------------


def write_parts(path, parts):
    """A multi-part EXR of (name, pixels [h, w, 4] RGBA float) by OpenImageIO."""
    specs = []
    for name, px in parts:
        s = oiio.ImageSpec(px.shape[1], px.shape[0], 4, oiio.FLOAT)
        s.channelnames = ("R", "G", "B", "A")
        s.attribute("oiio:subimagename", name)
        specs.append(s)
    out = oiio.ImageOutput.create(path)
    check(out.open(path, tuple(specs)), f"{path}: {out.geterror()}")
    for k, (_, px) in enumerate(parts):
        if k > 0:
            out.open(path, specs[k], "AppendSubimage")
        out.write_image(px)
    out.close()


rng = np.random.default_rng(4)
beauty = rng.random((9, 13, 4), dtype=np.float32)
extra = rng.random((9, 13, 4), dtype=np.float32)
changed = extra.copy()
changed[3, 5, 1] += 0.25
write_parts(tmp("m1.exr"), [("beauty", beauty), ("extra", extra)])
write_parts(tmp("m2.exr"), [("extra", changed), ("beauty", beauty)])  # other order, by name
write_parts(tmp("m3.exr"), [("beauty", beauty), ("other", extra)])
check(oiio.ImageInput.open(tmp("m1.exr")).spec().get_int_attribute("oiio:subimages") == 2,
      "m1.exr is not two parts")
rc, j, err = compare(tmp("m1.exr"), tmp("m2.exr"))
check(rc == 0 and j is not None and set(j.get("parts", {})) == {"beauty", "extra"},
      f"multi-part: exit {rc}, {err.strip()}, parts {j and list(j.get('parts', {}))}")
if j is not None and "parts" in j:
    check(j["parts"]["beauty"]["channels"]["G"]["max_abs"] == 0, "multi-part: beauty differs")
    g = j["parts"]["extra"]["channels"]["G"]["max_abs"]
    check(close(g, 0.25, 1e-6), f"multi-part: extra G max_abs {g}, expected 0.25")
    check(close(j["max_abs"], 0.25, 1e-6), f"multi-part: overall max_abs {j['max_abs']}")
rc, _, err = compare(tmp("m1.exr"), tmp("m3.exr"))
check(rc == 1 and "no part named 'extra'" in err and len(err.strip().splitlines()) == 1,
      f"part names differ: exit {rc}, {err!r}")
write_parts(tmp("single.exr"), [("beauty", beauty)])
rc, _, err = compare(tmp("m1.exr"), tmp("single.exr"))
check(rc == 1 and "1 parts" in err and len(err.strip().splitlines()) == 1,
      f"multi vs single part: exit {rc}, {err!r}")
rc, out, err = run(HAZE, "compare", tmp("m1.exr"), tmp("m2.exr"))
check(rc == 0 and "part 'beauty'" in out and "part 'extra'" in out, f"multi-part table: {out!r}")
rc, _, err = compare(tmp("m1.exr"), tmp("m2.exr"), "--diff", tmp("d.png"))
check(rc == 1 and not os.path.exists(tmp("d.png")), f"multi-part --diff: exit {rc}, {err!r}")

# ---- Thresholds ---------------------------------------------------------------------------------
# On the max |A-B| over every compared channel and part: 0 ok, 3 above --warn, 4 above --fail.
rc, j, _ = compare(tmp("a.exr"), tmp("thick.exr"))
big = j["max_abs"] if j else 1.0
check(big > 1e-3, f"thresholds: the pair differs by only {big}")
for flags, want, verdict in [
        (["--fail", str(big * 2)], 0, "ok"),
        (["--warn", str(big * 2), "--fail", str(big * 4)], 0, "ok"),
        (["--warn", str(big / 2), "--fail", str(big * 2)], 3, "warn"),
        (["--warn", str(big / 2)], 3, "warn"),
        (["--fail", str(big / 2)], 4, "fail"),
        (["--warn", str(big / 4), "--fail", str(big / 2)], 4, "fail")]:
    rc, j, err = compare(tmp("a.exr"), tmp("thick.exr"), *flags)
    check(rc == want and j is not None and j.get("verdict") == verdict,
          f"{flags}: exit {rc} verdict {j and j.get('verdict')}, expected {want} {verdict}")
rc, j, _ = compare(tmp("a.exr"), tmp("a.exr"), "--fail", "0")
check(rc == 0 and j["verdict"] == "ok", f"identical with --fail 0: exit {rc}")
rc, j, _ = compare(tmp("a.exr"), tmp("shifted.exr"), "--fail", "0")
check(rc == 4, f"shifted copy with --fail 0: exit {rc}, expected 4")
rc, out, _ = run(HAZE, "compare", tmp("a.exr"), tmp("thick.exr"), "--fail", str(big / 2))
check(rc == 4 and out.strip().splitlines()[-1].startswith("fail: max |A-B|"),
      f"table verdict line: {out.strip().splitlines()[-1:]}")
for bad in [["--fail", "-1"], ["--warn", "x"], ["--warn", "2", "--fail", "1"], ["--fail"],
            ["--fail", "nan"]]:
    rc, _, err = run(HAZE, "compare", tmp("a.exr"), tmp("thick.exr"), *bad)
    check(rc == 2 and len(err.strip().splitlines()) == 1, f"{bad}: exit {rc}, {err!r}")

# A sample finite in one file only exceeds any threshold.
nan = beauty.copy()
nan[0, 0, 0] = np.nan
write_parts(tmp("nan.exr"), [("beauty", nan)])
rc, j, _ = compare(tmp("single.exr"), tmp("nan.exr"), "--fail", "1e30")
check(rc == 4 and j is not None and j["nonfinite_mismatch"] == 1,
      f"NaN in one file: exit {rc}, mismatch {j and j['nonfinite_mismatch']}")

check.finish()
