#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""tools/paired-collisions on a cheap scene (targets of 4–7 monomers, 3 K,
settle window 5e-5 s, reference f_dt = 0.01): the pairing really pairs (a knob
at its reference value gives bit-identical observables), a biased knob (the
early end rule at half a contact's binding energy, which cuts the settle
window short) is rejected by Hotelling's T², a second run reuses every run,
a report with the roles of the two swapped reuses them across roles and runs
nothing, and the observables' geometry agrees with closed forms.

    test_paired_collisions.py BUILD_DIR WORK_DIR
"""
import importlib.machinery
import importlib.util
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TOOL = os.path.join(ROOT, "tools", "paired-collisions")

build, work = sys.argv[1:3]
problems = []


def check(condition, message):
    if not condition:
        problems.append(message)


loader = importlib.machinery.SourceFileLoader("paired_collisions", TOOL)
spec = importlib.util.spec_from_loader("paired_collisions", loader)
pc = importlib.util.module_from_spec(spec)
loader.exec_module(pc)

# Closed forms. A rigid rotation and translation leaves no non-rigid
# displacement; moving one point by s leaves at most s.
rng = np.random.default_rng(1)
points = rng.normal(size=(12, 3)) * 1e-5
angle = 0.7
rotation = np.array([[math.cos(angle), -math.sin(angle), 0], [math.sin(angle), math.cos(angle), 0],
                     [0, 0, 1]])
moved = points @ rotation.T + np.array([3e-5, -1e-5, 2e-5])
check(pc.non_rigid_displacement(points, moved) < 1e-18,
      f"rigid motion leaves {pc.non_rigid_displacement(points, moved)} cm")
bent = moved.copy()
bent[3] += np.array([0, 0, 2e-6])
residual = pc.non_rigid_displacement(points, bent)
check(1e-7 < residual <= 2e-6 * (1 + 1e-9), f"one point moved by 2e-6 cm: {residual}")
# Two touching spheres: one contact; R_g of two equal spheres d apart is d/2.
x = np.array([[0, 0, 0], [2e-5, 0, 0], [5e-5, 0, 0]])
r = np.array([1e-5, 1e-5, 1e-5])
c = pc.contacts(x, r)
check(c.sum() == 2 and c[0, 1] and not c[1, 2], f"contacts {c}")
check(abs(pc.gyration_radius(x[:2], r[:2]) - 1e-5) < 1e-20, "R_g of two spheres")
# physics.md §6.3: 1e-3 |U(h_min)| = 1.47e-16 erg for r = 1e-5 cm.
check(abs(1e-3 * pc.binding_energy(1e-5, 1e-5) / 1.47e-16 - 1) < 5e-3,
      f"|U(h_min)| = {pc.binding_energy(1e-5, 1e-5)}")

# The cheap scene.
if os.path.exists(work):
    shutil.rmtree(work)
identity, biased = "dt-factor=0.01", "settle-energy-fraction=0.5"
command = [TOOL, "--build", build, "--work", work, "--groups", "4-7:3:constant", "--pairs", "16",
           "--knobs", f"{identity},{biased}", "--reference", "dt-factor=0.01",
           "--settle-time-s", "5e-5", "--jobs", "2", "--json", os.path.join(work, "stats.json")]
first = subprocess.run(command, capture_output=True, text=True, timeout=900)
check(first.returncode == 0, f"first run: {first.returncode}: {first.stderr[-2000:]}")
if first.returncode == 0:
    pairs = json.load(open(os.path.join(work, "pairs.json")))
    check(len(pairs) == 16, f"{len(pairs)} pairs, asked for 16")
    for p in pairs:
        ref, same = p["runs"]["reference"], p["runs"][identity]
        for key in pc.OBSERVABLES + ["steps"]:
            check(ref[key] == same[key],
                  f"seed {p['seed']} frame {p['frame']}: {key} {ref[key]!r} != {same[key]!r}")
    stats = json.load(open(os.path.join(work, "stats.json")))["n4-7_T3_constant"]
    same, off = stats[identity], stats[biased]
    for o in same["observables"]:
        check(o["differing"] == 0, f"identity knob: {o['observable']} differs in "
              f"{o['differing']} pairs")
        if not o["rule_of_three"]:
            check(o["b95"] == 0.0, f"identity knob: {o['observable']} b95 {o['b95']}")
    check(same["rejected"] is False, f"identity knob rejected: {same}")
    check(off["rejected"] is True, f"biased knob not rejected: p = {off['p_value']}")
    check(off["steps_ratio"] < 1.0, f"the early end took {off['steps_ratio']} of the steps")
    print(f"biased knob: T² {off['t2']:.3g}, p {off['p_value']:.3g}; identity knob: p "
          f"{same['p_value']}")
    # Every run observed and its file gone; only the sources stay.
    observations = json.load(open(os.path.join(work, "observations.json")))
    check(len(observations) == 16 * 3, f"{len(observations)} observations, want 48")
    files = [os.path.join(d, f) for d, _, fs in os.walk(work) for f in fs if f.endswith(".h5")]
    check(all(os.path.basename(f).startswith("source-") for f in files),
          f"run files left: {[f for f in files if 'source-' not in f]}")
    # A second run finds every run observed: nothing is grown again, the same report.
    stamps = {f: os.stat(f).st_mtime_ns for f in files}
    second = subprocess.run(command, capture_output=True, text=True, timeout=900)
    check(second.returncode == 0, f"second run: {second.stderr[-2000:]}")
    check(second.stdout == first.stdout, "the second run's report differs")
    check(all(os.stat(f).st_mtime_ns == t for f, t in stamps.items()),
          "the second run regrew sources")
    check(not [f for d, _, fs in os.walk(work) for f in fs if f.endswith(".partial.h5")],
          "partial runs left")
    # The roles swapped, run nothing (--report-only): the biased knob's runs
    # are the reference and the reference's (the identity knob's) the knob,
    # each observation reused across roles; the bias is found again, with the
    # opposite sign, and nothing is grown.
    swapped = subprocess.run(
        [TOOL, "--build", build, "--work", work, "--groups", "4-7:3:constant", "--pairs", "16",
         "--knobs", identity, "--reference", biased, "--settle-time-s", "5e-5", "--report-only",
         "--json", os.path.join(work, "swapped.json"),
         "--pairs-json", os.path.join(work, "swapped-pairs.json")],
        capture_output=True, text=True, timeout=300)
    check(swapped.returncode == 0, f"swapped roles: {swapped.returncode}: {swapped.stderr[-2000:]}")
    if swapped.returncode == 0:
        back = json.load(open(os.path.join(work, "swapped.json")))["n4-7_T3_constant"][identity]
        check(back["n"] == 16 and back["rejected"] is True,
              f"swapped roles: {back['n']} pairs, rejected {back['rejected']}")
        check(abs(back["t2"] - off["t2"]) <= 1e-9 * off["t2"],
              f"swapped roles: T² {back['t2']} against {off['t2']}")
        check(len(json.load(open(os.path.join(work, "observations.json")))) == 16 * 3,
              "--report-only ran something")
        check(json.load(open(os.path.join(work, "pairs.json"))) == pairs,
              "--pairs-json elsewhere changed pairs.json")
    # Two sittings at once on the same --work, each with its own knob (the
    # references are there): observations.json ends with every run of both.
    sittings = []
    for knob in ("dt-factor=0.02", "dt-factor=0.005"):
        sittings.append(subprocess.Popen(
            [TOOL, "--build", build, "--work", work, "--groups", "4-7:3:constant", "--pairs",
             "16", "--knobs", knob, "--reference", "dt-factor=0.01", "--settle-time-s", "5e-5",
             "--jobs", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
    for sitting in sittings:
        try:
            _, err = sitting.communicate(timeout=900)
            check(sitting.returncode == 0, f"a sitting beside another: {err[-2000:]}")
        except subprocess.TimeoutExpired:
            sitting.kill()
            check(False, "a sitting beside another did not end in 900 s")
    observations = json.load(open(os.path.join(work, "observations.json")))
    for knob in ("dt-factor_0.02", "dt-factor_0.005"):
        have = sum(1 for k in observations if k.endswith("/" + knob))
        check(have == 16, f"{have} observations of {knob} after two sittings at once, want 16")
    check(len(observations) == 16 * 5, f"{len(observations)} observations, want 80")
    # A group whose failed source has a replacement keeps it in a report of
    # several groups when another group has no source yet (that group's cut
    # must not stop the first one's seeds). Seed 2 is marked failed and its
    # growth and runs stand for seed 5, the replacement.
    group_dir = os.path.join(work, "n4-7_T3_constant")
    os.rename(os.path.join(group_dir, "source-s2.h5"), os.path.join(group_dir, "source-s5.h5"))
    with open(os.path.join(group_dir, "source-s2.h5.failed"), "w") as f:
        f.write("(the test marks seed 2 failed)\n")
    observations = {k.replace("n4-7_T3_constant/s2-", "n4-7_T3_constant/s5-"): v
                    for k, v in observations.items()}
    with open(os.path.join(work, "observations.json"), "w") as f:
        json.dump(observations, f)
    two = subprocess.run(
        [TOOL, "--build", build, "--work", work, "--groups", "4-7:3:constant,4-7:1000:constant",
         "--pairs", "16", "--knobs", identity, "--reference", "dt-factor=0.01", "--settle-time-s",
         "5e-5", "--report-only", "--json", os.path.join(work, "two.json"), "--pairs-json",
         os.path.join(work, "two-pairs.json")], capture_output=True, text=True, timeout=300)
    check(two.returncode == 0, f"two groups, one without sources: {two.stderr[-2000:]}")
    if two.returncode == 0:
        kept = json.load(open(os.path.join(work, "two.json")))["n4-7_T3_constant"][identity]
        check(kept["n"] == 16, f"two groups: {kept['n']} pairs of the first, want 16 (seed 5 "
              "replacing seed 2)")
        check(not os.path.exists(os.path.join(work, "n4-7_T1000_constant", "source-s1.h5")),
              "--report-only grew a source")
# Bad input names the value.
bad = subprocess.run([TOOL, "--build", build, "--work", work, "--groups", "7-4:3:constant"],
                     capture_output=True, text=True, timeout=60)
check(bad.returncode != 0 and "7-4:3:constant" in bad.stderr, f"bad group: {bad.stderr}")

for p in problems:
    print("FAIL:", p)
sys.exit(1 if problems else 0)
