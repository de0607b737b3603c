#!/usr/bin/python3
"""CTest `layers`: every bundled scene, every estimator, rendered small by haze with AOV layers
and as a deep EXR, then read by OpenImageIO (an independent reader):
  - emission + the light layers = R, G, B to 1e-6 relative; scatter = the light layers;
  - the layers' channels are named layer.channel and the header says what each holds;
  - the deep file flattens (OpenImageIO's flatten, what oiiotool --flatten runs, and OpenImageIO's
    deep samples composited here) to the flat render within 1e-5 per channel; its samples are
    sorted, disjoint, each adds at most the opacity step to the pixel, and as many as haze's
    --stats deep_samples; exrheader reads it;
  - with every AOV layer in the deep samples, OpenImageIO's flatten gives the flat radiance layers,
    and OpenImageIO's deep samples flattened here by each layer's rule (docs/deep.md) every flat
    layer, within 1e-5.
usage: test_layers.py HAZE SCENE_DIR"""
import json
import os
import subprocess
import sys
import tempfile

import OpenImageIO as oiio

HAZE, SCENES = sys.argv[1], sys.argv[2]
RES = "24x14"
STEP = 0.2
# The identities hold for any knobs: keep the scene's (the budget's choice is suite error_budget's).
FIXED = ["--quality", "fixed"]
# The reference's 8 quadrature pieces per cell, each with a shadow ray when lit, made it the
# suite's longest render (10 s at 24x14); 1 piece holds the same identities.
CHEAP = {"reference": ["--reference-subdivisions", "1"]}
failures = []


def run(*args):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(args)}: exit {p.returncode}: {p.stderr.strip()}")
    return p


def read(path):
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise RuntimeError(f"{path}: {oiio.geterror()}")
    spec = inp.spec()
    px = inp.read_image(0, 0, 0, spec.nchannels, "float")
    inp.close()
    names = list(spec.channelnames)
    return spec, {n: px[:, :, i].astype("float64") for i, n in enumerate(names)}


def check(cond, what):
    if not cond:
        failures.append(what)
    return cond


def layers(scene, name, est, tmp):
    out = os.path.join(tmp, f"{name}.{est}.exr")
    stats = run(HAZE, "render", scene, "-o", out, "--res", RES, "--quiet", "--stats",
                "--estimator", est, *FIXED, *CHEAP.get(est, []),
                "--aov", "emission,scatter,light,transmittance,tau,depth_front,depth_back").stderr
    spec, ch = read(out)
    lights = sorted({n.rsplit(".", 1)[0] for n in ch if n.startswith("light.")})
    tag = f"{name} {est}"
    aov = json.loads(stats.strip().splitlines()[-1])["aov_channels"]
    check(aov == len(ch) - 5, f"{tag}: aov_channels {aov} for {len(ch) - 5} AOV channels")
    for layer in ["emission", "scatter", "transmittance", "tau"] + lights:
        check(spec.getattribute(f"haze:aov:{layer}") is not None, f"{tag}: no meaning for {layer}")
    worst = 0.0
    for c in "RGB":
        beauty = ch[c]
        lit = sum((ch[f"{l}.{c}"] for l in lights), 0 * beauty)
        total = ch[f"emission.{c}"] + lit
        err = abs(total - beauty) - 1e-6 * abs(beauty)
        worst = max(worst, float((abs(total - beauty) / (abs(beauty) + 1e-30)).max()))
        check((err <= 1e-12).all(), f"{tag}: {c} != emission + lights (worst {worst:g})")
        check((abs(ch[f"scatter.{c}"] - lit) <= 1e-6 * abs(lit) + 1e-12).all(),
              f"{tag}: scatter.{c} != the light layers")
    return worst, len(lights)


