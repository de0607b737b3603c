#!/usr/bin/env python3
"""CTest `layering`: the object files of the core, the bridge and the CLI depend on each other one
way. File A depends on file B when A uses a symbol B defines (read with nm), so this sees calls
and data, not just includes. Fails on any dependency cycle between files, and on any file that
uses a file of a higher layer (cli -> scene -> render -> integrator -> hdda/sampler -> tree).

usage: layering.py OBJECT...   (CMake passes the targets' object lists)
"""
import collections
import subprocess
import sys

# Layers from the bottom, by source path (first match wins); a file may use its own layer and
# those below it.
LAYERS = [
    ("tree", ["src/status.c", "src/parallel.c", "src/tree", "bridge/parallel.cpp"]),
    ("concepts", ["src/sampler.c", "src/hdda.c", "src/surface.c", "src/surface_",  # surfaces: cubic, index
                  "src/shadow_extent.c", "src/camera.c",
                  "src/light.c", "src/material.c", "src/blackbody.c", "src/transfer.c", "src/keyframes.c",
                  "src/image.c", "src/output.c", "src/exr_", "bridge/vdb_",
                  "src/illustration.c",  # illustration effects' definitions
                  "src/aov.c", "src/deep.c",
                  "src/deep_build.c",  # deep samples from logged stretches
                  "src/motion.c", "src/motion_blocks.c",  # motion blur: speeds, reach trees
                  "src/sample_kernels"]),  # batched density samples
    ("integrator", ["src/integrator/", "src/light_cache"]),
    ("render", ["src/render.c", "src/render_aov.c", "src/render_coverage.c", "src/work_estimate.c",
                "src/render_deep.c",  # deep output of a render
                "src/probe.c", "src/budget.c"]),  # error budget
    ("scene", ["src/scene/"]),
    ("cli", ["src/cli/"]),
]


def source_of(obj):
    """The source file an object was compiled from: CMake names it BUILD/<target>.dir/SRC.o."""
    rel = obj.split(".dir/", 1)[1]
    return rel[:-2] if rel.endswith(".o") else rel


def layer_of(src):
    for level, (_, prefixes) in enumerate(LAYERS):
        if any(src.startswith(p) for p in prefixes):
            return level
    return None


def main():
    objects = [o for arg in sys.argv[1:] for o in arg.split(";") if o]  # CMake lists
    defs, uses = {}, collections.defaultdict(set)
    for obj in objects:
        src = source_of(obj)
        out = subprocess.run(["nm", obj], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            parts = line.split()
            if len(parts) == 3 and parts[1] in "TDBRV":
                defs[parts[2]] = src
            elif len(parts) == 2 and parts[0] == "U":
                uses[src].add(parts[1])
    files = sorted(set(defs.values()) | set(uses))
    graph = {f: sorted({defs[s] for s in uses[f] if s in defs and defs[s] != f}) for f in files}

    problems = []
    for f in files:
        if layer_of(f) is None:
            problems.append(f"{f}: in no layer (add it to tests/layering.py)")
    for f in files:
        for g in graph[f]:
            lf, lg = layer_of(f), layer_of(g)
            if lf is not None and lg is not None and lg > lf:
                problems.append(f"{f} ({LAYERS[lf][0]}) uses {g} ({LAYERS[lg][0]}), a higher layer")

    # Tarjan's strongly connected components, iteratively.
    index, low, on_stack, stack, cycles = {}, {}, set(), [], []
    for start in files:
        if start in index:
            continue
        work = [(start, 0)]
        while work:
            v, i = work.pop()
            if i == 0:
                index[v] = low[v] = len(index)
                stack.append(v)
                on_stack.add(v)
            if i < len(graph[v]):
                work.append((v, i + 1))
                w = graph[v][i]
                if w not in index:
                    work.append((w, 0))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    cycles.append(sorted(comp))
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[v])
    for comp in cycles:
        problems.append("dependency cycle: " + " <-> ".join(comp))

    print(f"layering: {len(files)} files, {sum(len(g) for g in graph.values())} dependencies, "
          f"{len(cycles)} cycles")
    for p in problems:
        print("FAIL: " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
