#!/usr/bin/env python3
"""Figures and tables of docs/validation/breaking-wave/README.md (the paper's Figs 8-10).

    python3 docs/validation/breaking-wave/breaking_wave.py RUNS_DIR [OUT_DIR]

RUNS_DIR holds standing-wave runs named N{100,200,400,800}-Re2000-eps{0.4,0.1}, as written by

    sph-energy --threads 1 standing-wave --re 2000 --eps 0.4 --resolution 400 --t-end 2.5 \
        --snapshot-every 0.125 --checkpoint-every 10m --out N400-Re2000-eps0.4

A run missing from RUNS_DIR is taken from the energy series kept in the repository
(docs/validation/breaking-wave/data/, written by --keep), without its snapshots; one in neither is
left out. Figures go to OUT_DIR (default docs/validation/breaking-wave/): Figs 9 and 10 whole, and
Fig. 8 one file per resolution whose run has its snapshots in RUNS_DIR. The tables go to standard
output (markdown). Needs numpy and matplotlib.

    python3 docs/validation/breaking-wave/breaking_wave.py --keep RUNS_DIR

copies each run's energy series (the columns these figures and tables use) and summary.json into
docs/validation/breaking-wave/data/, so that Figs 9 and 10 can be redrawn without the runs.

    python3 docs/validation/breaking-wave/breaking_wave.py --excess RUN_DIR [OUT_DIR]

draws only the map of where the scheme dissipates beyond its resolved field (excess.png) from
one run's snapshots (their fields p_db and p_db_q).

    python3 docs/validation/breaking-wave/breaking_wave.py --c0 RUNS_DIR [--keep]

prints the table of the speed-of-sound study (runs N{200,400}-Re2000-eps0.4-c0_{10,15,20} in
RUNS_DIR, each `--resolution N --c0 C --t-end 2.5`; a run missing there is taken from its kept
series), draws c0_study.png, and with --keep copies the runs' series into the kept data.
"""
import base64
import csv
import json
import re
import struct
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
RESOLUTIONS = [100, 200, 400, 800]
# the breaking event: overturning at 1.25 T_lin, plunging jet, cavity, collapse by 1.875
EVENT = (1.25, 2.0)
# the cavities close and collapse
COLLAPSE = (1.60, 1.80)
FIG8_INSTANTS = [1.25, 1.375, 1.5, 1.625, 1.75, 1.875]
DATA = HERE / "data"
# the energy columns the figures and tables read (docs/theory.md §7 names them)
KEPT = ["t", "E_K", "E_P", "residual", "dE_DB", "dE_DB_q", "dE_omega", "dE_omega_q", "dE_B_q",
        "dE_FS_mls", "dE_FS_sub", "dE_FS_q", "dE_FS_sub_q"]


def load(d, energy="energy.csv", summary="summary.json"):
    rows = list(csv.DictReader(open(d / energy)))
    cols = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    summary = json.loads((d / summary).read_text()) if (d / summary).exists() else None
    t_lin = 2.0 * np.pi / np.sqrt(2.0 * np.pi * np.tanh(2.0 * np.pi))
    e0 = cols["E_K"][0] + cols["E_P"][0]
    return {"c": cols, "s": summary, "tl": t_lin, "e0": e0, "dir": d}


def read_vtu(path):
    s = open(path).read()
    out = {}
    for m in re.finditer(r'<DataArray type="(\w+)" Name="(\w+)"(?: NumberOfComponents="(\d+)")? '
                         r'format="binary">\s*([^<]*)</DataArray>', s):
        t, name, nc, data = m.groups()
        raw = base64.b64decode(data.strip())
        n = struct.unpack("<Q", raw[:8])[0]
        dt = {"Float64": "<f8", "Int64": "<i8", "UInt64": "<u8", "UInt8": "u1"}[t]
        a = np.frombuffer(raw[8:8 + n], dtype=dt)
        nc = int(nc or 1)
        out[name] = a.reshape(-1, nc) if nc > 1 else a
    m = re.search(r'<Points>\s*<DataArray type="(\w+)"[^>]*format="binary">\s*([^<]*)</DataArray>', s)
    raw = base64.b64decode(m.group(2).strip())
    n = struct.unpack("<Q", raw[:8])[0]
    out["pos"] = np.frombuffer(raw[8:8 + n], dtype="<f8").reshape(-1, 3)
    return out


def load_kept(name):
    """A run from the kept energy series: no snapshots (its "dir" is None)."""
    r = load(DATA, f"{name}.csv", f"{name}.summary.json")
    r["dir"] = None
    return r


