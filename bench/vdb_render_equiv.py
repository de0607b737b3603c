"""OpenVDB's vdb_render on the same physics as a haze single_scatter scene (bench helper).

The mapping is the one scenes/vdb_render.json documents: vdb_render's per-voxel sigma_t is
-absorb + -scatter, haze's sigma_per_voxel; albedo = scatter / sigma_t; vdb_render's -light is the
direction toward the light, haze's directional light travels the other way, with color 4 pi times
vdb_render's (vdb_render has no phase function, haze's isotropic phase is 1 / 4 pi); the camera's
focal_mm / aperture_mm are vdb_render's -focal / -aperture; -gain 0 -cutoff 0 integrate the model
without vdb_render's multiple-scattering fake and early cut-off (haze's t_min 0).
"""
import json
import math
import os
import shutil
import subprocess
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def ensure_vdb_render():
    if shutil.which("vdb_render"):
        return True
    if os.geteuid() == 0:
        subprocess.run(["apt-get", "install", "-y", "-q", "libopenvdb-tools"],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       env=dict(os.environ, DEBIAN_FRONTEND="noninteractive"))
    return shutil.which("vdb_render") is not None


def resolve_volume(scene_path, scene):
    f = scene["volume"]["file"]
    if os.path.isabs(f):
        return f
    for d in (os.path.dirname(os.path.abspath(scene_path)), os.path.join(ROOT, "build", "volumes")):
        p = os.path.join(d, f)
        if os.path.exists(p):
            return p
    raise FileNotFoundError(f)


def flags_for(scene_path, res, step, shadow_step, threads, cutoff=0):
    """vdb_render's flags for the scene's camera, material and directional light (cutoff None:
    vdb_render's default -cutoff)."""
    with open(scene_path) as f:
        s = json.load(f)
    mat, cam = s["material"], s["camera"]
    sigma_t = mat["sigma_per_voxel"]
    albedo = mat.get("albedo", [1, 1, 1])
    scatter = [sigma_t * a for a in albedo]
    absorb = [sigma_t - x for x in scatter]
    light = next(l for l in s["lights"] if l["type"] == "directional")
    d = light["direction"]
    n = math.sqrt(sum(x * x for x in d))
    to_light = [-x / n for x in d]
    color = [c * light.get("intensity", 1.0) / (4 * math.pi) for c in light.get("color", [1, 1, 1])]
    fmt = lambda v: ",".join(f"{x:.9g}" for x in v)
    flags = ["-translate", fmt(cam["eye"]), "-lookat", fmt(cam["lookat"]),
             "-up", fmt(cam.get("up", [0, 1, 0])),
             "-focal", f"{cam.get('focal_mm', 50)}", "-aperture", f"{cam.get('aperture_mm', 41.2136)}",
             "-res", res, "-absorb", fmt(absorb), "-scatter", fmt(scatter),
             "-light", fmt(to_light + color), "-gain", "0",
             "-step", f"{step}", "-shadowstep", f"{shadow_step}", "-cpus", str(threads)]
    if cutoff is not None:
        flags += ["-cutoff", f"{cutoff}"]
    return flags


def args_for(scene_path, out, res, step, shadow_step, threads):
    with open(scene_path) as f:
        s = json.load(f)
    return ["vdb_render", resolve_volume(scene_path, s), out] + flags_for(
        scene_path, res, step, shadow_step, threads)


if __name__ == "__main__":
    # vdb_render_equiv.py SCENE RES STEP SHADOW_STEP THREADS [CUTOFF|default]: prints the flags,
    # one per line (for shell scripts).
    import sys
    a = sys.argv[1:]
    cut = 0 if len(a) < 6 else (None if a[5] == "default" else float(a[5]))
    print("\n".join(flags_for(a[0], a[1], a[2], a[3], a[4], cut)))


def render(scene_path, out, res, step, threads, shadow_step=None):
    """Renders with vdb_render; returns wall seconds."""
    cmd = args_for(scene_path, out, res, step, shadow_step if shadow_step else 2 * step, threads)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0
