#!/usr/bin/python3
"""CTest `default_look`: `haze render FILE.vdb -o OUT.exr` with no other flag is a lit preview on
every shared test volume and real file (docs/default_look.md), read back with OpenImageIO.

A frame passes when (measured on the EXR's R, G, B, A):
  - the volume covers at least 0.3% of the frame (alpha > 0.02; cloud_sparse is scattered puffs),
  - of the covered pixels at least 60% are neither dark (Rec. 709 luminance < 0.01) nor clipped
    (any of R, G, B >= 1), and at most 5% are clipped,
  - every value is finite;
and the auto-exposure put the 97th luminance percentile of the covered pixels at 0.8.
A level set is drawn as its surface (its own default light, no exposure): it must not be blank,
black or clipped either, and the header says it is a surface.

usage: test_default_look.py HAZE SHARED_DATA_DIR
"""
import math
import os
import subprocess
import sys
import tempfile

import OpenImageIO as oiio

RES = "96x54"
FAILS = []


def check(ok, what):
    if not ok:
        FAILS.append(what)
        print("FAIL:", what)


def render(haze, vdb, out, *flags):
    cmd = [haze, "render", vdb, "-o", out, "--res", RES, "--quiet", *flags]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def read(path):
    inp = oiio.ImageInput.open(path)
    spec = inp.spec()
    px = inp.read_image(0, 0, 0, spec.nchannels, "float")
    look = spec.getattribute("haze:look")
    material = spec.getattribute("haze:material")
    if spec.getattribute("haze:surface") is not None:
        look = "surface: " + spec.getattribute("haze:surface")
    inp.close()
    names = list(spec.channelnames)
    chans = {n: px[:, :, i].ravel().tolist() for i, n in enumerate(names)}
    return chans, look, material


def measure(chans):
    r, g, b, a = chans["R"], chans["G"], chans["B"], chans["A"]
    n = len(a)
    finite = all(math.isfinite(v) for c in (r, g, b, a) for v in c)
    covered = [i for i in range(n) if a[i] > 0.02]
    lum = [0.2126 * r[i] + 0.7152 * g[i] + 0.0722 * b[i] for i in covered]
    clipped = sum(1 for i in covered if max(r[i], g[i], b[i]) >= 1.0)
    good = sum(1 for k, i in enumerate(covered) if lum[k] >= 0.01 and max(r[i], g[i], b[i]) < 1.0)
    m = max(len(covered), 1)
    lum.sort()
    p97 = lum[int(0.97 * (len(lum) - 1) + 0.5)] if lum else 0.0
    return {"finite": finite, "covered": len(covered) / n, "good": good / m,
            "clipped": clipped / m, "p97": p97}


