"""mien-kiosk (packaging/mien-kiosk) with systemctl replaced by a recorder:
enable writes the host's drop-in for the user's display and enables and
starts both units; disable undoes it; bad input fails with one line."""
import argparse
import os
import pwd
import subprocess

from e2e_common import fail, fresh_dir

ap = argparse.ArgumentParser()
ap.add_argument("--kiosk", required=True)
ap.add_argument("--work", required=True)
a = ap.parse_args()


fresh_dir(a.work)
stubs = fresh_dir(os.path.join(a.work, "bin"))
units = fresh_dir(os.path.join(a.work, "units"))
log = os.path.join(a.work, "systemctl.log")
for name, body in (("systemctl", f'echo "$*" >> {log}\n'), ("mien-device", "exit 0\n")):
    p = os.path.join(stubs, name)
    with open(p, "w") as f:
        f.write("#!/bin/sh\n" + body)
    os.chmod(p, 0o755)
env = dict(os.environ, PATH=stubs + ":/usr/bin:/bin", MIEN_KIOSK_UNIT_DIR=units)
env.pop("SUDO_USER", None)
user = pwd.getpwuid(os.getuid()).pw_name


def kiosk(*args, **kw):
    return subprocess.run(["sh", a.kiosk, *args], env=dict(env, **kw), capture_output=True, text=True)


r = kiosk("enable", "--user", user, "--display", ":1")
if r.returncode != 0:
    fail("enable: " + r.stderr)
dropin = os.path.join(units, "mien-host.service.d", "kiosk.conf")
conf = open(dropin).read()
home = pwd.getpwnam(user).pw_dir
for line in (f"User={user}", "Environment=DISPLAY=:1", f"Environment=XAUTHORITY={home}/.Xauthority"):
    if line not in conf.splitlines():
        fail(f"the drop-in lacks {line}: {conf}")
calls = open(log).read().splitlines()
if calls != ["daemon-reload", "enable --now mien-device.service mien-host.service"]:
    fail(f"systemctl calls: {calls}")
r = kiosk("disable")
if r.returncode != 0 or os.path.exists(dropin):
    fail("disable: " + r.stderr)
if open(log).read().splitlines()[2:] != ["disable --now mien-host.service mien-device.service", "daemon-reload"]:
    fail(f"systemctl calls on disable: {open(log).read().splitlines()[2:]}")
r = kiosk("enable")
if r.returncode != 1 or "--user USER" not in r.stderr:
    fail(f"enable without a user (not under sudo): {r.returncode} {r.stderr}")
r = kiosk("enable", "--user", "no-such-user-mien")
if r.returncode != 1 or "no such user: no-such-user-mien" not in r.stderr:
    fail(f"an unknown user: {r.returncode} {r.stderr}")
r = kiosk("enable", "--colour", "red")
if r.returncode != 2 or "unknown option '--colour'" not in r.stderr:
    fail(f"an unknown option: {r.returncode} {r.stderr}")
r = kiosk()
if r.returncode != 2 or "mien-kiosk enable" not in r.stderr:
    fail(f"no command: {r.returncode} {r.stderr}")
r = kiosk("enable", "--user", user, PATH="/usr/bin:/bin")
if r.returncode != 1 or "mien-device is not installed" not in r.stderr:
    fail(f"no mien-device: {r.returncode} {r.stderr}")
print(f"mien-kiosk: enable wrote the drop-in for {user} on :1 and enabled both units; disable undid it; "
      "bad input refused")
