#!/usr/bin/python3
"""Responsiveness of the live wall: the time from a camera command to the first frame with that camera
on all tiles (the service's `stats` says which camera the wall shows; a frame counts once every display
rank presented it), at rest (the view fully refined) and while moving (commands every 100 ms).

Usage: serve_latency.py <tessera binary> <wall config> <data> <field> [trials] [extra serve options...]
Runs `mpirun -np 1+D+2 tessera serve` with windows off; prints the median and range of each.
"""
import json, os, re, shutil, socket, statistics, subprocess, sys, time

binary, wall, data, field = sys.argv[1:5]
trials = int(sys.argv[5]) if len(sys.argv) > 5 else 10
extra = sys.argv[6:]
displays = json.load(open(wall)).get("display_ranks", {}).get("count", 1)
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
cmd = [shutil.which("mpirun"), "--oversubscribe", "-np", str(1 + displays + 2), binary, "serve", "--wall", wall,
       "--data", data, "--field", field, "--windows", "off", "--control-window", "off", "--control", "127.0.0.1:0",
       "--quiet"] + extra
# --quiet would hide the address: read it from a second serve option set instead.
cmd.remove("--quiet")
proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
line = proc.stdout.readline()
m = re.search(r"commands on (\S+):(\d+)", line)
if not m:
    sys.exit("serve did not start: " + line + proc.stderr.read())
sock = socket.create_connection((m.group(1), int(m.group(2))))
f = sock.makefile("rw")


def cmd_(text):
    f.write(text + "\n")
    f.flush()
    return f.readline().strip()


def stats():
    return dict(kv.split("=", 1) for kv in cmd_("stats").split()[1:])


def wait_for(pred, timeout=600):
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < timeout:
        s = stats()
        if pred(s):
            return s
        time.sleep(0.005)
    raise RuntimeError("timed out")


def rested(s):
    return int(s["R"]) >= int(s["R_requested"])


wait_for(lambda s: int(s["frame"]) > 0 and rested(s))
at_rest, moving = [], []
for k in range(trials):
    wait_for(rested)
    eye_before = stats()["camera"]
    t0 = time.perf_counter()
    cmd_("camera azimuth %g" % (10 + 7 * k))
    wait_for(lambda s: s["camera"] != eye_before)
    at_rest.append(time.perf_counter() - t0)
# Moving: a command every 100 ms; each one's latency until the wall shows a camera at least that new.
for k in range(trials):
    eye_before = stats()["camera"]
    t0 = time.perf_counter()
    cmd_("camera orbit 3")
    wait_for(lambda s: s["camera"] != eye_before)
    moving.append(time.perf_counter() - t0)
    time.sleep(max(0.0, 0.1 - (time.perf_counter() - t0)))
cmd_("quit")
proc.wait(timeout=120)


def summary(name, xs):
    xs = [x * 1000 for x in xs]
    print("%s: median %.0f ms (%.0f - %.0f ms) over %d commands" % (name, statistics.median(xs), min(xs), max(xs), len(xs)))


summary("at rest", at_rest)
summary("while moving", moving)
