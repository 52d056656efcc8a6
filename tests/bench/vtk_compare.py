#!/usr/bin/python3
"""Tessera against VTK's CPU ray caster for unstructured grids, at the same error.

Finds the cheapest sub-pixel level L and repetitions R whose RMSE against `tessera reference` is at most
2 % of full scale (5.1 in 8-bit units): of the passing (L, R) with at most twice the particles of the
first that passes, the one with the fastest frame. Then times, side by side and alternating, a frame of
Tessera at that (L, R) (`tessera render`, one process, all cores; the second frame of a two-frame run)
and VTK's vtkUnstructuredGridVolumeRayCastMapper (../shared/tools/vtk_peer.py under xvfb-run, its second
frame), and prints both medians and their ratio. A benchmark, not a test.

Usage: vtk_compare.py <tessera binary> <data .vtk/.vtu> <field> [--size WxH] [--runs N] [--peer PATH]
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile

ap = argparse.ArgumentParser()
ap.add_argument("tessera")
ap.add_argument("data")
ap.add_argument("field")
ap.add_argument("--size", default="512x512")
ap.add_argument("--runs", type=int, default=5)
ap.add_argument("--azimuth", type=float, default=30)
ap.add_argument("--elevation", type=float, default=20)
ap.add_argument("--peer", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                               "../../../shared/tools/vtk_peer.py"))
a = ap.parse_args()
# The peer runs under Debian's python3 with python3-vtk9 (and xvfb-run): check both before the sweep,
# which takes minutes.
if subprocess.run(["/usr/bin/python3", "-c", "import vtk"], capture_output=True).returncode != 0:
    sys.exit("vtk_compare.py: /usr/bin/python3 cannot import vtk: apt-get install python3-vtk9")
if not os.path.exists(a.peer):
    sys.exit("vtk_compare.py: no VTK peer at " + a.peer + " (--peer PATH)")
if subprocess.run(["sh", "-c", "command -v xvfb-run"], capture_output=True).returncode != 0:
    sys.exit("vtk_compare.py: xvfb-run is missing: install xvfb")
work = tempfile.mkdtemp(prefix="vtk-compare-")
scene = ["--data", a.data, "--field", a.field, "--size", a.size, "--azimuth", str(a.azimuth), "--elevation",
         str(a.elevation)]
limit = 0.02 * 255


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("failed: " + " ".join(cmd) + "\n" + r.stderr)
    return r.stdout


ref = os.path.join(work, "ref.png")
run([a.tessera, "reference"] + scene + ["--supersample", "2", "--out", ref, "--quiet"])


def rmse(level, reps):
    out = os.path.join(work, "pbvr-%d-%d.png" % (level, reps))
    run([a.tessera, "render"] + scene + ["--level", str(level), "--repeat", str(reps), "--out", out, "--quiet"])
    return float(re.search(r"rmse (\S+)", run([a.tessera, "compare", out, ref])).group(1))


def tessera_frame(level, reps):
    # Two frames of one run: the second is a frame of loaded data (the first frame's time includes
    # nothing else either, but this is the same convention as the peer's second frame).
    out = run([a.tessera, "render"] + scene + ["--level", str(level), "--repeat", str(reps), "--frames", "2",
                                                "--orbit", "2", "--out", os.path.join(work, "t%02d.png")])
    times = re.findall(r"generate\+project (\S+) s .*resolve (\S+) s", out)
    return float(times[-1][0]) + float(times[-1][1])


# Candidates by particle cost (about L^2 R particles), cheapest first. The particles are not the whole
# cost (each repetition also clears, merges and resolves its buffers, and a higher L a larger buffer),
# so every (L, R) whose error passes and whose L^2 R is at most twice the first passing one is timed
# (median of 3), and the fastest is "the cheapest".
candidates = sorted({(l, r) for l in range(1, 9) for r in (1, 2, 4, 8, 16, 32, 64)}, key=lambda c: (c[0] ** 2 * c[1], c))
first_cost = None
passing = []
for level, reps in candidates:
    cost = level ** 2 * reps
    if first_cost is not None and cost > 2 * first_cost:
        break
    e = rmse(level, reps)
    print("L=%d R=%d: RMSE %.2f" % (level, reps, e), flush=True)
    if e <= limit:
        first_cost = first_cost or cost
        passing.append((level, reps, e))
if not passing:
    sys.exit("no (L, R) up to L = 8, R = 64 reaches RMSE <= %.1f" % limit)
timed = []
for level, reps, e in passing:
    t = statistics.median(tessera_frame(level, reps) for _ in range(3))
    print("L=%d R=%d: frame %.3f s (median of 3)" % (level, reps, t), flush=True)
    timed.append((t, level, reps, e))
_, level, reps, err = min(timed)


def vtk_frame():
    out = run(["xvfb-run", "-a", "/usr/bin/python3", a.peer, a.data, a.field, os.path.join(work, "vtk.png"), "--size",
               a.size, "--azimuth", str(a.azimuth), "--elevation", str(a.elevation)])
    return float(re.search(r"second_frame_s=(\S+)", out).group(1))


t_tessera, t_vtk = [], []
for _ in range(a.runs):
    t_tessera.append(tessera_frame(level, reps))
    t_vtk.append(vtk_frame())
mt, mv = statistics.median(t_tessera), statistics.median(t_vtk)
print("data %s, %s, fastest passing L=%d R=%d with RMSE %.2f <= %.1f" % (a.data, a.size, level, reps, err, limit))
print("tessera frame: median %.3f s (%s)" % (mt, " ".join("%.3f" % t for t in t_tessera)))
print("vtk ray cast second frame: median %.3f s (%s)" % (mv, " ".join("%.3f" % t for t in t_vtk)))
print("speed-up over VTK: %.2fx" % (mv / mt))
