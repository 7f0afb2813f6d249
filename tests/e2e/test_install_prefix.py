"""`cmake --install` into a prefix, the prefix moved elsewhere, and the
installed programs run from a third folder with a bare environment: they
find their data under PREFIX/share/mien (drivers/config/data_dir.h) and the
emulated camera's mien-synth-clip beside them, and no path of the source or
build tree is compiled into them (a relocatable install)."""
import argparse
import json
import os
import subprocess

from e2e_common import fail, fresh_dir

ap = argparse.ArgumentParser()
ap.add_argument("--build", required=True)
ap.add_argument("--source", required=True)
ap.add_argument("--work", required=True)
a = ap.parse_args()


fresh_dir(a.work)
first = os.path.join(a.work, "prefix")
r = subprocess.run(["cmake", "--install", a.build, "--prefix", first], capture_output=True, text=True)
if r.returncode != 0:
    fail("cmake --install: " + r.stderr)
moved = os.path.join(a.work, "moved", "elsewhere")
os.makedirs(os.path.dirname(moved))
os.rename(first, moved)

expected = ["bin/mien-device", "bin/mien-host", "bin/mien-synth-clip", "bin/mien-kiosk",
            "share/mien/candide3.wfm", "share/mien/states/state_model.bin", "share/mien/models/landmarks68.mien",
            "share/mien/rig/arkit.txt", "share/mien/avatars/human.glb", "share/mien/avatars/godette.vrm",
            "share/mien/scripts/smile.toml", "etc/mien/device.toml", "etc/mien/host.toml",
            "lib/systemd/system/mien-device.service", "lib/systemd/system/mien-host.service",
            "share/doc/mien-device/copyright"]
for p in expected:
    if not os.path.exists(os.path.join(moved, p)):
        fail(f"the install has no {p}")
for p in ("share/mien/candide3.wfm", "share/mien/models/landmarks68.mien"):
    if os.path.islink(os.path.join(moved, p)):
        fail(f"{p} is a link (into the build tree), not a file")
trees = [os.path.realpath(a.source).encode(), os.path.realpath(a.build).encode()]
for b in os.listdir(os.path.join(moved, "bin")):
    blob = open(os.path.join(moved, "bin", b), "rb").read()
    for t in trees:
        if t in blob:
            fail(f"bin/{b} holds the path {t.decode()}")

run = os.path.join(a.work, "run")
os.makedirs(run)
env = {"PATH": os.path.join(moved, "bin") + ":/usr/bin:/bin", "HOME": run}
dev = subprocess.run(["mien-device", "--camera", "synth:smile", "--frames", "12", "--record", "device.jsonl"],
                     cwd=run, env=env, capture_output=True, text=True, timeout=120)
if dev.returncode != 0:
    fail("installed mien-device: " + dev.stderr)
script = os.path.join(moved, "share/mien/scripts/smile.toml")
if "synth:" + script not in dev.stderr:
    fail(f"mien-device did not read {script}: {dev.stderr.splitlines()[:1]}")
rows = [json.loads(l) for l in open(os.path.join(run, "device.jsonl"))]
if len(rows) != 12 or sum(r["face"] for r in rows) < 10:
    fail(f"{len(rows)} frames, {sum(r['face'] for r in rows)} with a face")
host = subprocess.run(["mien-host", "--replay", "device.jsonl", "--speed", "max", "--render", "offscreen:frames"],
                      cwd=run, env=env, capture_output=True, text=True, timeout=120)
if host.returncode != 0:
    fail("installed mien-host: " + host.stderr)
pngs = [f for f in os.listdir(os.path.join(run, "frames")) if f.endswith(".png")]
if len(pngs) != 12:
    fail(f"mien-host drew {len(pngs)} frames, not 12")
unit = open(os.path.join(moved, "lib/systemd/system/mien-device.service")).read()
if "ExecStart=" not in unit or "/mien-device --config " not in unit:
    fail("the installed unit has no ExecStart of mien-device")
print(f"installed, moved to {moved}: mien-device tracked {sum(r['face'] for r in rows)} of 12 frames "
      f"of the installed script, mien-host drew {len(pngs)} frames with the installed avatar")
