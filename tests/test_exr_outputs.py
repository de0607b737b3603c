#!/usr/bin/python3
"""CTest `exr_outputs`: what `haze render` writes, read by OpenImageIO (an independent reader).

Regions (data window inside the display window, pixels bit for bit the full render's), the output
type from -o's extension, every compression OpenEXR 3.1's core writes, the half modes, tiles, and
the header's file names. Each failure prints one line; the exit code is the number of failures.

usage: test_exr_outputs.py HAZE VOLUME_DIR SCENE_DIR   (run with Debian's /usr/bin/python3, which
has python3-openimageio)
"""
import os
import subprocess
import sys

import numpy as np
import OpenImageIO as oiio

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "support"))
from checks import Checks  # noqa: E402

HAZE, VOLUMES, SCENES = (os.path.abspath(a) for a in sys.argv[1:4])
CLOUD = os.path.join(VOLUMES, "cloud.vdb")
check = Checks("exr_outputs")
TMP = check.dir


def haze(*args, cwd=None):
    """Runs haze; returns (exit code, stderr)."""
    p = subprocess.run([HAZE, *args], capture_output=True, text=True, cwd=cwd)
    return p.returncode, p.stderr


def render(out, *flags, src=CLOUD, res="48x27"):
    # A .vdb in the old look: the default look's auto-exposure reads the rendered pixels, so a
    # region alone would be exposed on its own (see README: give --exposure for regions).
    look = ["--model", "emission_absorption"] if src.endswith(".vdb") else []
    rc, err = haze("render", src, "-o", out, "--res", res, "--quiet", *look, *flags)
    check(rc == 0, f"render {out} {flags}: exit {rc}: {err.strip()}")


tmp = check.path


def read(path):
    """(spec, float pixels of the data window as [y, x, channel]) by OpenImageIO."""
    buf = oiio.ImageBuf(path)
    check(not buf.has_error, f"{path}: OpenImageIO cannot read it: {buf.geterror()}")
    return buf.nativespec(), buf.get_pixels(oiio.FLOAT)


def refused(args, code, what, *outputs):
    """haze exits with code, one line on stderr, and writes none of outputs."""
    rc, err = haze(*args)
    check(rc == code, f"{what}: exit {rc}, expected {code}")
    check(len(err.strip().splitlines()) == 1, f"{what}: stderr is not one line: {err!r}")
    for o in outputs:
        check(not os.path.exists(o), f"{what}: wrote {o}")
    left = [f for f in os.listdir(TMP) if ".tmp." in f]
    check(not left, f"{what}: left temporaries {left}")
    return err


# ---- Regions ------------------------------------------------------------------------------
# Full renders and regions of them: the data window sits where asked inside the full display
# window and every channel's samples equal the full render's, bit for bit (jittered spp, and a
# lit scene whose light cache budget hangs on the full image).
cases = [("cloud", CLOUD, ["--spp", "3", "--seed", "5"]),
         ("lit", os.path.join(SCENES, "lit_cloud.json"), ["--shadows", "cached"])]
regions = [(0, 0, 48, 27), (5, 3, 40, 20), (47, 26, 48, 27), (0, 10, 48, 11), (13, 0, 14, 27)]
for name, src, flags in cases:
    render(tmp(f"{name}_full.exr"), *flags, src=src)
    _, full = read(tmp(f"{name}_full.exr"))
    check(full[..., 3].sum() > 1.0, f"{name}: the full render is empty")
    for x0, y0, x1, y1 in (regions if name == "cloud" else regions[1:3]):
        out = tmp(f"{name}_{x0}_{y0}_{x1}_{y1}.exr")
        render(out, *flags, "--region", f"{x0},{y0},{x1},{y1}", src=src)
        spec, px = read(out)
        where = f"{name} region {x0},{y0},{x1},{y1}"
        check((spec.x, spec.y, spec.width, spec.height) == (x0, y0, x1 - x0, y1 - y0),
              f"{where}: data window {spec.x},{spec.y} {spec.width}x{spec.height}")
        check((spec.full_x, spec.full_y, spec.full_width, spec.full_height) == (0, 0, 48, 27),
              f"{where}: display window {spec.full_x},{spec.full_y} "
              f"{spec.full_width}x{spec.full_height}")
        check(list(spec.channelnames) == ["R", "G", "B", "A", "Z"], f"{where}: channels")
        check(np.array_equal(px, full[y0:y1, x0:x1, :]),
              f"{where}: pixels differ from the full render's")
# Half output of a region: the same half values as a half full render.
render(tmp("half_full.exr"), "--half")
render(tmp("half_region.exr"), "--half", "--region", "7,2,30,25")
_, hf = read(tmp("half_full.exr"))
_, hr = read(tmp("half_region.exr"))
check(np.array_equal(hr, hf[2:25, 7:30, :]), "half region: pixels differ from the half full render")
# A region of a scene key, and a region with tiles.
scene = tmp("region_scene.json")
with open(scene, "w") as f:
    f.write('{"volume": {"file": "%s"}, "render": {"resolution": [48, 27], '
            '"region": [4, 5, 20, 9], "tiled": [8, 4], "compression": "piz"}}' % CLOUD)
