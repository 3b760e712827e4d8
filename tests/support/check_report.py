#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks a `dustgrow campaign report` folder against the archive's summary
(as `dustgrow campaign summary --json` gives it). Prints one line per problem
and exits 1 if there is any; 0 and "ok N figures" otherwise.

    check_report.py REPORT_DIR SUMMARY_JSON [--expect-failed K] [--expect-trajectory]
"""
import json
import math
import os
import re
import sys

import numpy as np
from matplotlib import image

problems = []


def problem(text):
    problems.append(text)


def same(a, b):
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b


def main():
    folder, summary_path = sys.argv[1], sys.argv[2]
    expect_failed = None
    if "--expect-failed" in sys.argv:
        expect_failed = int(sys.argv[sys.argv.index("--expect-failed") + 1])
    with open(summary_path) as f:
        summary = json.load(f)
    with open(os.path.join(folder, "figures.json")) as f:
        listing = json.load(f)
    names = {item["name"] for item in listing["figures"]}
    metrics = sorted({r["metric"] for r in summary["groups"]})
    # Every promised figure is there.
    # (an archive whose tasks all failed has no figures, only the failures)
    expected = ({"sensitivity", "size", "replicas"} | {f"temperature_{m}" for m in metrics}
                if summary["groups"] else set())
    if any(r["method"] == "collision" and r["n"] >= 1 for r in summary["groups"]):
        expected |= {f"overview_N{n}" for n in
                     {r["n_monomers"] for r in summary["groups"] if r["method"] == "collision"}}
    if summary["ratios"]:
        expected.add("ratio")
    if "--expect-trajectory" in sys.argv:
        expected.add("growth")
    if summary["groups"] and not any(n.startswith("renders_") for n in names):
        problem("no renders")
    for name in sorted(expected - names):
        problem(f"figure {name} missing from figures.json")
    # Each figure: files present, PNG of the stated size and not blank.
    for item in listing["figures"]:
        for key in ("png", "pdf", "data"):
            path = os.path.join(folder, item[key])
            if not os.path.isfile(path) or os.path.getsize(path) == 0:
                problem(f"{item['name']}: {item[key]} missing or empty")
        png = os.path.join(folder, item["png"])
        if os.path.isfile(png):
            pixels = image.imread(png)
            height, width = pixels.shape[:2]
            if [width, height] != item["png_size"]:
                problem(f"{item['png']}: {width}x{height}, stated {item['png_size']}")
            if width < 400 or height < 250:
                problem(f"{item['png']}: only {width}x{height} pixels")
            if float(np.var(pixels[..., :3])) < 1e-4:
                problem(f"{item['png']}: blank (pixel variance {np.var(pixels[..., :3]):.2e})")
        with open(os.path.join(folder, item["pdf"]), "rb") as f:
            if f.read(5) != b"%PDF-":
                problem(f"{item['pdf']}: not a PDF")
    # The plotted ensemble rows are the archive's summary, value for value.
    keyed = {}
    for kind in ("groups", "temperature_slopes", "ratios"):
        for r in summary[kind]:
            key = (kind, r.get("method"), r.get("distribution"), r["n_monomers"],
                   r.get("temperature_K"), r["metric"])
            keyed[key] = r
    checked = 0
    for item in listing["figures"]:
        with open(os.path.join(folder, item["data"])) as f:
            data = json.load(f)["data"]
        if not isinstance(data, list) or item["name"].startswith(("renders_", "growth")):
            continue
        for r in data:
            kind = ("temperature_slopes" if "slope" in r else
                    "ratios" if "ratio" in r else "groups")
            key = (kind, r.get("method"), r.get("distribution"), r["n_monomers"],
                   r.get("temperature_K"), r["metric"])
            if key not in keyed:
                problem(f"{item['data']}: a row the summary does not have: {key}")
                continue
            for field, value in keyed[key].items():
                if not same(r.get(field), value):
                    problem(f"{item['data']}: {key} {field} = {r.get(field)}, summary {value}")
            checked += 1
    if checked == 0 and summary["groups"]:
        problem("no figure data row was checked against the summary")
    # index.html references only files that exist, and every figure.
    with open(os.path.join(folder, "index.html")) as f:
        page = f.read()
    for ref in re.findall(r'(?:src|href)="([^"#]+)"', page):
        if not os.path.isfile(os.path.join(folder, ref)):
            problem(f"index.html references {ref}, which does not exist")
    for item in listing["figures"]:
        if f'src="{item["png"]}"' not in page:
            problem(f"index.html does not show {item['png']}")
    if expect_failed is not None:
        if listing["tasks_failed"] != expect_failed:
            problem(f"figures.json: tasks_failed {listing['tasks_failed']}, expected "
                    f"{expect_failed}")
        if expect_failed > 0 and "Failed tasks" not in page:
            problem("index.html lists no failed tasks")
    for text in problems:
        print(text)
    if problems:
        sys.exit(1)
    print(f"ok {len(listing['figures'])} figures, {checked} rows checked")


main()
