#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The figures of a dustgrow campaign archive, as the paper shows them.

Run by `dustgrow campaign report ARCHIVE --out DIR` (which finds this file,
picks a Python with NumPy, h5py and matplotlib, writes into a fresh folder and
moves it into place only when everything is written). Run by hand it writes
into --out directly:

    campaign_report.py ARCHIVE --out DIR [--dustgrow EXE] [--group SPEC] ...

Every figure is a PNG and a PDF, with a JSON file of exactly what it plots
beside it (the ensemble rows are the archive's /summary, unchanged), and
index.html shows them with the tables. figures.json lists every figure with
its files and the PNG's size in pixels. Exit status: 0 done, 2 bad input
(a missing package, an archive that is none or holds no finished task).
"""

import argparse
import importlib.util
import json
import math
import os
import subprocess
import sys

METRICS = ["anc", "fractal_dim", "p_abc", "p_kbm", "p_fes", "p_fee", "p_ch", "p_gcs"]
LABELS = {
    "anc": "ANC (contacts per monomer)",
    "fractal_dim": "fractal dimension $D_f$",
    "p_abc": "$P_{abc}$ (equivalent ellipsoid)",
    "p_kbm": "$P_{KBM}$ (gyration sphere)",
    "p_fes": "$P_{fes}$ (enclosing sphere)",
    "p_fee": "$P_{fee}$ (enclosing ellipsoid)",
    "p_ch": "$P_{ch}$ (convex hull)",
    "p_gcs": "$P_{gcs}$ (cross section)",
}
SHORT = {"anc": "ANC", "fractal_dim": "D_f", "p_abc": "P_abc", "p_kbm": "P_KBM",
         "p_fes": "P_fes", "p_fee": "P_fee", "p_ch": "P_ch", "p_gcs": "P_gcs"}
# The same colour for the same distribution in every figure.
COLOURS = {"constant": "#1b6ca8", "lognormal": "#d1603d"}
DISTRIBUTIONS = ["constant", "lognormal"]
DPI = 100


def fail(message, status=2):
    print(f"dustgrow campaign report: {message}", file=sys.stderr)
    sys.exit(status)


def check_modules():
    missing = [m for m in ("numpy", "h5py", "matplotlib") if importlib.util.find_spec(m) is None]
    if missing:
        debian = {"numpy": "python3-numpy", "h5py": "python3-h5py",
                  "matplotlib": "python3-matplotlib"}
        fail(f"{sys.executable} lacks {', '.join(missing)}: install "
             f"{' '.join(debian[m] for m in missing)} (tools/install-deps does)")


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def read_archive(path):
    import h5py
    import numpy as np
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        fail(f"{path}: not an HDF5 file ({e})")
    with f:
        if text(f.attrs.get("format", "")) != "dustgrow campaign":
            fail(f"{path}: not a dustgrow campaign archive (no format = \"dustgrow campaign\")")
        archive = {
            "path": path,
            "name": text(f.attrs["campaign_name"]),
            "tasks_total": int(f.attrs["tasks_total"]),
            "updated_unix": float(f.attrs["updated_unix"]),
            "summary": json.loads(text(np.ravel(f["summary/json"][()])[0])),
            "tasks": [],
            "metric_options": metric_options(text(f.attrs["physics_text"])),
        }
        for tid, g in f["tasks"].items():
            a = g.attrs
            task = {
                "id": tid, "method": text(a["method"]), "distribution": text(a["distribution"]),
                "temperature_K": float(a["temperature_K"]), "n_monomers": int(a["n_monomers"]),
                "replica": int(a["replica"]), "status": text(a["status"]),
                "failure_reason": text(a["failure_reason"]),
                "growth_wall_s": float(a["growth_wall_s"]), "seed": int(a["seed"]),
                "metrics": {}, "trajectory": "trajectory" in g,
            }
            if task["status"] == "complete":
                m = g["metrics"].attrs
                for name in METRICS:
                    if name in m:
                        v = float(m[name])
                        task["metrics"][name] = None if math.isnan(v) else v
                task["positions_cm"] = np.asarray(g["positions_cm"][()])
                task["radii_cm"] = np.asarray(g["radii_cm"][()])
            archive["tasks"].append(task)
    return archive


def metric_options(physics_text):
    """The campaign's metric knobs (its physics text) as `dustgrow measure`
    options, so that frames are measured as the final aggregates were."""
    flags = {"points_fee": "--points-fee", "points_ch": "--points-ch",
             "gcs_directions": "--gcs-directions", "gcs_method": "--gcs-method",
             "gcs_grid_fraction": "--gcs-grid-fraction", "inertia": "--inertia",
             "mvee_tolerance": "--mvee-tolerance", "contact_tolerance": "--contact-tolerance"}
    out = []
    for line in physics_text.splitlines():
        key, _, value = line.partition(" = ")
        if key in flags:
            out += [flags[key], value]
    return out


def metrics_present(archive):
    present = set()
    for row in archive["summary"]["groups"]:
        present.add(row["metric"])
    return [m for m in METRICS if m in present]


def rows(summary, **match):
    out = []
    for row in summary:
        if all(row.get(k) == v for k, v in match.items()):
            out.append(row)
    return out


def defined(x):
    return x is not None and not (isinstance(x, float) and math.isnan(x))


def panels(nrows, ncols, figsize, legend=True):
    """A figure of nrows × ncols panels and, below them, a row for the legend
    (matplotlib 3.6's constrained layout keeps it clear of the panels)."""
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=figsize, layout="constrained")
    ratios = [1.0] * nrows + ([0.13 * max(1, nrows) ** 0.3] if legend else [])
    gs = fig.add_gridspec(nrows + (1 if legend else 0), ncols, height_ratios=ratios)
    axes = [[fig.add_subplot(gs[r, c]) for c in range(ncols)] for r in range(nrows)]
    legend_ax = None
    if legend:
        legend_ax = fig.add_subplot(gs[nrows, :])
        legend_ax.axis("off")
    return fig, axes, legend_ax


def blank_unused(axes, used):
    """Switches off the panels after the first `used` (a grid filled row by row)."""
    flat = [ax for row in axes for ax in row]
    for ax in flat[used:]:
        ax.axis("off")


def temperature_shade(dist, t, temps):
    """The distribution's colour, lighter for colder temperatures of `temps`
    (the hottest at full colour); a temperature not in `temps` (sticking)
    gets the full colour."""
    from matplotlib.colors import to_rgb
    base = to_rgb(COLOURS[dist])
    if t not in temps:
        return base
    w = 0.45 + 0.55 * (temps.index(t) / max(1, len(temps) - 1))
    return tuple(1 - w * (1 - c) for c in base)


def put_legend(legend_ax, handles, labels, ncol):
    if handles:
        legend_ax.legend(handles, labels, loc="center", ncol=ncol, fontsize=8, frameon=False)


class Figures:
    """Saves each figure as PNG and PDF with its data, and remembers them."""

    def __init__(self, out):
        self.out = out
        self.items = []

    def save(self, fig, name, title, caption, data):
        import matplotlib.pyplot as plt
        png, pdf, js = name + ".png", name + ".pdf", name + ".json"
        fig.savefig(os.path.join(self.out, png), dpi=DPI)
        fig.savefig(os.path.join(self.out, pdf))
        width, height = fig.canvas.get_width_height()
        plt.close(fig)
        with open(os.path.join(self.out, js), "w") as f:
            json.dump({"figure": name, "title": title, "data": data}, f, indent=1)
        self.items.append({"name": name, "title": title, "caption": caption, "png": png,
                           "pdf": pdf, "data": js, "png_size": [width, height]})


def temperature_figures(figs, archive, metrics):
    """Per metric: mean ± SE against T, one panel per N, the two distributions
    side by side (offset in T), sequential sticking as a band."""
    summary = archive["summary"]["groups"]
    ns = sorted({r["n_monomers"] for r in summary if r["method"] == "collision"})
    if not ns:
        return
    for metric in metrics:
        fig, axes, legend_ax = panels(1, len(ns), (max(8.0, 4.2 * len(ns) + 0.8), 4.6))
        data = []
        for ax, n in zip(axes[0], ns):
            temps = sorted({r["temperature_K"] for r in rows(summary, method="collision",
                                                            n_monomers=n, metric=metric)})
            for k, dist in enumerate(DISTRIBUTIONS):
                shift = 0.93 if k == 0 else 1.075  # side by side on the log axis
                group = [r for r in rows(summary, method="collision", distribution=dist,
                                         n_monomers=n, metric=metric) if defined(r["mean"])]
                group.sort(key=lambda r: r["temperature_K"])
                data += group
                if group:
                    t = [r["temperature_K"] * shift for r in group]
                    ax.errorbar(t, [r["mean"] for r in group],
                                yerr=[r["se"] if defined(r["se"]) else 0 for r in group],
                                fmt="o-", ms=4, lw=1.2, capsize=3, color=COLOURS[dist],
                                label=f"{dist} (collisions)")
                    for r, x in zip(group, t):  # n per point, along the panel's foot
                        ax.annotate(f"{r['n']}", (x, 0.02 + 0.06 * k), xycoords=("data", "axes fraction"),
                                    ha="center", fontsize=7, color=COLOURS[dist])
                stick = [r for r in rows(summary, method="sticking", distribution=dist,
                                         n_monomers=n, metric=metric) if defined(r["mean"])]
                data += stick
                for r in stick:
                    se = r["se"] if defined(r["se"]) else 0.0
                    ax.axhspan(r["mean"] - se, r["mean"] + se, color=COLOURS[dist], alpha=0.15,
                               lw=0)
                    ax.axhline(r["mean"], color=COLOURS[dist], ls="--", lw=1,
                               label=f"{dist} sticking (n = {r['n']})")
            ax.set_xscale("log")
            low, high = ax.get_ylim()  # a band along the foot for the n labels
            ax.set_ylim(low - 0.18 * (high - low), high)
            if temps:
                ax.set_xticks(temps)
                ax.set_xticklabels([f"{t:g}" for t in temps])
                ax.set_xlim(min(temps) / 1.6, max(temps) * 1.6)
            ax.minorticks_off()
            ax.set_xlabel("gas temperature T (K)")
            ax.set_ylabel(LABELS[metric])
            ax.set_title(f"N = {n}", fontsize=10)
            ax.grid(alpha=0.3, which="major")
        handles, labels = axes[0][0].get_legend_handles_labels()
        if handles:
            put_legend(legend_ax, handles, labels, min(2 if len(ns) == 1 else 4, len(handles)))
        fig.suptitle(f"{SHORT[metric]} against temperature (mean ± SE; numbers: n per point)",
                     fontsize=11)
        figs.save(fig, f"temperature_{metric}", f"{SHORT[metric]} against temperature",
                  "Ensemble mean ± standard error of the collision-grown aggregates against "
                  "the gas temperature, one panel per N; constant and lognormal radii side by "
                  "side (offset in T for legibility); dashed lines and bands: sequential "
                  "sticking, mean ± SE. The small numbers are the replicas per point.", data)


def overview_figure(figs, archive, metrics, n):
    """All metrics against T for one N (the README's figure)."""
    summary = archive["summary"]["groups"]
    cols = 4
    rows_ = math.ceil(len(metrics) / cols)
    fig, axes, legend_ax = panels(rows_, cols, (13, 3.0 * rows_ + 0.8))
    data = []
    for i, metric in enumerate(metrics):
        ax = axes[i // cols][i % cols]
        temps = set()
        for k, dist in enumerate(DISTRIBUTIONS):
            shift = 0.93 if k == 0 else 1.075
            group = sorted([r for r in rows(summary, method="collision", distribution=dist,
                                            n_monomers=n, metric=metric) if defined(r["mean"])],
                           key=lambda r: r["temperature_K"])
            data += group
            temps |= {r["temperature_K"] for r in group}
            if group:
                ax.errorbar([r["temperature_K"] * shift for r in group], [r["mean"] for r in group],
                            yerr=[r["se"] if defined(r["se"]) else 0 for r in group], fmt="o-",
                            ms=3.5, lw=1.1, capsize=2.5, color=COLOURS[dist], label=dist)
            for r in rows(summary, method="sticking", distribution=dist, n_monomers=n,
                          metric=metric):
                if defined(r["mean"]):
                    data.append(r)
                    se = r["se"] if defined(r["se"]) else 0.0
                    ax.axhspan(r["mean"] - se, r["mean"] + se, color=COLOURS[dist], alpha=0.15, lw=0)
                    ax.axhline(r["mean"], color=COLOURS[dist], ls="--", lw=1,
                               label=f"{dist} sticking")
        ax.set_xscale("log")
        if temps:
            ts = sorted(temps)
            ax.set_xticks(ts)
            ax.set_xticklabels([f"{t:g}" for t in ts], fontsize=8)
            ax.set_xlim(min(ts) / 1.6, max(ts) * 1.6)
        ax.minorticks_off()
        ax.set_title(LABELS[metric], fontsize=9)
        ax.tick_params(labelsize=8)
        if i // cols == rows_ - 1:
            ax.set_xlabel("T (K)", fontsize=9)
        ax.grid(alpha=0.3)
    blank_unused(axes, len(metrics))
    handles, labels = axes[0][0].get_legend_handles_labels()
    if handles:
        put_legend(legend_ax, handles, labels, 4)
    fig.suptitle(f"N = {n}: every metric against temperature (mean ± SE)", fontsize=11)
    figs.save(fig, f"overview_N{n}", f"N = {n}: every metric against temperature",
              "All eight metrics against temperature for this N, both radius distributions "
              "(mean ± SE); dashed lines and bands: sequential sticking.", data)


def sensitivity_figure(figs, archive, metrics):
    slopes = [s for s in archive["summary"]["temperature_slopes"] if defined(s["slope"])]
    ns = sorted({s["n_monomers"] for s in slopes})
    if not ns:
        return
    fig, axes, _ = panels(1, len(ns), (max(7.0, 5.5 * len(ns) + 0.8), 4.2), legend=False)
    data = []
    for ax, n in zip(axes[0], ns):
        for k, dist in enumerate(DISTRIBUTIONS):
            xs, ys, es = [], [], []
            for i, metric in enumerate(metrics):
                for s in slopes:
                    if (s["n_monomers"], s["distribution"], s["metric"]) == (n, dist, metric):
                        xs.append(i + (-0.15 if k == 0 else 0.15))
                        ys.append(s["slope"])
                        es.append(s["uncertainty"] if defined(s["uncertainty"]) else 0)
                        data.append(s)
            if xs:
                ax.errorbar(xs, ys, yerr=es, fmt="o", ms=4, capsize=3, color=COLOURS[dist],
                            label=dist)
        ax.axhline(0, color="0.4", lw=0.8)
        ax.set_xticks(range(len(metrics)))
        ax.set_xticklabels([SHORT[m] for m in metrics], rotation=30, fontsize=8)
        ax.set_ylabel("slope d(mean)/d ln T (per e-fold of T)")
        ax.set_title(f"N = {n}", fontsize=10)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=8, frameon=False)
    fig.suptitle("Temperature sensitivity: weighted least-squares slope against ln T ± 1σ",
                 fontsize=11)
    figs.save(fig, "sensitivity", "Temperature sensitivity",
              "Slope of each metric's mean against ln T (weights 1/SE², groups with n ≥ 2) "
              "with its uncertainty, per N and distribution; 0 is no temperature dependence.",
              data)


def ratio_figure(figs, archive, metrics):
    ratios = [r for r in archive["summary"]["ratios"]
              if r["method"] == "collision" and defined(r["ratio"])]
    if not ratios:
        return
    ns = sorted({r["n_monomers"] for r in ratios})
    markers = ["o", "s", "^", "D", "v"]
    greys = ["0.1", "0.4", "0.65"]
    cols = 4
    rows_ = math.ceil(len(metrics) / cols)
    fig, axes, legend_ax = panels(rows_, cols, (13, 3.0 * rows_ + 0.8))
    data = []
    for i, metric in enumerate(metrics):
        ax = axes[i // cols][i % cols]
        for j, n in enumerate(ns):
            group = sorted([r for r in ratios if r["metric"] == metric and r["n_monomers"] == n],
                           key=lambda r: r["temperature_K"])
            data += group
            if group:
                ax.errorbar([r["temperature_K"] for r in group], [r["ratio"] for r in group],
                            yerr=[r["uncertainty"] if defined(r["uncertainty"]) else 0
                                  for r in group],
                            fmt=markers[j % len(markers)] + "-", ms=3.5, lw=1, capsize=2.5,
                            color=greys[j % len(greys)], label=f"N = {n}")
        ax.axhline(1, color=COLOURS["lognormal"], lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_title(LABELS[metric], fontsize=9)
        ax.tick_params(labelsize=8)
        if i // cols == rows_ - 1:
            ax.set_xlabel("T (K)", fontsize=9)
        if i % cols == 0:
            ax.set_ylabel("constant / lognormal", fontsize=9)
        ax.grid(alpha=0.3)
    blank_unused(axes, len(metrics))
    handles, labels = axes[0][0].get_legend_handles_labels()
    if handles:
        put_legend(legend_ax, handles, labels, len(ns))
    fig.suptitle("Ratio of the constant to the lognormal ensemble mean against T (± 1σ)",
                 fontsize=11)
    figs.save(fig, "ratio", "Constant / lognormal ratio",
              "Ratio of the ensemble means of constant and lognormal radii at the same N and "
              "T, with its propagated uncertainty; 1 (dotted) is no effect of the radius "
              "spread.", data)


def size_figure(figs, archive, metrics):
    """Every metric against N: one line per (distribution, T), sticking beside."""
    summary = archive["summary"]["groups"]
    ns = sorted({r["n_monomers"] for r in summary})
    temps = sorted({r["temperature_K"] for r in summary if r["method"] == "collision"})
    if not ns:
        return
    cols = 4
    rows_ = math.ceil(len(metrics) / cols)
    fig, axes, legend_ax = panels(rows_, cols, (13, 3.0 * rows_ + 1.1))
    data = []

    def shade(dist, t):
        return temperature_shade(dist, t, temps)

    for i, metric in enumerate(metrics):
        ax = axes[i // cols][i % cols]
        for k, dist in enumerate(DISTRIBUTIONS):
            for t in temps:
                group = sorted([r for r in rows(summary, method="collision", distribution=dist,
                                                temperature_K=t, metric=metric)
                                if defined(r["mean"])], key=lambda r: r["n_monomers"])
                data += group
                if group:
                    ax.errorbar([r["n_monomers"] * (0.97 if k == 0 else 1.03) for r in group],
                                [r["mean"] for r in group],
                                yerr=[r["se"] if defined(r["se"]) else 0 for r in group],
                                fmt="o-", ms=3, lw=1, capsize=2, color=shade(dist, t),
                                label=f"{dist}, {t:g} K")
            stick = sorted([r for r in rows(summary, method="sticking", distribution=dist,
                                            metric=metric) if defined(r["mean"])],
                           key=lambda r: r["n_monomers"])
            data += stick
            if stick:
                ax.errorbar([r["n_monomers"] * (1.09 if k == 0 else 1.15) for r in stick],
                            [r["mean"] for r in stick],
                            yerr=[r["se"] if defined(r["se"]) else 0 for r in stick],
                            fmt="s--", ms=4, mfc="white", lw=1, capsize=2, color=COLOURS[dist],
                            label=f"{dist}, sticking")
        ax.set_xscale("log")
        ax.set_xticks(ns)
        ax.set_xticklabels([str(n) for n in ns], fontsize=8)
        ax.set_xlim(min(ns) / 1.5, max(ns) * 1.5)
        ax.minorticks_off()
        ax.set_title(LABELS[metric], fontsize=9)
        ax.tick_params(labelsize=8)
        if i // cols == rows_ - 1:
            ax.set_xlabel("monomers N", fontsize=9)
        ax.grid(alpha=0.3)
    blank_unused(axes, len(metrics))
    handles, labels = axes[0][0].get_legend_handles_labels()
    if handles:
        put_legend(legend_ax, handles, labels, min(6, len(handles)))
    fig.suptitle("Size dependence: every metric against N (mean ± SE; colder = lighter)",
                 fontsize=11)
    figs.save(fig, "size", "Size dependence",
              "Each metric's ensemble mean against the number of monomers, one line per "
              "distribution and temperature (lighter = colder), sequential sticking as open "
              "squares beside them.", data)


def choose_group(archive, spec):
    """(method, N, T) of the replica figure: --group METHOD/N[/T], or the
    collision group with the most finished tasks (coldest first)."""
    done = [t for t in archive["tasks"] if t["status"] == "complete"]
    if spec:
        parts = spec.split("/")
        try:
            method, n = parts[0], int(parts[1])
            temp = float(parts[2].rstrip("K")) if len(parts) > 2 else 0.0
        except (IndexError, ValueError):
            fail(f"--group = {spec!r}; allowed: METHOD/N/T (collision/30/3) or sticking/N")
        if not any((t["method"], t["n_monomers"], t["temperature_K"]) == (method, n, temp)
                   for t in done):
            fail(f"--group = {spec!r}; allowed: a group with finished tasks")
        return method, n, temp
    counts = {}
    for t in done:
        key = (t["method"], t["n_monomers"], t["temperature_K"])
        counts[key] = counts.get(key, 0) + 1
    return max(counts, key=lambda k: (k[0] == "collision", counts[k], -k[2], k[1]))


def replica_figure(figs, archive, metrics, group):
    import numpy as np
    method, n, temp = group
    tasks = [t for t in archive["tasks"] if t["status"] == "complete" and
             (t["method"], t["n_monomers"], t["temperature_K"]) == group]
    cols = 4
    rows_ = math.ceil(len(metrics) / cols)
    fig, axes, _ = panels(rows_, cols, (13, 2.9 * rows_ + 0.6), legend=False)
    rng = np.random.default_rng(1)
    data = {}
    for i, metric in enumerate(metrics):
        ax = axes[i // cols][i % cols]
        for k, dist in enumerate(DISTRIBUTIONS):
            values = [t["metrics"].get(metric) for t in tasks if t["distribution"] == dist]
            values = [v for v in values if defined(v)]
            data.setdefault(dist, {})[metric] = values
            if len(values) >= 2 and np.ptp(values) > 0:
                parts = ax.violinplot([values], positions=[k], widths=0.7, showextrema=False)
                for body in parts["bodies"]:
                    body.set_facecolor(COLOURS[dist])
                    body.set_alpha(0.25)
            if values:
                ax.scatter(k + rng.uniform(-0.12, 0.12, len(values)), values, s=10,
                           color=COLOURS[dist], zorder=3)
                ax.hlines(np.mean(values), k - 0.3, k + 0.3, color="k", lw=1)
        ax.set_xticks([0, 1])
        ax.set_xticklabels([f"{d}\n(n = {len(data[d][metric])})" for d in DISTRIBUTIONS],
                           fontsize=8)
        ax.set_xlim(-0.6, 1.6)
        ax.set_title(LABELS[metric], fontsize=9)
        ax.tick_params(axis="y", labelsize=8)
        ax.grid(alpha=0.3, axis="y")
    blank_unused(axes, len(metrics))
    where = f"{method}, N = {n}" + (f", T = {temp:g} K" if method == "collision" else "")
    fig.suptitle(f"Distribution over replicas: {where} (points: aggregates; bar: mean)",
                 fontsize=11)
    figs.save(fig, "replicas", f"Replicas of {where}",
              f"Every finished aggregate of {where}, per distribution: the points are the "
              "replicas (jittered sideways), the shaded violins their density, the bar the mean.",
              {"group": {"method": method, "n_monomers": n, "temperature_K": temp},
               "values": data})


def sphere_sprite(rgb, size=96):
    """A Lambert-shaded sphere with a highlight, as an RGBA image."""
    import numpy as np
    y, x = np.mgrid[-1:1:size * 1j, -1:1:size * 1j]
    r2 = x * x + y * y
    inside = r2 <= 1.0
    z = np.sqrt(np.clip(1.0 - r2, 0.0, 1.0))
    light = np.array([-0.45, 0.55, 0.70])
    light /= np.linalg.norm(light)
    lambert = np.clip(x * light[0] + (-y) * light[1] + z * light[2], 0.0, 1.0)
    shade = 0.22 + 0.78 * lambert
    spec = np.clip(lambert, 0, 1) ** 40 * 0.55
    img = np.zeros((size, size, 4))
    for c in range(3):
        img[..., c] = np.clip(rgb[c] * shade + spec, 0, 1)
    img[..., 3] = inside.astype(float)
    # a thin dark rim separates touching spheres
    rim = (r2 > 0.9) & inside
    img[rim, :3] *= 0.6
    return img


def render(ax, positions, radii, rgb):
    """Orthographic view along the smallest principal axis, spheres drawn far
    to near at their real radii."""
    import numpy as np
    x = positions - (positions * (radii ** 3)[:, None]).sum(0) / (radii ** 3).sum()
    if len(radii) >= 3:
        w, v = np.linalg.eigh(np.cov(x.T))
        x = x @ v[:, ::-1]  # largest spread along the horizontal axis
    sprite = sphere_sprite(rgb)
    order = np.argsort(x[:, 2])
    for i in order:
        r = radii[i]
        ax.imshow(sprite, extent=(x[i, 0] - r, x[i, 0] + r, x[i, 1] - r, x[i, 1] + r),
                  interpolation="bilinear", zorder=2)
    lo = (x[:, :2] - radii[:, None]).min(0)
    hi = (x[:, :2] + radii[:, None]).max(0)
    span = max(hi - lo) * 1.08
    c = (lo + hi) / 2
    ax.set_xlim(c[0] - span / 2, c[0] + span / 2)
    ax.set_ylim(c[1] - span / 2, c[1] + span / 2)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_visible(False)
    # scale bar: the largest 1, 2 or 5 × 10^k µm below a quarter of the view
    target = span / 4 * 1e4
    k = math.floor(math.log10(target))
    bar = max(b * 10 ** k for b in (1, 2, 5) if b * 10 ** k <= target)
    x0 = c[0] - span / 2 + span * 0.05
    y0 = c[1] - span / 2 + span * 0.05
    ax.plot([x0, x0 + bar * 1e-4], [y0, y0], color="k", lw=2, zorder=3)
    ax.text(x0 + bar * 1e-4 / 2, y0 + span * 0.02, f"{bar:g} µm", ha="center", va="bottom",
            fontsize=7, zorder=3)


def render_figures(figs, archive, metric):
    from matplotlib.colors import to_rgb
    done = [t for t in archive["tasks"] if t["status"] == "complete"]
    keys = sorted({(t["method"], t["distribution"], t["n_monomers"]) for t in done})
    for method, dist, n in keys:
        temps = sorted({t["temperature_K"] for t in done
                        if (t["method"], t["distribution"], t["n_monomers"]) == (method, dist, n)})
        picks = []
        for temp in temps:
            group = [t for t in done if (t["method"], t["distribution"], t["n_monomers"],
                                         t["temperature_K"]) == (method, dist, n, temp)
                     and defined(t["metrics"].get(metric))]
            group.sort(key=lambda t: (t["metrics"][metric], t["id"]))
            if not group:
                continue
            chosen = [("lowest", group[0]), ("median", group[(len(group) - 1) // 2]),
                      ("highest", group[-1])]
            if len(group) == 1:  # each aggregate drawn once
                chosen = [("only", group[0])]
            elif len(group) == 2:
                chosen = [chosen[0], chosen[2]]
            picks.append((temp, chosen))
        if not picks:
            continue
        cols = max(len(chosen) for _, chosen in picks)
        fig, axes, _ = panels(len(picks), cols, (max(6.0, 3.0 * cols), 3.0 * len(picks) + 0.5),
                              legend=False)
        data = []
        for row, (temp, chosen) in enumerate(picks):
            for col in range(len(chosen), cols):
                axes[row][col].axis("off")
            for col, (which, t) in enumerate(chosen):
                ax = axes[row][col]
                render(ax, t["positions_cm"], t["radii_cm"], to_rgb(COLOURS[dist]))
                where = f"{temp:g} K, " if method == "collision" else ""
                which_text = "" if which == "only" else which + " "
                ax.set_title(f"{where}{which_text}{SHORT[metric]} = {t['metrics'][metric]:.3f}\n"
                             f"replica {t['replica']}, task {t['id'][:8]}", fontsize=8)
                data.append({"temperature_K": temp, "which": which, "task": t["id"],
                             "replica": t["replica"], "value": t["metrics"][metric]})
        title = f"{method}, {dist} radii, N = {n}"
        fig.suptitle(f"{title}: the lowest, median and highest {SHORT[metric]} per group",
                     fontsize=10)
        figs.save(fig, f"renders_{method}_{dist}_N{n}", f"Aggregates: {title}",
                  f"Renders of real aggregates (spheres at their radii, orthographic along the "
                  f"smallest principal axis): per group the replicas with the lowest, median and "
                  f"highest {SHORT[metric]}.", data)


def measure_frames(dustgrow, archive, metrics, limit):
    """Every trajectory frame of the tasks that kept one, measured by
    `dustgrow measure --frames`."""
    from concurrent.futures import ThreadPoolExecutor
    tasks = [t for t in archive["tasks"] if t["status"] == "complete" and t["trajectory"]]
    tasks.sort(key=lambda t: (t["method"], t["distribution"], t["temperature_K"], t["replica"]))

    def measure(t):
        cmd = [dustgrow, "measure", archive["path"], "--task", t["id"], "--frames", "--json",
               "--metrics", ",".join(metrics), "--seed", str(t["seed"])] + archive["metric_options"]
        return t, subprocess.run(cmd, capture_output=True, text=True)

    out = []
    # one dustgrow measure per task, as many at once as there are cores; the
    # order of the results is the order of the tasks
    with ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)) as pool:
        for t, done in pool.map(measure, tasks[:limit]):
            if done.returncode != 0:
                fail(f"measuring the frames of task {t['id']} failed: {done.stderr.strip()}", 1)
            frames = [{"collision": row["collision"], "n_monomers": row["n_monomers"],
                       "metrics": {m: row["metrics"][m]["value"] for m in metrics}}
                      for row in json.loads(done.stdout)]
            out.append({"task": t["id"], "method": t["method"],
                        "distribution": t["distribution"], "temperature_K": t["temperature_K"],
                        "replica": t["replica"],
                        "final": {"n_monomers": t["n_monomers"], "metrics": t["metrics"]},
                        "frames": frames})
    return out


def growth_figure(figs, traces, metrics):
    temps = sorted({t["temperature_K"] for t in traces if t["method"] == "collision"})
    cols = 4
    rows_ = math.ceil(len(metrics) / cols)
    fig, axes, legend_ax = panels(rows_, cols, (13, 3.0 * rows_ + 0.9))

    def shade(dist, t):  # sticking (no temperature): the distribution's colour
        return temperature_shade(dist, t, temps)

    def style(tr):
        return "--" if tr["method"] == "sticking" else "-"

    for i, metric in enumerate(metrics):
        ax = axes[i // cols][i % cols]
        for tr in traces:
            pts = [(f["n_monomers"], f["metrics"][metric]) for f in tr["frames"]
                   if defined(f["metrics"][metric])]
            if pts:
                colour = shade(tr["distribution"], tr["temperature_K"])
                ax.plot([p[0] for p in pts], [p[1] for p in pts], lw=0.9, alpha=0.85,
                        color=colour, ls=style(tr))
                final = tr["final"]["metrics"].get(metric)
                if defined(final):
                    ax.plot([tr["final"]["n_monomers"]], [final], "o", ms=3.5, color=colour,
                            mec="k", mew=0.4)
        ax.set_title(LABELS[metric], fontsize=9)
        ax.tick_params(labelsize=8)
        if i // cols == rows_ - 1:
            ax.set_xlabel("monomers so far", fontsize=9)
        ax.grid(alpha=0.3)
    blank_unused(axes, len(metrics))
    from matplotlib.lines import Line2D
    handles = []
    for dist in DISTRIBUTIONS:
        for t in temps:
            if any(tr["distribution"] == dist and tr["temperature_K"] == t and
                   tr["method"] == "collision" for tr in traces):
                handles.append(Line2D([], [], color=shade(dist, t), label=f"{dist}, {t:g} K"))
        if any(tr["distribution"] == dist and tr["method"] == "sticking" for tr in traces):
            handles.append(Line2D([], [], color=shade(dist, -1), ls="--",
                                  label=f"{dist}, sticking"))
    handles.append(Line2D([], [], marker="o", ls="", color="0.5", mec="k", mew=0.4,
                          label="final (relaxed) aggregate"))
    put_legend(legend_ax, handles, [x.get_label() for x in handles], min(6, len(handles)))
    fig.suptitle("Along the growth: each metric after every collision, for the tasks that "
                 "kept their trajectory", fontsize=11)
    figs.save(fig, "growth", "Porosity along the growth",
              "Each metric of the aggregate after every collision (the stored trajectory "
              "frames, before the final relaxation), one line per task (lighter = colder), "
              "against the number of monomers it had then; the dot is the final relaxed "
              "aggregate.", traces)


def fmt(v, digits=4):
    return "–" if not defined(v) else f"{v:.{digits}g}"


def write_index(out, archive, figs, metrics, failed, traces):
    import html as h
    from datetime import datetime, timezone
    done = [t for t in archive["tasks"] if t["status"] == "complete"]
    summary = archive["summary"]["groups"]
    updated = datetime.fromtimestamp(archive["updated_unix"], timezone.utc)
    lines = ["<!DOCTYPE html>", "<html><head><meta charset=\"utf-8\">",
             f"<title>dustgrow campaign {h.escape(archive['name'])}</title>",
             "<style>body{font-family:sans-serif;max-width:1250px;margin:2em auto;"
             "color:#222}table{border-collapse:collapse;font-size:13px;margin:1em 0}"
             "td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}"
             "th{background:#f2f2f2}td.l,th.l{text-align:left}"
             "img{max-width:100%;border:1px solid #eee}figure{margin:2em 0}"
             "figcaption{font-size:14px;color:#444}</style></head><body>",
             f"<h1>Campaign <code>{h.escape(archive['name'])}</code></h1>",
             f"<p>Archive <code>{h.escape(os.path.basename(archive['path']))}</code>, updated "
             f"{updated:%Y-%m-%d %H:%M} UTC: <b>{len(done)}</b> finished, "
             f"<b>{len(failed)}</b> failed, of {archive['tasks_total']} tasks"
             f"{' (a partial campaign: the figures show what is done, n per point)' if len(done) + len(failed) < archive['tasks_total'] else ''}."
             " Every figure links its PDF and the JSON of what it plots.</p>",
             "<h2>Ensemble means ± standard errors</h2>"]
    groups = sorted({(r["method"], r["distribution"], r["n_monomers"],
                      r["temperature_K"] if defined(r["temperature_K"]) else 0.0)
                     for r in summary})
    lines.append("<table><tr><th class=l>method</th><th class=l>radii</th><th>N</th>"
                 "<th>T (K)</th><th>n</th>" +
                 "".join(f"<th>{SHORT[m]}</th>" for m in metrics) + "</tr>")
    for method, dist, n, temp in groups:
        cells = []
        count = 0
        for m in metrics:
            r = [x for x in summary if (x["method"], x["distribution"], x["n_monomers"],
                                        x["metric"]) == (method, dist, n, m)
                 and (x["temperature_K"] if defined(x["temperature_K"]) else 0.0) == temp]
            if r:
                count = max(count, r[0]["n"])
                cells.append(f"<td>{fmt(r[0]['mean'])} ± {fmt(r[0]['se'], 2)}</td>")
            else:
                cells.append("<td>–</td>")
        lines.append(f"<tr><td class=l>{method}</td><td class=l>{dist}</td><td>{n}</td>"
                     f"<td>{temp:g}</td><td>{count}</td>" if method == "collision" else
                     f"<tr><td class=l>{method}</td><td class=l>{dist}</td><td>{n}</td>"
                     f"<td>–</td><td>{count}</td>")
        lines[-1] += "".join(cells) + "</tr>"
    lines.append("</table>")
    if failed:
        lines.append("<h2>Failed tasks</h2><table><tr><th class=l>task</th><th class=l>group"
                     "</th><th>replica</th><th class=l>reason</th></tr>")
        for t in failed:
            where = f"{t['method']}/{t['distribution']}/N={t['n_monomers']}" + (
                f"/T={t['temperature_K']:g}K" if t["method"] == "collision" else "")
            lines.append(f"<tr><td class=l><code>{t['id']}</code></td><td class=l>{where}</td>"
                         f"<td>{t['replica']}</td><td class=l>{h.escape(t['failure_reason'])}"
                         "</td></tr>")
        lines.append("</table>")
    lines.append("<h2>Figures</h2>")
    for item in figs.items:
        lines.append(f"<figure id=\"{item['name']}\"><h3>{h.escape(item['title'])}</h3>"
                     f"<a href=\"{item['pdf']}\"><img src=\"{item['png']}\" "
                     f"alt=\"{h.escape(item['title'])}\"></a><figcaption>"
                     f"{h.escape(item['caption'])} [<a href=\"{item['pdf']}\">PDF</a>, "
                     f"<a href=\"{item['data']}\">data</a>]</figcaption></figure>")
    if not traces:
        lines.append("<p>No task kept its trajectory ([output] trajectory in the manifest), so "
                     "there is no figure along the growth.</p>")
    lines.append("<p>Made by <code>dustgrow campaign report</code>.</p></body></html>")
    with open(os.path.join(out, "index.html"), "w") as f:
        f.write("\n".join(lines) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("archive")
    parser.add_argument("--out", required=True, help="folder to write into (must exist)")
    parser.add_argument("--dustgrow", default="dustgrow",
                        help="the dustgrow executable (measures trajectory frames)")
    parser.add_argument("--group", default="", help="replica figure: METHOD/N/T or sticking/N")
    parser.add_argument("--render-metric", default="p_fes", choices=METRICS,
                        help="the metric whose lowest, median and highest replicas are drawn")
    parser.add_argument("--frames-tasks", type=int, default=100,
                        help="measure the trajectories of at most this many tasks (0: none)")
    args = parser.parse_args()
    check_modules()
    import matplotlib
    matplotlib.use("Agg")
    if not os.path.isdir(args.out):
        fail(f"--out = {args.out!r}: no such folder")
    archive = read_archive(args.archive)
    done = [t for t in archive["tasks"] if t["status"] == "complete"]
    failed = [t for t in archive["tasks"] if t["status"] != "complete"]
    if not done and not failed:
        fail(f"{args.archive}: no finished task yet ({archive['tasks_total']} in all): "
             "nothing to plot")
    metrics = metrics_present(archive)
    figs = Figures(args.out)
    if not done:  # every task failed: the page lists them, there is nothing to plot
        finish(args, archive, figs, metrics, done, failed, [])
        return
    collision_ns = sorted({t["n_monomers"] for t in done if t["method"] == "collision"})
    for n in collision_ns:
        overview_figure(figs, archive, metrics, n)
    temperature_figures(figs, archive, metrics)
    sensitivity_figure(figs, archive, metrics)
    ratio_figure(figs, archive, metrics)
    size_figure(figs, archive, metrics)
    replica_figure(figs, archive, metrics, choose_group(archive, args.group))
    if args.render_metric not in metrics:
        fail(f"--render-metric = {args.render_metric}; allowed: a metric the archive holds "
             f"({', '.join(metrics)})")
    render_figures(figs, archive, args.render_metric)
    traces = measure_frames(args.dustgrow, archive, metrics, args.frames_tasks) \
        if args.frames_tasks > 0 else []
    if traces:
        growth_figure(figs, traces, metrics)
    finish(args, archive, figs, metrics, done, failed, traces)


def finish(args, archive, figs, metrics, done, failed, traces):
    write_index(args.out, archive, figs, metrics, failed, traces)
    with open(os.path.join(args.out, "figures.json"), "w") as f:
        json.dump({"archive": os.path.basename(args.archive), "tasks_done": len(done),
                   "tasks_failed": len(failed), "tasks_total": archive["tasks_total"],
                   "figures": figs.items}, f, indent=1)
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(archive["summary"], f, indent=1)
    print(f"dustgrow campaign report: {len(figs.items)} figures of {len(done)} finished tasks "
          f"({len(failed)} failed, {archive['tasks_total']} in all)")


if __name__ == "__main__":
    main()