rc, err = haze("render", scene, "-o", tmp("scene_region.exr"), "--quiet")
check(rc == 0, f"scene region: exit {rc}: {err.strip()}")
spec, px = read(tmp("scene_region.exr"))
check((spec.x, spec.y, spec.width, spec.height) == (4, 5, 16, 4), "scene region: data window")
check((spec.tile_width, spec.tile_height) == (8, 4), "scene tiled: tile size")
check(spec.get_string_attribute("compression") == "piz", "scene compression: not piz")
_, cloud_full = read(tmp("cloud_full.exr"))
render(tmp("plain_full.exr"))
_, plain = read(tmp("plain_full.exr"))
check(np.array_equal(px, plain[5:9, 4:20, :]), "scene region: pixels differ from the full render's")

# Bad regions: one line, exit 2 for a flag (1 for a scene's), nothing written.
for bad in ["0,0,49,27", "0,0,48,28", "3,3,3,9", "9,1,2,5", "1,2,3", "-1,0,4,4", "a,b,c,d",
            "0,0,10,10,"]:
    refused(["render", CLOUD, "-o", tmp("bad.exr"), "--res", "48x27", "--region", bad], 2,
            f"--region {bad}", tmp("bad.exr"))
err = refused(["render", CLOUD, "-o", tmp("bad.exr"), "--res", "48x27", "--region", "40,0,60,5"],
              2, "--region outside", tmp("bad.exr"))
check("outside the 48x27 image" in err, f"--region outside: message {err!r}")
with open(tmp("bad_region.json"), "w") as f:
    f.write('{"volume": {"file": "%s"}, "render": {"resolution": [48, 27], '
            '"region": [0, 0, 50, 5]}}' % CLOUD)
err = refused(["render", tmp("bad_region.json"), "-o", tmp("bad.exr"), "--quiet"], 1,
              "scene region outside", tmp("bad.exr"))
check("bad_region.json" in err and "render.region" in err, f"scene region: message {err!r}")

# ---- Output types ---------------------------------------------------------------------------
render(tmp("out.png"))
with open(tmp("out.png"), "rb") as f:
    check(f.read(8) == b"\x89PNG\r\n\x1a\n", "-o out.png: not a PNG")
spec, _ = read(tmp("out.png"))
check((spec.width, spec.height, spec.nchannels) == (48, 27, 3), "-o out.png: size or channels")
render(tmp("upper.PNG"))
check(oiio.ImageInput.open(tmp("upper.PNG")).format_name() == "png", "-o upper.PNG: not a PNG")
render(tmp("both.exr"), "--png", tmp("both.png"))
check(oiio.ImageInput.open(tmp("both.exr")).format_name() == "openexr", "--png: -o not an EXR")
check(oiio.ImageInput.open(tmp("both.png")).format_name() == "png", "--png: not a PNG")
# A region's PNG is the whole frame, black outside the region.
render(tmp("region.png"), "--region", "10,5,20,15")
spec, px = read(tmp("region.png"))
check((spec.width, spec.height) == (48, 27), "region PNG: not the whole frame")
outside = px.copy()
outside[5:15, 10:20, :] = 0
check(outside.max() == 0 and px[5:15, 10:20, :].max() > 0, "region PNG: not black outside only")
for bad in ["out.tif", "out", "out.exr.gz", "out.exr~"]:
    refused(["render", CLOUD, "-o", tmp(bad), "--res", "8x8"], 2, f"-o {bad}", tmp(bad))
for flag in [["--compression", "zip"], ["--tiled", "16"], ["--half"]]:
    refused(["render", CLOUD, "-o", tmp("x.png"), "--res", "8x8", *flag], 2,
            f"-o x.png {flag}", tmp("x.png"))

# ---- Compressions and half modes --------------------------------------------------------------
# Lossless ones give the reference's samples back bit for bit; PXR24 rounds FLOAT to 24 bits
# (relative 2^-15) and keeps HALF; B44 and B44A (all channels half) match OpenImageIO's own B44
# encoding of the same half samples exactly.
render(tmp("ref.exr"), "--compression", "none")
_, ref = read(tmp("ref.exr"))
render(tmp("ref_half.exr"), "--compression", "none", "--half", "all")
_, ref_half = read(tmp("ref_half.exr"))
for comp in ["none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a"]:
    lossy_half = comp in ("b44", "b44a")
    for half in (["all"] if lossy_half else ["none", "all"]):
        out = tmp(f"c_{comp}_{half}.exr")
        render(out, "--compression", comp, "--half", half)
        spec, px = read(out)
        check(spec.get_string_attribute("compression") == comp, f"{comp}: attribute says "
              f"{spec.get_string_attribute('compression')!r}")
        base = ref_half if half == "all" else ref
        if comp == "pxr24" and half == "none":
            rel = np.abs(px - base) / np.maximum(np.abs(base), 1e-30)
            check(rel.max() <= 2.0 ** -15 and rel.max() > 0, f"pxr24 float: relative error "
                  f"{rel.max()}")
        elif lossy_half:
            spec_o = oiio.ImageSpec(48, 27, 5, oiio.HALF)
            spec_o.channelnames = ("R", "G", "B", "A", "Z")
            spec_o.attribute("compression", comp)
            theirs = tmp(f"oiio_{comp}.exr")
            o = oiio.ImageOutput.create(theirs)
            o.open(theirs, spec_o)
            o.write_image(base)
            o.close()
            _, want = read(theirs)
            check(np.array_equal(px, want), f"{comp}: differs from OpenImageIO's {comp} "
                  f"(max {np.abs(px - want).max()})")
            check(np.abs(px - base).max() > 0, f"{comp}: lossless on a render? suspicious")
        else:
            check(np.array_equal(px, base), f"{comp} half {half}: not bit-exact "
                  f"(max {np.abs(px - base).max()})")
