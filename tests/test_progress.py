#!/usr/bin/python3
"""CTest `progress`: haze render draws its progress bar only when stderr is a terminal (here a
pseudo-terminal from os.openpty), and writes no byte to stderr otherwise or with --quiet.

usage: test_progress.py HAZE VOLUME_DIR
"""
import os
import re
import select
import subprocess
import sys
import tempfile


def render(haze, vdb, out, stderr, *flags):
    return subprocess.Popen([haze, "render", vdb, "-o", out, "--res", "160x96", "--model",
                             "emission_absorption", *flags],
                            stdout=subprocess.DEVNULL, stderr=stderr)


def on_terminal(haze, vdb, out, *flags):
    """Runs haze with stderr on a pseudo-terminal; what it wrote there."""
    master, slave = os.openpty()
    p = render(haze, vdb, out, slave, *flags)
    os.close(slave)
    data = b""
    while True:
        ready, _, _ = select.select([master], [], [], 60)
        if not ready:
            break
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        data += chunk
    os.close(master)
    assert p.wait(timeout=120) == 0, "render on a terminal failed"
    return data.decode()


def main():
    haze, volumes = sys.argv[1], sys.argv[2]
    vdb = os.path.join(volumes, "cloud.vdb")
    tmp = tempfile.mkdtemp(prefix="haze_progress_")
    out = os.path.join(tmp, "p.exr")
    fails = []
    # Not a terminal: silent.
    p = render(haze, vdb, out, subprocess.PIPE)
    _, err = p.communicate(timeout=120)
    if p.returncode != 0 or err != b"":
        fails.append(f"stderr not a terminal: exit {p.returncode}, {len(err)} bytes {err[:80]!r}")
    # A terminal: a bar redrawn in place, from low to 100%, ending the line.
    text = on_terminal(haze, vdb, out)
    percents = [int(m) for m in re.findall(r"\rrender \[[# ]{40}\] +(\d+)%  ETA +[\d.]+s ", text)]
    if not percents or percents[-1] != 100 or percents != sorted(percents) or len(percents) < 3:
        fails.append(f"terminal: percentages {percents} in {text[:200]!r}")
    if not text.endswith("\n"):
        fails.append(f"terminal: the bar does not end its line: {text[-60:]!r}")
    # --quiet on a terminal: silent.
    text = on_terminal(haze, vdb, out, "--quiet")
    if text != "":
        fails.append(f"--quiet on a terminal wrote {text[:80]!r}")
    subprocess.run(["rm", "-rf", tmp])
    for f in fails:
        print("FAIL:", f)
    print("progress:", "FAILED" if fails else "ok")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