def read_deep(dpath):
    """OpenImageIO's flattening of the deep file (ImageBufAlgo.flatten, what oiiotool --flatten
    runs, in this process: an oiiotool start costs more than these tiny files), and OpenImageIO's
    own deep samples: (flat channels, spec, deep data, channel names, their index)."""
    flat_buf = oiio.ImageBufAlgo.flatten(oiio.ImageBuf(dpath))
    if flat_buf.has_error:
        raise RuntimeError(f"{dpath}: flatten: {flat_buf.geterror()}")
    fspec = flat_buf.spec()
    px = flat_buf.get_pixels(oiio.FLOAT)
    flat = {n: px[:, :, i].astype("float64") for i, n in enumerate(fspec.channelnames)}
    inp = oiio.ImageInput.open(dpath)
    spec = inp.spec()
    dd = inp.read_native_deep_image()
    inp.close()
    names = list(spec.channelnames)
    return flat, spec, dd, names, {n: names.index(n) for n in names}


def deep(scene, name, est, tmp):
    tag = f"{name} {est} deep"
    flat = os.path.join(tmp, f"{name}.flat.exr")
    dpath = os.path.join(tmp, f"{name}.deep.exr")
    common = ["--res", RES, "--quiet", "--spp", "1", "--estimator", est, *FIXED]
    run(HAZE, "render", scene, "-o", flat, *common)
    stats = run(HAZE, "render", scene, "-o", dpath, "--deep-alpha-step", str(STEP), "--stats",
                *common).stderr
    count = json.loads(stats.strip().splitlines()[-1])["deep_samples"]
    run("exrheader", dpath)
    _, ref = read(flat)
    fl, spec, dd, names, idx = read_deep(dpath)
    # OpenImageIO's own flattening.
    for c in "RGBA":
        d = float(abs(fl[c] - ref[c]).max())
        check(d <= 1e-5, f"{tag}: OpenImageIO's flatten {c} differs by {d:g}")
    # OpenImageIO's deep samples, composited here.
    check(names == ["R", "G", "B", "A", "Z", "ZBack"], f"{tag}: channels {names}")
    total, worst = 0, 0.0
    for y in range(spec.height):
        for x in range(spec.width):
            p = y * spec.width + x
            n = dd.samples(p)
            acc, T, back = [0.0] * 4, 1.0, -1.0
            real = 0
            for s in range(n):
                v = {k: dd.deep_value(p, i, s) for k, i in idx.items()}
                if v["A"] == 0 and v["R"] == 0 and v["G"] == 0 and v["B"] == 0 and v["Z"] > 1e38:
                    continue  # the writer's null sample of an empty line
                real += 1
                check(v["Z"] <= v["ZBack"] and v["Z"] >= back, f"{tag}: unsorted at {x},{y}")
                # An opaque sample (a surface, of no depth) cannot be cut: it may add more.
                check(0 <= v["A"] <= 1 and (T * v["A"] <= STEP + 1e-6 or
                                            (v["A"] == 1 and v["Z"] == v["ZBack"])),
                      f"{tag}: sample adds {T * v['A']} opacity at {x},{y}")
                back = v["ZBack"]
                for k, c in enumerate("RGBA"):
                    acc[k] += T * v[c]
                T *= 1 - v["A"]
            total += real
            for k, c in enumerate("RGBA"):
                worst = max(worst, abs(acc[k] - ref[c][y, x]))
    check(worst <= 1e-5, f"{tag}: composited deep samples differ from the flat by {worst:g}")
    check(total == count, f"{tag}: {total} samples read, haze counted {count}")
    check(total > 0 and ref["A"].max() > 0.01, f"{tag}: nothing visible to test")
    return total


ALL_AOVS = "emission,scatter,light,transmittance,tau,depth_front,depth_back,normal,position"


def flatten_by_rule(dd, p, idx, name):
    """One AOV channel of deep pixel p, flattened as docs/deep.md says its layer is."""
    layer = name.rsplit(".", 1)[0]
    acc, T = (1.0 if layer == "transmittance" else 0.0), 1.0
    n = dd.samples(p)
    if layer in ("depth_front", "depth_back"):
        return dd.deep_value(p, idx[name], 0) if n else 3.40282347e38
    for s in range(n):
        v, a = dd.deep_value(p, idx[name], s), dd.deep_value(p, idx["A"], s)
        if layer == "transmittance":
            acc *= v
        elif layer == "tau":
            acc += v
        elif layer in ("normal", "position"):
            if a >= 1.0:
                return v
        else:
            acc += T * v
        T *= 1 - a
    return acc