def write_kept(d, name, columns):
    """The run `d`'s energy series (`columns`, 9 digits) and summary.json into the kept data."""
    DATA.mkdir(parents=True, exist_ok=True)
    rows = list(csv.DictReader(open(d / "energy.csv")))
    with open(DATA / f"{name}.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow([f"{float(r[k]):.9g}" for k in columns])
    (DATA / f"{name}.summary.json").write_text((d / "summary.json").read_text())
    print(f"kept {name}: {len(rows)} rows")


def keep(runs_dir):
    DATA.mkdir(parents=True, exist_ok=True)
    for eps in ["0.4", "0.1"]:
        for n in RESOLUTIONS:
            name = f"N{n}-Re2000-eps{eps}"
            d = runs_dir / name
            if not (d / "summary.json").exists():
                continue
            write_kept(d, name, KEPT)


def snapshot_at(run, t_over):
    if run["dir"] is None:
        return None
    pvd = (run["dir"] / "snapshots.pvd").read_text()
    ents = [(float(t), f) for t, f in re.findall(r'timestep="([^"]+)"[^>]*part="0"[^>]*file="([^"]+)"', pvd)]
    t, f = min(ents, key=lambda e: abs(e[0] / run["tl"] - t_over))
    return (run["dir"] / f) if abs(t / run["tl"] - t_over) < 0.02 else None


def at(run, t_over, col):
    c = run["c"]
    return np.interp(t_over * run["tl"], c["t"], c[col]) / run["e0"]


EXCESS_INSTANTS = [1.375, 1.5, 1.625, 1.75]


def excess_figure(run_dir, out):
    """Per particle, the scheme's dissipation -p_db/V (its share of P_D+B, wall term included),
    the continuum dissipation of the resolved field -p_db_q/V = 2μ D:D + λ (div u)² (second-order
    gradients, docs/theory.md §7.4) and their difference, at the instants of the breaking event;
    and, at every snapshot, the difference summed over the surface layer (the particles whose
    kernel support the surface cuts, λ < 0.99), the bottom layer and the interior."""
    r = load(run_dir)
    m = re.search(r"-N(\d+)$", r["s"]["name"] if r["s"] else run_dir.name)
    n = int(m.group(1)) if m else None
    # the tables are in E_M0 per T_lin: a run without a mechanical energy to start from (a still
    # tank, a dam break from rest in another datum) has no such unit
    if not (np.isfinite(r["e0"]) and r["e0"] > 0 and n):
        sys.exit(f"{run_dir}: --excess needs a standing-wave run of the paper (E_M0 > 0 and a "
                 f"name ending -N<H/dx>); this one has E_M0 = {r['e0']} and name "
                 f"{r['s']['name'] if r['s'] else run_dir.name!r}")
    # power in E_M0 per T_lin (per unit area in the maps)
    unit = r["e0"] / r["tl"]
    # the regions: the surface layer (kernel support cut, λ < 0.99), the bottom layer (within one
    # support 2h = 5.6 Δx of the lowest particle, outside the surface layer), the interior
    support = 5.6 / n if n else None
    print("| t/T_lin | −P_D+B | −P_D+B^Q | excess | surface layer (λ < 0.99) | its share of the particles "
          "| bottom layer | interior |")
    print("|---|---|---|---|---|---|---|---|")
    pvd = (r["dir"] / "snapshots.pvd").read_text()
    series = []
    # the snapshots at the figure's instants, kept from this pass for the maps below
    snaps = [(tk, snapshot_at(r, tk)) for tk in EXCESS_INSTANTS]
    snaps = [(tk, p) for tk, p in snaps if p is not None]
    wanted = {p for _, p in snaps}
    kept = {}
    for t, f in re.findall(r'timestep="([^"]+)"[^>]*part="0"[^>]*file="([^"]+)"', pvd):
        d = read_vtu(r["dir"] / f)
        if r["dir"] / f in wanted:
            kept[r["dir"] / f] = d
        ex = (d["p_db_q"] - d["p_db"]) / unit
        z = d["pos"][:, 1]
        surf = d["lambda"] < 0.99
        bottom = ~surf & (z < z.min() + support) if support else np.zeros_like(surf)
        inner = ~surf & ~bottom
        row = [float(t) / r["tl"], -d["p_db"].sum() / unit, -d["p_db_q"].sum() / unit, ex.sum(),
               ex[surf].sum(), ex[bottom].sum(), ex[inner].sum()]
        series.append(row)
        print(f"| {row[0]:.3f} | {row[1]:.4g} | {row[2]:.4g} | {row[3]:+.4g} | {row[4]:+.4g} "
              f"| {100 * surf.mean():.1f} % | {row[5]:+.4g} | {row[6]:+.4g} |")
    a = np.array(series)
    if len(a) > 1:
        # trapezoids over the snapshots: the excess dissipated in each region, in E_M0
        e = [np.sum(0.5 * (a[1:, k] + a[:-1, k]) * np.diff(a[:, 0])) for k in (3, 4, 5, 6)]
        print(f"\nExcess over the run (trapezoids over the snapshots), in E_M0: {e[0]:+.4f}; surface layer "
              f"{e[1]:+.4f}, bottom layer {e[2]:+.4f}, interior {e[3]:+.4f}")
    if not snaps:
        print(f"\n{run_dir}: no snapshot at t/T_lin in {EXCESS_INSTANTS}: the table only")
        return
    fig, axs = plt.subplots(3, len(snaps), figsize=(3.2 * len(snaps), 8.0), squeeze=False)
    labels = ["scheme: −p_db / V", "resolved field: 2μ D:D + λ (div u)²", "excess: scheme − resolved"]
    for j, (tk, p) in enumerate(snaps):
        d = kept[p]
        vol = d["mass"] / d["density"]
        size = (320.0 / np.sqrt(len(vol))) ** 2
        scheme = -d["p_db"] / vol / unit
        resolved = -d["p_db_q"] / vol / unit
        x = (d["pos"][:, 0] + 0.5) % 1.0
        z = d["pos"][:, 1]
        tot_s = -d["p_db"].sum() / unit
        tot_r = -d["p_db_q"].sum() / unit
        log = matplotlib.colors.LogNorm(1e-2, 1e2)
        panels = [
            (scheme, f"{tot_s:.3f}", "magma_r", log),
            (resolved, f"{tot_r:.3f}", "magma_r", log),
            (scheme - resolved, f"{tot_s - tot_r:+.3f}", "RdBu_r",
             matplotlib.colors.SymLogNorm(1e-1, vmin=-1e2, vmax=1e2)),
        ]
        for i, (v, total, cmap, norm) in enumerate(panels):
            ax = axs[i][j]
            order = np.argsort(np.abs(v))  # the strongest on top
            im = ax.scatter(x[order], z[order], c=v[order], s=size, cmap=cmap, norm=norm,
                            linewidths=0, rasterized=True)
            ax.set_aspect("equal")
            ax.set_xlim(0.15, 0.85)
            ax.set_ylim(-0.2, 0.45)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.text(0.03, 0.04, f"total {total} E_M0/T_lin", transform=ax.transAxes, fontsize=7.5)
            if i == 0:
                ax.set_title(f"t = {tk} T_lin", fontsize=9)
            if j == 0:
                ax.set_ylabel(labels[i], fontsize=8)
            if j == len(snaps) - 1:
                fig.colorbar(im, ax=axs[i].tolist(), shrink=0.9, pad=0.01, label="E_M0 / (T_lin H²)")
    name = r["s"]["name"] if r["s"] else run_dir.name
    fig.suptitle(f"Dissipation per unit area, {name} (second-order gradients)", fontsize=10)
    fig.savefig(out / "excess.png", dpi=110, bbox_inches="tight")
    print(f"\nwrote {out / 'excess.png'}")


C0S = [10, 15, 20]
# the c0 study also keeps the compressibility columns
KEPT_C0 = KEPT + ["max_mach", "max_density_deviation"]


def c0_study(runs_dir, keep_runs):
    """The breaking event at H/Δx 200 and 400 with the speed of sound c0 = 10, 15, 20 √(gH): how
    much of the collapse's loss is the liquid's compressibility. A c0 10 run missing from RUNS_DIR
    and from the kept c0 series is the kept standard run (c0 10 is the default)."""
    runs = {}
    for n in [200, 400]:
        for c0 in C0S:
            name = f"N{n}-Re2000-eps0.4-c0_{c0}"
            d = runs_dir / name
            if (d / "summary.json").exists():
                if keep_runs:
                    write_kept(d, name, KEPT_C0)
                runs[(n, c0)] = load(d)
            elif (DATA / f"{name}.csv").exists():
                runs[(n, c0)] = load_kept(name)
            elif c0 == 10 and (DATA / f"N{n}-Re2000-eps0.4.csv").exists():
                runs[(n, c0)] = load_kept(f"N{n}-Re2000-eps0.4")
    print(f"The breaking wave by speed of sound; the cavity collapse, t/T_lin ∈ "
          f"[{COLLAPSE[0]}, {COLLAPSE[1]}], and the event, [{EVENT[0]}, {EVENT[1]}], in E_M0 "
          "(max Mach and density deviation over every step):\n")
    print("| H/Δx | c0 [√(gH)] | steps | wall s (threads) | max Mach | max density deviation | collapse ΔE_D+B | ΔE_D+B^Q "
          "| ΔE_ω^Q | ΔE_FS^Q | excess | event ΔE_D+B | 2.5 T_lin ΔE_D+B | max residual |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (n, c0), r in sorted(runs.items()):
        s = r["s"]
        v = [at(r, COLLAPSE[1], k) - at(r, COLLAPSE[0], k) for k in ["dE_DB", "dE_DB_q", "dE_omega_q", "dE_FS_q"]]
        ev = at(r, EVENT[1], "dE_DB") - at(r, EVENT[0], "dE_DB")
        print(f"| {n} | {c0} | {s['steps']} | {s['wall_seconds']:.0f} ({s['threads']}) | {s['max_mach']:.3f} | "
              f"{100 * s['max_density_deviation']:.1f} % | " + " | ".join(f"{x:+.4f}" for x in v)
              + f" | {v[0] - v[1]:+.4f} | {ev:+.4f} | {at(r, 2.5, 'dE_DB'):+.4f} | {s['max_abs_residual']:.1e} |")
    fig, axs = plt.subplots(1, 3, figsize=(15, 4.4))
    for (n, c0), r in sorted(runs.items()):
        c, tl, e0 = r["c"], r["tl"], r["e0"]
        color, style = f"C{C0S.index(c0)}", "-" if n == 400 else ":"
        label = f"H/Δx {n}, c0 = {c0} √(gH)"
        axs[0].plot(c["t"] / tl, c["E_K"] / e0, style, color=color, label=label)
        axs[1].plot(c["t"] / tl, (c["dE_DB"] - c["dE_DB_q"]) / e0, style, color=color, label=label)
        if "max_mach" in c:
            axs[2].plot(c["t"] / tl, c["max_mach"], style, color=color, label=label)
    axs[0].set(xlabel="t / T_lin", ylabel="E_K / E_M0", title="Kinetic energy, Re 2000, ε 0.4")
    axs[1].set(xlabel="t / T_lin", ylabel="(ΔE_D+B − ΔE_D+B^Q) / E_M0",
               title="The scheme's loss beyond its resolved field")
    axs[2].set(xlabel="t / T_lin", ylabel="max |u| / c0", title="Largest Mach number (output rows)")
    for ax in axs:
        ax.axvspan(*COLLAPSE, color="0.9")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(HERE / "c0_study.png", dpi=110)


def main():
    if sys.argv[1:2] == ["--excess"]:
        out = Path(sys.argv[3]) if len(sys.argv) > 3 else HERE
        out.mkdir(parents=True, exist_ok=True)
        return excess_figure(Path(sys.argv[2]), out)
    if sys.argv[1:2] == ["--keep"]:
        return keep(Path(sys.argv[2]))
    if sys.argv[1:2] == ["--c0"]:
        return c0_study(Path(sys.argv[2]), "--keep" in sys.argv[3:])
    runs_dir = Path(sys.argv[1])
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else HERE
    out.mkdir(parents=True, exist_ok=True)
    runs = {}
    for eps in ["0.4", "0.1"]:
        for n in RESOLUTIONS:
            d = runs_dir / f"N{n}-Re2000-eps{eps}"
            if (d / "energy.csv").exists():
                runs[(eps, n)] = load(d)
            elif (DATA / f"N{n}-Re2000-eps{eps}.csv").exists():
                runs[(eps, n)] = load_kept(f"N{n}-Re2000-eps{eps}")

    # Fig 9: E_K(t) and ΔE_ω(t), both forms
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.6))
    for (eps, n), r in runs.items():
        c, tl, e0 = r["c"], r["tl"], r["e0"]
        color = f"C{RESOLUTIONS.index(n)}"
        style = "-" if eps == "0.4" else ":"
        a.plot(c["t"] / tl, c["E_K"] / e0, style, color=color, label=f"ε {eps}, H/Δx {n}")
        b.plot(c["t"] / tl, c["dE_omega_q"] / e0, style, color=color, label=f"ε {eps}, H/Δx {n}, Q")
        if eps == "0.4":
            b.plot(c["t"] / tl, c["dE_omega"] / e0, "--", color=color, lw=0.8,
                   label=f"ε 0.4, H/Δx {n}, paper's MLS")
    a.set(xlabel="t / T_lin", ylabel="E_K / E_M0", title="Kinetic energy, Re 2000 (paper Fig. 9 left)")
    b.set(xlabel="t / T_lin", ylabel="ΔE_ω / E_M0", title="Enstrophy dissipation (paper Fig. 9 right)")
    for ax in (a, b):
        ax.axvspan(*EVENT, color="0.9")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fig9_kinetic_enstrophy.png", dpi=110)

    # Fig 10: ΔE_FS four ways, ε 0.4
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    for (eps, n), r in runs.items():
        if eps != "0.4":
            continue
        c, tl, e0 = r["c"], r["tl"], r["e0"]
        color = f"C{RESOLUTIONS.index(n)}"
        ax.plot(c["t"] / tl, c["dE_FS_mls"] / e0, "--", color=color, lw=0.8, label=f"{n}: MLS (IV.36)")
        ax.plot(c["t"] / tl, c["dE_FS_sub"] / e0, ":", color=color, lw=0.8, label=f"{n}: subtraction (IV.37)")
        ax.plot(c["t"] / tl, c["dE_FS_q"] / e0, "-", color=color, label=f"{n}: on the surface (Q)")
        ax.plot(c["t"] / tl, c["dE_FS_sub_q"] / e0, "-.", color=color, label=f"{n}: subtraction (Q)")
    ax.axvspan(*EVENT, color="0.9")
    ax.set(xlabel="t / T_lin", ylabel="ΔE_FS / E_M0",
           title="Free-surface dissipation, Re 2000, ε 0.4 (paper Fig. 10)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "fig10_free_surface.png", dpi=110)

    # Fig 8: vorticity at the instants of the breaking event, one file per resolution
    for n in RESOLUTIONS:
        r = runs.get(("0.4", n))
        if r is None or all(snapshot_at(r, tk) is None for tk in FIG8_INSTANTS):
            continue
        fig, axs = plt.subplots(1, len(FIG8_INSTANTS), figsize=(3.1 * len(FIG8_INSTANTS), 3.0), squeeze=False)
        for j, tk in enumerate(FIG8_INSTANTS):
            ax = axs[0][j]
            ax.set_xticks([])
            ax.set_yticks([])
            p = snapshot_at(r, tk)
            if p is None:
                continue
            d = read_vtu(p)
            x = (d["pos"][:, 0] + 0.5) % 1.0  # the crest (x = 0, the periodic seam) in the middle
            ax.scatter(x, d["pos"][:, 1], c=d["vorticity"], s=(300.0 / n) ** 2, cmap="RdBu_r",
                       vmin=-8, vmax=8, linewidths=0, rasterized=True)
            ax.set_aspect("equal")
            ax.set_xlim(0.15, 0.85)
            ax.set_ylim(-0.25, 0.45)
            ax.set_title(f"t = {tk} T_lin", fontsize=8)
        fig.suptitle(f"Vorticity, Re 2000, ε 0.4, H/Δx {n} (paper Fig. 8; colour ±8 √(g/H))", fontsize=10)
        fig.tight_layout()
        fig.savefig(out / f"fig8_vorticity_N{n}.png", dpi=110)
        plt.close(fig)

    # the loss in the breaking event and where it goes
    print(f"Loss over the breaking event, t/T_lin ∈ [{EVENT[0]}, {EVENT[1]}], in units of E_M0 "
          "(negative: dissipated):\n")
    print("| ε | H/Δx | ΔE_D+B | ΔE_ω (MLS) | ΔE_ω^Q | ΔE_FS^MLS | ΔE_FS^sub | ΔE_FS^Q | ΔE_FS^sub,Q | E_K at start |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    loss = {}
    for (eps, n), r in sorted(runs.items(), key=lambda k: (k[0][0], k[0][1]), reverse=True):
        if r["c"]["t"][-1] / r["tl"] < EVENT[1] - 1e-6:
            continue
        cols = ["dE_DB", "dE_omega", "dE_omega_q", "dE_FS_mls", "dE_FS_sub", "dE_FS_q", "dE_FS_sub_q"]
        v = [at(r, EVENT[1], k) - at(r, EVENT[0], k) for k in cols]
        loss[(eps, n)] = v
        print(f"| {eps} | {n} | " + " | ".join(f"{x:+.4f}" for x in v) + f" | {at(r, EVENT[0], 'E_K'):.4f} |")
    print("\nExcess of ε 0.4 over ε 0.1 in the same window (the breaking event's own loss):\n")
    print("| H/Δx | ΔE_D+B | ΔE_ω (MLS) | ΔE_ω^Q | ΔE_FS^sub,Q |")
    print("|---|---|---|---|---|")
    for n in RESOLUTIONS:
        if ("0.4", n) in loss and ("0.1", n) in loss:
            a4, a1 = loss[("0.4", n)], loss[("0.1", n)]
            print(f"| {n} | {a4[0] - a1[0]:+.4f} | {a4[1] - a1[1]:+.4f} | {a4[2] - a1[2]:+.4f} | {a4[6] - a1[6]:+.4f} |")

    print("\nThe scheme's dissipation against the continuum dissipation of its own field "
          "(docs/theory.md §7.4), in the event window and over the whole run, in E_M0:\n")
    print("| ε | H/Δx | event ΔE_D+B | event ΔE_D+B^Q | event excess | 2.5 T_lin ΔE_D+B | ΔE_D+B^Q | excess "
          "| ΔE_FS^Q | volume form | surface vs volume |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (eps, n), r in sorted(runs.items(), key=lambda k: (k[0][0], k[0][1]), reverse=True):
        if "dE_DB_q" not in r["c"] or r["c"]["t"][-1] / r["tl"] < 2.5 - 1e-6:
            continue
        ev = [at(r, EVENT[1], k) - at(r, EVENT[0], k) for k in ["dE_DB", "dE_DB_q"]]
        end = {k: at(r, 2.5, k) for k in ["dE_DB", "dE_DB_q", "dE_omega_q", "dE_B_q", "dE_FS_q"]}
        volume = end["dE_DB_q"] - end["dE_omega_q"] - end["dE_B_q"]
        print(f"| {eps} | {n} | {ev[0]:+.4f} | {ev[1]:+.4f} | {100 * (ev[1] - ev[0]) / abs(ev[1]):+.1f} % "
              f"| {end['dE_DB']:+.4f} | {end['dE_DB_q']:+.4f} "
              f"| {100 * (end['dE_DB_q'] - end['dE_DB']) / abs(end['dE_DB_q']):+.1f} % "
              f"| {end['dE_FS_q']:+.4f} | {volume:+.4f} | {100 * (end['dE_FS_q'] - volume) / abs(volume):+.1f} % |")

    print(f"\nThe cavity collapse, t/T_lin ∈ [{COLLAPSE[0]}, {COLLAPSE[1]}], ε 0.4, in E_M0:\n")
    print("| H/Δx | ΔE_D+B | ΔE_D+B^Q | ΔE_ω (MLS) | ΔE_ω^Q | ΔE_FS^Q | ΔE_FS^sub,Q |")
    print("|---|---|---|---|---|---|---|")
    for n in RESOLUTIONS:
        r = runs.get(("0.4", n))
        if r is None or "dE_DB_q" not in r["c"] or r["c"]["t"][-1] / r["tl"] < COLLAPSE[1]:
            continue
        cols = ["dE_DB", "dE_DB_q", "dE_omega", "dE_omega_q", "dE_FS_q", "dE_FS_sub_q"]
        v = [at(r, COLLAPSE[1], k) - at(r, COLLAPSE[0], k) for k in cols]
        print(f"| {n} | " + " | ".join(f"{x:+.4f}" for x in v) + " |")

    print("\nAt t = 2.5 T_lin:\n")
    print("| ε | H/Δx | particles | steps | pair interactions | wall s (threads) | max residual | ΔE_ω/ΔE_D+B (paper, Q) | FS mismatch (paper, Q) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (eps, n), r in sorted(runs.items(), key=lambda k: (k[0][0], k[0][1]), reverse=True):
        s = r["s"]
        if s is None:
            print(f"| {eps} | {n} | (not finished) | | | | | | |")
            continue
        x = s["decomposition"]
        print(f"| {eps} | {n} | {s['particles']} | {s['steps']} | {s['pair_interactions']:.3e} | "
              f"{s['wall_seconds']:.0f} ({s['threads']}) | {s['max_abs_residual']:.1e} | "
              f"{x['enstrophy_share']:.3f}, {x['enstrophy_share_q']:.3f} | "
              f"{100 * x['fs_mismatch']:.1f} %, {100 * x['fs_mismatch_q']:.1f} % |")


if __name__ == "__main__":
    main()