def main():
    haze, data = sys.argv[1], sys.argv[2]
    files = []
    for d in (data, os.path.join(data, "real")):
        if os.path.isdir(d):
            files += sorted(os.path.join(d, f) for f in os.listdir(d) if f.endswith(".vdb"))
    if not files:
        print("no shared data at", data, "- skipped")
        return 0
    tmp = tempfile.mkdtemp(prefix="haze_look_")
    print(f"{'file':28} {'covered':>8} {'good':>6} {'clipped':>8} {'p97':>7}  look")
    for vdb in files:
        name = os.path.basename(vdb)[:-4]
        out = os.path.join(tmp, name + ".exr")
        r = render(haze, vdb, out)
        check(r.returncode == 0, f"{name}: exit {r.returncode}: {r.stderr.strip()}")
        if r.returncode != 0:
            continue
        chans, look, _ = read(out)
        m = measure(chans)
        print(f"{name:28} {m['covered']:8.3f} {m['good']:6.3f} {m['clipped']:8.3f} "
              f"{m['p97']:7.4f}  {look}")
        check(m["finite"], f"{name}: a value is not finite")
        check(m["covered"] >= 0.003, f"{name}: covers {m['covered']:.3f} of the frame")
        check(m["good"] >= 0.6, f"{name}: only {m['good']:.3f} of the covered pixels are exposed")
        check(m["clipped"] <= 0.05, f"{name}: {m['clipped']:.3f} of the covered pixels clip")
        if look is not None and look.startswith("surface: "):
            continue  # a level set: the surface's own light, not the fog's exposure
        check(abs(m["p97"] - 0.8) < 0.02, f"{name}: 97th percentile {m['p97']:.4f}, not 0.8")
        check(look is not None and look.startswith("lit preview") and "exposure" in look,
              f"{name}: haze:look is {look!r}")

    # The up axis from what the file says, and --up-axis over it.
    expect = {"openvdb_smoke1": "up +y (creator 'Houdini", "blender_fire_0050": "up +z (Blender",
              "usd_densityAndHeat": "up +z (the data is taller in z"}
    for name, want in expect.items():
        path = os.path.join(tmp, name + ".exr")
        if os.path.exists(path):
            look = read(path)[1]
            check(want in look, f"{name}: haze:look {look!r} does not say {want!r}")
    vdb = os.path.join(data, "sphere_fog.vdb")
    if os.path.exists(vdb):
        z = os.path.join(tmp, "z.exr")
        check(render(haze, vdb, z, "--up-axis", "z").returncode == 0, "--up-axis z failed")
        check("up +z (--up-axis)" in read(z)[1], "--up-axis z: not in haze:look")
        # --exposure replaces the automatic one: +1 stop is exactly twice the radiance of 0.
        e0, e1 = os.path.join(tmp, "e0.exr"), os.path.join(tmp, "e1.exr")
        render(haze, vdb, e0, "--exposure", "0")
        render(haze, vdb, e1, "--exposure", "1")
        c0, l0, _ = read(e0)
        c1, l1, _ = read(e1)
        check(max(c0["R"]) > 0.05, "--exposure 0: the image is black")
        check(all(abs(2 * x - y) <= 1e-6 * max(1.0, y) for x, y in zip(c0["R"], c1["R"])),
              "--exposure 1 is not twice --exposure 0")
        check(c0["A"] == c1["A"], "--exposure changed alpha")
        check("exposure +1.000 EV (--exposure)" in l1, f"--exposure 1: haze:look {l1!r}")
        # The preview's shadows come from a light cache, unless a shadow estimator or step asks
        # for shadow rays (the cache would ignore them).
        for flags, want in ((["--quality", "fixed"], "shadows=cached"),
                            (["--quality", "fixed", "--shadow-estimator", "exact"],
                             "shadows=marched"),
                            (["--quality", "fixed", "--shadow-step", "1"], "shadows=marched"),
                            (["--quality", "fixed", "--shadow-estimator", "exact", "--shadows",
                              "cached"], "shadows=cached")):
            sh = os.path.join(tmp, "sh.exr")
            check(render(haze, vdb, sh, *flags).returncode == 0, f"{flags} failed")
            inp = oiio.ImageInput.open(sh)
            est = inp.spec().getattribute("haze:estimator") or ""
            inp.close()
            check(want in est.split(), f"{flags}: haze:estimator {est!r} does not say {want}")
        # The old look: emission-absorption, 0.05 per voxel, no exposure, no haze:look.
        old = os.path.join(tmp, "old.exr")
        check(render(haze, vdb, old, "--model", "emission_absorption").returncode == 0,
              "--model emission_absorption failed")
        c, look, material = read(old)
        check(look is None, f"--model emission_absorption still has haze:look {look!r}")
        check(material.startswith("emission_absorption"), f"old look material {material!r}")
        # --density-scale multiplies the automatic sigma.
        d2 = os.path.join(tmp, "d2.exr")
        render(haze, vdb, d2, "--density-scale", "2", "--exposure", "0")
        sig = lambda m: float(m.split("sigma=")[1].split()[0])
        check(abs(sig(read(d2)[2]) / sig(read(e0)[2]) - 2.0) < 1e-4, "--density-scale 2")
        # The automatic exposure scales the radiance layers and the deep samples with R, G, B:
        # emission + the light layers stay the beauty, and the deep file flattens to the flat one.
        flat, dp = os.path.join(tmp, "aov.exr"), os.path.join(tmp, "aov.deep.exr")
        fl = os.path.join(tmp, "aov.flat.exr")
        layers = ["--spp", "1", "--aov", "emission,scatter,light"]
        render(haze, vdb, flat, *layers)
        render(haze, vdb, dp, *layers)
        subprocess.run(["oiiotool", dp, "--flatten", "-d", "float", "-o", fl], check=True)
        c, look, _ = read(flat)
        f, _, _ = read(fl)
        check("auto" in look, f"layers: haze:look {look!r} has no automatic exposure")
        lights = sorted({n.rsplit(".", 1)[0] for n in c if n.startswith("light.")})
        for ch in "RGB":
            total = [sum(v) for v in zip(c[f"emission.{ch}"], *(c[f"{l}.{ch}"] for l in lights))]
            check(all(abs(t - b) <= 1e-5 * max(1.0, b) for t, b in zip(total, c[ch])),
                  f"exposed layers: emission + lights != {ch}")
            for name in [ch, f"scatter.{ch}"] + [f"{l}.{ch}" for l in lights]:
                check(all(abs(x - y) <= 1e-5 * max(1.0, y) for x, y in zip(f[name], c[name])),
                      f"exposed deep: flattened {name} differs from the flat file")
    subprocess.run(["rm", "-rf", tmp])
    print("default_look:", "FAILED" if FAILS else "ok", f"({len(FAILS)} failures)")
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
