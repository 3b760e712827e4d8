#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""tools/bench-profiles --work: a growth continued over three sittings (one
stopped after 2 collisions, one at a wall-time limit of 0.5 s, whatever it had
reached by then, one to the end) is the growth grown in one go, bit for bit
(steps of every collision, final positions); the growth found complete is only
read; a build of other sources under the same build name is refused.

    test_bench_profiles.py BUILD_DIR WORK_DIR
"""
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TOOL = os.path.join(ROOT, "tools", "bench-profiles")
N = 8

build, work = sys.argv[1:3]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
runs = os.path.join(work, "runs")
problems = []


def check(condition, message):
    if not condition:
        problems.append(message)


def bench(*extra, build_dir=build, expect=0):
    cmd = [sys.executable, TOOL, "--build", build_dir, "--sizes", str(N), "--temperatures", "3",
           "--profiles", "fast", "--work", runs, *extra]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if (result.returncode == 0) != (expect == 0):
        sys.exit(f"{' '.join(cmd)}: exit {result.returncode}\n{result.stdout}\n{result.stderr}")
    return result


def load(path):
    with h5py.File(path, "r") as f:
        return (f.attrs["status"], [int(x) for x in f["collisions"]["steps"][:]],
                np.array(f["aggregate"]["positions_cm"][:]) if "aggregate" in f else None)


grown = os.path.join(runs, f"this_fast_{N}_3_constant.h5")
bench("--stop-after-collisions", "2")
status, steps, _ = load(grown)
check(len(steps) == 2, f"sitting 1: {len(steps)} collisions, want 2 (--stop-after-collisions 2)")
bench("--limit-s", "0.5")
bench("--limit-s", "600")
status, steps, positions = load(grown)
check(status in (b"complete", "complete"), f"after sitting 3 the growth is {status!r}")

direct = os.path.join(work, "direct.h5")
subprocess.run([os.path.join(build, "src", "dustgrow"), "grow", "--n-monomers", str(N),
                "--temperature-K", "3", "--distribution", "constant", "--seed", "1",
                "--profile", "fast", "--out", direct], check=True, capture_output=True,
               timeout=900)
_, want_steps, want_positions = load(direct)
check(steps == want_steps, f"steps per collision {steps} != uninterrupted {want_steps}")
check(positions is not None and want_positions is not None and
      np.array_equal(positions, want_positions),
      "final positions differ from the uninterrupted growth's")

before = os.path.getmtime(grown)
table = bench("--limit-s", "600").stdout
check(os.path.getmtime(grown) == before, "a complete growth was written again")
check(f"| {N} | 3 | constant | fast | this | {N - 2} |" in table,
      f"the table's row does not show {N - 2} collisions:\n{table}")

# The same binary, but built (so the tool must take it) from a source tree
# whose src/ differs: a git repository of its own.
other = os.path.join(work, "other")
os.makedirs(os.path.join(other, "build", "src"))
os.makedirs(os.path.join(other, "src"))
shutil.copy(os.path.join(build, "src", "dustgrow"), os.path.join(other, "build", "src"))
with open(os.path.join(other, "src", "changed.cpp"), "w") as f:
    f.write("// another code\n")
git = ["git", "-C", other, "-c", "user.name=t", "-c", "user.email=t@t"]
subprocess.run(git + ["init", "-q"], check=True)
subprocess.run(git + ["add", "src"], check=True)
subprocess.run(git + ["commit", "-qm", "other"], check=True)
refused = bench(build_dir=os.path.join(other, "build"), expect=1)
check("would mix two codes" in refused.stderr,
      f"a build of other sources was not refused by name:\n{refused.stderr}")

for p in problems:
    print("FAIL:", p)
print("ok" if not problems else f"{len(problems)} failures")
sys.exit(1 if problems else 0)