def deep_aovs(scene, name, tmp):
    tag = f"{name} deep AOVs"
    flat = os.path.join(tmp, f"{name}.aovs.exr")
    dpath = os.path.join(tmp, f"{name}.aovs.deep.exr")
    common = ["--res", RES, "--quiet", "--spp", "1", "--estimator", "exact", "--aov", ALL_AOVS,
              *FIXED]
    run(HAZE, "render", scene, "-o", flat, *common)
    run(HAZE, "render", scene, "-o", dpath, "--deep-alpha-step", str(STEP), *common)
    _, ref = read(flat)
    radiance = [n for n in ref if n.split(".")[0] in ("emission", "scatter", "light")]
    fl, spec, dd, names, idx = read_deep(dpath)
    for c in radiance:
        d = float(abs(fl[c] - ref[c]).max())
        check(d <= 1e-5, f"{tag}: OpenImageIO's flatten {c} differs by {d:g}")
    aovs = [n for n in ref if n not in ("R", "G", "B", "A", "Z")]
    check(sorted(aovs) == sorted(n for n in names if n not in ("R", "G", "B", "A", "Z", "ZBack")),
          f"{tag}: deep channels {names}")
    worst = 0.0
    for y in range(spec.height):
        for x in range(spec.width):
            p = y * spec.width + x
            for c in aovs:
                want = ref[c][y, x]
                got = flatten_by_rule(dd, p, idx, c)
                worst = max(worst, abs(got - want) / max(1.0, abs(want)))
    check(worst <= 1e-5, f"{tag}: flattened by rule, the layers differ by {worst:g}")
    return len(aovs), worst


def usage_errors(tmp):
    """Flags that do not go together: exit 2, one line naming the problem, no file."""
    scene = os.path.join(SCENES, "default.json")
    cases = [(["--aov", "emission,glow"], "glow"),
             (["--deep", "--spp", "2"], "--spp 1"),
             (["--deep", "--spp", "1", "--estimator", "ratio"], "ratio"),
             (["--deep", "--spp", "1", "--compression", "piz"], "none, rle or zips"),
             (["--deep", "--spp", "1", "--compression", "zips"], "uncompressed for now"),
             (["--deep-alpha-step", "0"], "(0, 1]")]
    for flags, says in cases:
        out = os.path.join(tmp, "bad.exr")
        p = subprocess.run([HAZE, "render", scene, "-o", out, "--res", "8x8", "--quiet", *flags],
                           capture_output=True, text=True)
        lines = p.stderr.strip().splitlines()
        check(p.returncode == 2 and len(lines) == 1 and says in lines[0] and
              not os.path.exists(out), f"{flags}: exit {p.returncode}, {p.stderr.strip()!r}")


def main():
    with tempfile.TemporaryDirectory() as tmp:
        usage_errors(tmp)
        scenes = sorted(f for f in os.listdir(SCENES) if f.endswith(".json"))
        for f in scenes:
            name, scene = f[:-5], os.path.join(SCENES, f)
            for est in ["march", "exact", "ratio", "reference"]:
                try:
                    worst, groups = layers(scene, name, est, tmp)
                    print(f"ok: {name} {est}: layers add up (worst {worst:.2g} relative, "
                          f"{groups} light layers)")
                    if est in ("march", "exact"):  # reference composites as exact does
                        n = deep(scene, name, est, tmp)
                        print(f"ok: {name} {est}: deep flattens ({n} samples)")
                    if est == "exact":
                        n, worst = deep_aovs(scene, name, tmp)
                        print(f"ok: {name}: {n} AOV channels in deep samples flatten to the flat "
                              f"layers (worst {worst:.2g})")
                except RuntimeError as e:
                    failures.append(str(e))
        if len(scenes) < 8:
            failures.append(f"only {len(scenes)} bundled scenes")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


sys.exit(main())