for comp in ["dwaa", "dwab"]:
    err = refused(["render", CLOUD, "-o", tmp("dwa.exr"), "--res", "8x8", "--compression", comp],
                  2, f"--compression {comp}", tmp("dwa.exr"))
    check("cannot write" in err, f"{comp}: message {err!r}")
refused(["render", CLOUD, "-o", tmp("b44.exr"), "--res", "8x8", "--compression", "b44", "--half"],
        2, "b44 with float Z", tmp("b44.exr"))
refused(["render", CLOUD, "-o", tmp("zz.exr"), "--res", "8x8", "--compression", "zip16"], 2,
        "--compression zip16", tmp("zz.exr"))

# Half modes: the channel types, and half values that are the float render rounded.
types = {"none": ["float"] * 5, "color": ["half"] * 4 + ["float"], "all": ["half"] * 5}
for mode, want in types.items():
    out = tmp(f"half_{mode}.exr")
    render(out, "--half", mode)
    spec, px = read(out)
    got = [str(spec.channelformat(c)) for c in range(spec.nchannels)]
    check(got == want, f"--half {mode}: channel types {got}")
    rounded = np.minimum(ref, 65504.0).astype(np.float16).astype(np.float32) \
        if mode != "none" else ref
    if mode == "color":
        rounded[..., 4] = ref[..., 4]
    if mode == "all":  # Z far (3.4e38) is clamped to the half range, not made inf
        rounded[..., 4] = np.minimum(ref[..., 4], 65504.0).astype(np.float16).astype(np.float32)
    check(np.array_equal(px, rounded), f"--half {mode}: samples are not the float render rounded")
render(tmp("half_bare.exr"), "--half")
spec, _ = read(tmp("half_bare.exr"))
check([str(spec.channelformat(c)) for c in range(5)] == types["color"], "--half alone is not color")
refused(["render", CLOUD, "-o", tmp("hh.exr"), "--res", "8x8", "--half", "depth"], 2,
        "--half depth (taken as the input)", tmp("hh.exr"))

# ---- Tiles ----------------------------------------------------------------------------------------
for tiles, (tw, th) in [("16", (16, 16)), ("16x8", (16, 8)), ("5x3", (5, 3)), ("64", (64, 64))]:
    out = tmp(f"tiled_{tiles}.exr")
    render(out, "--tiled", tiles)
    spec, px = read(out)
    check((spec.tile_width, spec.tile_height) == (tw, th), f"--tiled {tiles}: tiles "
          f"{spec.tile_width}x{spec.tile_height}")
    check(np.array_equal(px, plain), f"--tiled {tiles}: pixels differ from the scanline render")
for bad in ["0", "16x", "x8", "16x0", "65537", "-4"]:
    refused(["render", CLOUD, "-o", tmp("t.exr"), "--res", "8x8", "--tiled", bad], 2,
            f"--tiled {bad}", tmp("t.exr"))

# ---- Names in the header --------------------------------------------------------------------------
# The input as given on the command line, the volume as the scene names it: no absolute paths.
rc, err = haze("render", "cloud.vdb", "-o", tmp("rel.exr"), "--res", "8x8", "--quiet",
               cwd=VOLUMES)
check(rc == 0, f"relative input: exit {rc}: {err}")
spec, _ = read(tmp("rel.exr"))
check(spec.get_string_attribute("haze:input") == "cloud.vdb",
      f"haze:input is {spec.get_string_attribute('haze:input')!r}")
check(spec.get_string_attribute("haze:volume") == "cloud.vdb grid 'density'",
      f"haze:volume is {spec.get_string_attribute('haze:volume')!r}")
want_input = os.path.join(os.path.basename(SCENES), "lit_cloud.json")
rc, err = haze("render", want_input, "-o", tmp("rel_scene.exr"), "--res", "8x8", "--quiet",
               cwd=os.path.dirname(os.path.abspath(SCENES)))
check(rc == 0, f"relative scene: exit {rc}: {err}")
spec, _ = read(tmp("rel_scene.exr"))
check(spec.get_string_attribute("haze:input") == want_input,
      f"scene haze:input is {spec.get_string_attribute('haze:input')!r}")
check(not spec.get_string_attribute("haze:volume").startswith("/"),
      f"scene haze:volume is absolute: {spec.get_string_attribute('haze:volume')!r}")

check.finish()
