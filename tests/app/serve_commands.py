#!/usr/bin/python3
"""The live service end to end: every command of the control channel against `tessera serve`, in one
process and under mpirun; snapshots against `render --wall` bit for bit; malformed, oversized and
interrupted input; the token; refusals at start-up; quit ending the job with status 0.

Usage: serve_commands.py <tessera binary> <work dir> <repository root>
"""
import os
import re
import shutil
import socket
import subprocess
import sys
import time

BIN, WORK, ROOT = sys.argv[1], sys.argv[2], sys.argv[3]
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
failures = []


def check(what, ok, detail=""):
    print(("ok: " if ok else "FAILED: ") + what + ("" if ok else "  " + detail), flush=True)
    if not ok:
        failures.append(what)


def run(args, **kw):
    return subprocess.run(args, env=ENV, capture_output=True, text=True, timeout=240, **kw)


class Service:
    """A `tessera serve` process and the address its command channel listens on."""

    def __init__(self, args, mpi_ranks=0):
        cmd = ([shutil.which("mpirun"), "--oversubscribe", "-np", str(mpi_ranks)] if mpi_ranks else []) + [
            BIN, "serve"] + args
        self.proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        m = re.search(r"commands on (\S+):(\d+)", line)
        if not m:
            self.proc.kill()
            raise RuntimeError("serve did not start: " + line + self.proc.stderr.read())
        self.host, self.port = m.group(1), int(m.group(2))

    def connect(self):
        return Client(self.host, self.port)

    def wait(self):
        try:
            status = self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return None, "", "timed out"
        return status, self.proc.stdout.read(), self.proc.stderr.read()


class Client:
    def __init__(self, host, port):
        self.sock = socket.create_connection((host, port), timeout=120)
        self.file = self.sock.makefile("rwb")

    def send_raw(self, data):
        self.sock.sendall(data)

    def reply(self):
        return self.file.readline().decode(errors="replace").rstrip("\r\n")

    def cmd(self, line):
        self.send_raw((line + "\n").encode())
        return self.reply()

    def close(self):
        self.sock.close()


def same_file(a, b):
    with open(a, "rb") as fa, open(b, "rb") as fb:
        return fa.read() == fb.read()


os.makedirs(WORK, exist_ok=True)
air = os.path.join(WORK, "air")
run([BIN, "generate", "--kind", "airflow", "--cells", "6000", "--parts", "4", "--out", air])
wall = os.path.join(WORK, "wall.json")
with open(wall, "w") as f:
    f.write('{"grid": {"columns": 2, "rows": 1, "tile_width": 64, "tile_height": 48, "bezel_x": 0, "bezel_y": 0},'
            ' "windows": {"mode": "none"}, "display_ranks": {"count": 1}}')
scene = ["--wall", wall, "--data", os.path.join(air, "airflow.pvtu"), "--field", "pressure", "--level", "2",
         "--repeat", "6", "--seed", "3"]
local = ["--ranks", "2", "--windows", "off", "--control-window", "off", "--control", "127.0.0.1:0"]


def render_wall(extra, out, mpi_ranks=0, base=None):
    cmd = ([shutil.which("mpirun"), "--oversubscribe", "-np", str(mpi_ranks)] if mpi_ranks else []) + [
        BIN, "render"] + (base or scene) + extra + ["--poster", out, "--quiet"] + (["--ranks", "2"] if not mpi_ranks else [])
    r = run(cmd)
    check("render --wall " + " ".join(extra), r.returncode == 0, r.stderr)


# --- Every command, in one process.
s = Service(scene + local)
c = s.connect()
stats = c.cmd("stats")
keys = dict(kv.split("=", 1) for kv in stats.split()[1:])
check("stats has frame, camera, L, R reached, particles, frame_s, error_estimate",
      stats.startswith("ok ") and all(k in keys for k in ["frame", "camera", "L", "R", "particles", "frame_s",
                                                          "error_estimate"]), stats)
for line in ["camera azimuth 40", "camera elevation 15", "camera zoom 1.3", "camera orbit 10", "camera tilt 5",
             "camera reset", "camera set eye 2 0.5 6 center 2 0.5 0.5 up 0 1 0 fovy 35", "tf grayscale",
             "quality 2 6", "field velocity", "field pressure", "tf default", "stop"]:
    check("'%s' is accepted" % line, c.cmd(line) == "ok", line)
