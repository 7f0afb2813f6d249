#!/usr/bin/env python3
"""The board's instruction budget without a board (docs/board.md,
"Instructions per frame"): instructions per frame of each core stage
(landmarks, states, fit) on x86-64 under callgrind and on aarch64 under
qemu-aarch64 with a counting plugin, from mien-core-bench run twice per stage
(--repeat 1 and --repeat 3): the difference over the extra frames is the stage
alone, without start-up and model loading. Also checks that both
architectures give the same outputs (the bench's checksums), and prints the
estimate of frames per second on a Cortex-A53.

  tools/board/instruction_budget.py [--video CLIP.mp4] [--frames 30]
      [--x86 build/release] [--aarch64 build/aarch64] [--work build/board]

Needs valgrind, and for aarch64 the cross build (cmake --preset aarch64 &&
cmake --build --preset aarch64), Debian's qemu-user (the dynamic
qemu-aarch64: the -static one loads no plugins) and a C compiler for the
plugin (tools/board/qemu_insn_count.c). Without a --video the clip is the
bundled astronaut photo moved about (mien-make-sequence)."""
import argparse
import os
import re
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
STAGES = ["landmarks", "states", "fit"]
# Cortex-A53 (in order, dual issue) at 1.2 GHz (Raspberry Pi 3): instructions
# per cycle assumed for this integer code with cache misses on the 32 MB of
# leaves, a range rather than a figure (no board measured it).
A53_HZ = 1.2e9
A53_IPC = (0.5, 1.0)


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"instruction_budget: {' '.join(cmd)} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return r


def bench_args(bench, clip, model, stage, repeat):
    return [bench, "--clip", clip, "--landmark-model", model, "--config-dir",
            os.path.join(ROOT, "config"), "--stage", stage, "--repeat", str(repeat)]


def checksum(out):
    m = re.search(r"checksum ([0-9a-f]{16}), all stages ([0-9a-f]{16})", out)
    return m.groups() if m else None


def callgrind_count(cmd, work):
    out = os.path.join(work, "callgrind.out")
    r = run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"] + cmd)
    m = re.search(r"Collected : (\d+)", r.stderr)
    if not m:
        sys.exit("instruction_budget: no 'Collected' line from callgrind:\n" + r.stderr)
    return int(m.group(1)), checksum(r.stdout)


def qemu_count(cmd, plugin):
    r = run(["qemu-aarch64", "-L", "/usr/aarch64-linux-gnu", "-plugin", plugin, "-d", "plugin"] + cmd)
    m = re.search(r"mien-insn-count: (\d+)", r.stderr + r.stdout)
    if not m:
        sys.exit("instruction_budget: the plugin printed no count:\n" + r.stderr)
    return int(m.group(1)), checksum(r.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--video", help="a clip (default: the astronaut photo moved about)")
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--x86", default=os.path.join(ROOT, "build/release"))
    ap.add_argument("--aarch64", default=os.path.join(ROOT, "build/aarch64"))
    ap.add_argument("--work", default=os.path.join(ROOT, "build/board"))
    a = ap.parse_args()

    os.makedirs(a.work, exist_ok=True)
    clip = os.path.join(a.work, "clip")
    shutil.rmtree(clip, ignore_errors=True)
    seq = [os.path.join(a.x86, "tools/mien-make-sequence"), "--out", clip, "--frames", str(a.frames),
           "--size", "640x480", "--pgm"]
    seq += ["--video", a.video] if a.video else ["--image", os.path.join(ROOT, "config/samples/astronaut.png"),
                                                  "--shift", "8"]
    run(seq)
    run([os.path.join(a.x86, "tools/mien-record-landmarks"), "--camera", f"file:{clip}", "--frames", "1",
         "--out", os.path.join(clip, "landmarks.txt")])
    if os.path.getsize(os.path.join(clip, "landmarks.txt")) == 0:
        sys.exit("instruction_budget: no face in the clip's first frame")
    frames = len([f for f in os.listdir(clip) if f.endswith(".pgm")])
    model = os.path.join(a.x86, "models/landmarks68.mien")

    arches = [("x86-64", os.path.join(a.x86, "tools/board/mien-core-bench"), callgrind_count)]
    arm_bench = os.path.join(a.aarch64, "tools/board/mien-core-bench")
    if os.path.exists(arm_bench) and shutil.which("qemu-aarch64"):
        plugin = os.path.join(a.work, "libmien_insn_count.so")
        run(["cc", "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-o", plugin,
             os.path.join(ROOT, "tools/board/qemu_insn_count.c")])
        arches.append(("aarch64", arm_bench, lambda cmd, work: qemu_count(cmd, plugin)))
    else:
        print(f"instruction_budget: no aarch64 count ({arm_bench} or qemu-aarch64 missing)", file=sys.stderr)

    table, sums = {}, {}
    for arch, bench, count in arches:
        for stage in STAGES:
            i1, c1 = count(bench_args(bench, clip, model, stage, 1), a.work)
            i3, c3 = count(bench_args(bench, clip, model, stage, 3), a.work)
            table[(arch, stage)] = (i3 - i1) / (2 * frames)
            sums[(arch, stage)] = c1
            print(f"{arch} {stage}: {i1} and {i3} instructions, {table[(arch, stage)] / 1e6:.3f} M per frame",
                  file=sys.stderr)

    print(f"Instructions per frame, {frames} frames of {a.video or 'the astronaut photo moved about'} "
          f"(640x480), medians not needed: counts repeat exactly\n")
    names = [arch for arch, _, _ in arches]
    print("| stage | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    total = {arch: 0.0 for arch in names}
    for stage in STAGES:
        print(f"| {stage} | " + " | ".join(f"{table[(arch, stage)] / 1e6:.2f} M" for arch in names) + " |")
        for arch in names:
            total[arch] += table[(arch, stage)]
    print("| core | " + " | ".join(f"**{total[arch] / 1e6:.2f} M**" for arch in names) + " |")
    if "aarch64" in names:
        same = all(sums[("x86-64", s)] == sums[("aarch64", s)] for s in STAGES)
        print(f"\nOutputs on x86-64 and aarch64: {'identical' if same else 'DIFFERENT'} "
              f"(checksum of every stage's output, {sums[('x86-64', 'fit')][1]})")
        arm = total["aarch64"]
        lo, hi = (A53_HZ * ipc / arm for ipc in A53_IPC)
        print(f"\nCortex-A53 at {A53_HZ / 1e9:.1f} GHz, {A53_IPC[0]}-{A53_IPC[1]} instructions per cycle: "
              f"{arm / A53_HZ / A53_IPC[1] * 1e3:.1f}-{arm / A53_HZ / A53_IPC[0] * 1e3:.1f} ms per frame "
              f"for the core, {lo:.0f}-{hi:.0f} frames per second on one core")
        if not same:
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
