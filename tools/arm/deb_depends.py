#!/usr/bin/env python3
"""The Depends of cross-built programs, as dpkg-shlibdeps would give them
from the packages' shlibs files: each program's NEEDED libraries (readelf -d)
are looked up in the target's .deb files (the sysroot's downloaded packages,
tools/arm/make-sysroot.sh), and the package that ships the library gives its
dependency from its shlibs file. dpkg-shlibdeps itself needs the target's
dpkg database, which a sysroot unpacked with dpkg -x does not have.

    deb_depends.py --archives build/arm64-apt/archives PROGRAM...

prints one line: "libc6 (>= 2.36), libopencv-core406 (>= 4.6.0+dfsg), ...".
A library that no package ships (or whose package has no shlibs line for
it) is an error naming it."""
import argparse
import glob
import os
import re
import subprocess
import sys


def needed(program):
    out = subprocess.run(["readelf", "-d", program], capture_output=True, text=True, check=True).stdout
    return re.findall(r"\(NEEDED\)\s+Shared library: \[(.+?)\]", out)


def soname_parts(soname):
    """libopencv_core.so.406 -> (libopencv_core, 406); libfoo-1.2.so -> (libfoo, 1.2)."""
    m = re.match(r"^(.*)\.so\.(.*)$", soname)
    if m:
        return m.group(1), m.group(2)
    m = re.match(r"^(.*)-(\d.*)\.so$", soname)
    if m:
        return m.group(1), m.group(2)
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--archives", required=True, help="folder of the target's .deb files")
    ap.add_argument("programs", nargs="+")
    a = ap.parse_args()

    sonames = sorted({s for p in a.programs for s in needed(p)})
    # The .deb files that ship each soname (their file lists); the first
    # with a shlibs line for it gives the dependency (libc6-dev ships
    # links named like libc6's libraries, without shlibs).
    shipping = {s: [] for s in sonames}
    for deb in sorted(glob.glob(os.path.join(a.archives, "*.deb"))):
        files = subprocess.run(["dpkg-deb", "-c", deb], capture_output=True, text=True, check=True).stdout
        for s in sonames:
            if re.search(r"/lib/(?:[^ ]+/)?" + re.escape(s) + r"(?: |$)", files, re.M):
                shipping[s].append(deb)
    depends, problems = {}, []
    for s in sonames:
        if not shipping[s]:
            problems.append(f"{s}: no package in {a.archives} ships it")
            continue
        parts = soname_parts(s)
        dep = None
        for deb in shipping[s]:
            shlibs = subprocess.run(["dpkg-deb", "-I", deb, "shlibs"], capture_output=True, text=True).stdout
            for line in shlibs.splitlines():
                f = line.split(None, 2)
                if len(f) == 3 and parts and (f[0], f[1]) == parts:
                    dep = f[2].strip()
            if dep:
                break
        if dep is None:
            problems.append(f"{s}: no shlibs line for it in " + ", ".join(os.path.basename(d) for d in shipping[s]))
            continue
        for d in dep.split(","):
            d = d.strip()
            depends.setdefault(d.split()[0], d)
    if problems:
        for p in problems:
            print("deb_depends:", p, file=sys.stderr)
        sys.exit(1)
    print(", ".join(depends[k] for k in sorted(depends)))


if __name__ == "__main__":
    main()