free_snap = os.path.join(WORK, "snap-free.png")
check("snapshot of the free camera", c.cmd("snapshot " + free_snap) == "ok " + free_snap)
check("a free camera's stats show it", "eye:2.000000,0.500000,6.000000" in c.cmd("stats"))
# A snapshot waits for R and equals render --wall of the same scene and camera, bit for bit.
check("camera azimuth 30", c.cmd("camera azimuth 30") == "ok")
snap = os.path.join(WORK, "snap-30.png")
check("snapshot replies ok PATH", c.cmd("snapshot " + snap) == "ok " + snap)
render_wall(["--azimuth", "30"], os.path.join(WORK, "render-30.png"))
check("the snapshot equals render --wall bit for bit", same_file(snap, os.path.join(WORK, "render-30.png")))
# Commands in one line each, pipelined: replies come in order and the second snapshot has the second view.
c.send_raw(("camera elevation 25\nquality 2 3\nsnapshot %s\nstats\n" % os.path.join(WORK, "snap-25.png")).encode())
replies = [c.reply() for _ in range(4)]
check("pipelined commands are answered in order", replies[:3] == ["ok", "ok", "ok " + os.path.join(WORK, "snap-25.png")]
      and replies[3].startswith("ok frame="), str(replies))
check("stats after the snapshot says R = 3", " R=3 " in replies[3], replies[3])
render_wall(["--azimuth", "30", "--elevation", "25"], os.path.join(WORK, "render-25.png"),
            base=[a if a != "6" else "3" for a in scene])
check("the pipelined snapshot equals render --wall", same_file(os.path.join(WORK, "snap-25.png"),
                                                               os.path.join(WORK, "render-25.png")))
# Errors change nothing.
before = c.cmd("stats")
for line, reason in [("camera zoom -2", "zoom"), ("camera spin 3", "camera"), ("quality 0 4", "quality"),
                     ("quality 64 1000000", "quality"), ("field nosuch", "nosuch"), ("tf /no/such/tf.json", "tf"),
                     ("snapshot /no/such/dir/x.png", "cannot write"), ("play /no/such/path.json", "path.json"),
                     ("bogus", "unknown command"), ("camera azimuth nan", "azimuth")]:
    r = c.cmd(line)
    check("'%s' gets an error" % line, r.startswith("error") and reason in r, r)
after = c.cmd("stats")
check("errors changed nothing", before.split(" frame_s")[0].split(" ", 2)[2] == after.split(" frame_s")[0].split(" ", 2)[2],
      before + " / " + after)
# Oversized and junk lines get an error and the connection still works.
c.send_raw(b"x" * 10000 + b"\n")
check("a line over 4 KiB gets an error", "too long" in c.reply())
c.send_raw(b"\x00\xff\x01junk\n")
check("binary junk gets an error", c.reply().startswith("error"))
check("the connection still works", c.cmd("stats").startswith("ok frame="))
# Another client at the same time, and one that disconnects mid-line.
d = s.connect()
check("a second client is served", d.cmd("stats").startswith("ok frame="))
e = s.connect()
e.send_raw(b"camera azim")
e.close()
d.close()
check("a client that left mid-line is harmless", c.cmd("camera orbit 5") == "ok")
# A camera path: play, then stop; the service keeps running.
check("play a camera path", c.cmd("play " + os.path.join(ROOT, "examples/paths/orbit.json")) == "ok")
check("stop it", c.cmd("stop") == "ok")
check("quit", c.cmd("quit") == "ok")
status, out, err = s.wait()
check("quit ends the whole job with status 0", status == 0, "status %s: %s" % (status, err))

# --- Under mpirun: one snapshot against render --wall under mpirun.
m = Service(scene + ["--control-window", "off", "--windows", "off", "--control", "127.0.0.1:0"], mpi_ranks=4)
c = m.connect()
check("mpirun: camera azimuth -20", c.cmd("camera azimuth -20") == "ok")
snap = os.path.join(WORK, "mpi-snap.png")
check("mpirun: snapshot", c.cmd("snapshot " + snap) == "ok " + snap)
check("mpirun: quit", c.cmd("quit") == "ok")
status, out, err = m.wait()
check("mpirun: the job ends with status 0", status == 0, err)
render_wall(["--azimuth", "-20"], os.path.join(WORK, "mpi-render.png"), mpi_ranks=4)
check("mpirun: the snapshot equals render --wall bit for bit",
      same_file(snap, os.path.join(WORK, "mpi-render.png")))

# --- The token.
token_file = os.path.join(WORK, "token")
with open(token_file, "w") as f:
    f.write("s3cret\n")
r = run([BIN, "serve"] + scene + ["--ranks", "1", "--windows", "off", "--control-window", "off", "--control",
                                  "0.0.0.0:0"])
check("a non-loopback address without a token is refused (status 2)",
      r.returncode == 2 and "token" in r.stderr, r.stderr)
s = Service(scene + local + ["--token-file", token_file])
c = s.connect()
check("without the token every command is refused", c.cmd("stats").startswith("error not authenticated"))
w = s.connect()
r = w.cmd("token wrong")
check("a wrong token is refused", r.startswith("error"), r)
check("the right token is accepted", c.cmd("token s3cret").startswith("ok"))
check("then commands work", c.cmd("stats").startswith("ok frame="))
check("quit", c.cmd("quit") == "ok")
status, out, err = s.wait()
check("the job ends with status 0", status == 0, err)

print("%d failures" % len(failures))
sys.exit(1 if failures else 0)
