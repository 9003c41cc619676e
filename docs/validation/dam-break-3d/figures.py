#!/usr/bin/env python3
"""Tables and figures of docs/validation/dam-break-3d/README.md (SPHERIC test 2).

    python3 docs/validation/dam-break-3d/figures.py [RUNS_DIR]

With RUNS_DIR (run directories pcN and pcN-nodelta written by `sph-energy spheric2
--per-column N [--delta 0]`), the columns this page needs are copied into data/ first (the
gauges thinned to 2 ms, the energies as written); without it, the page is drawn from data/
alone. The measurements are data/measurements.dat (the SPHERIC test 2 distribution). Needs
numpy and matplotlib.

The measured file's column labelled H1 reads the water at x = 1.488 m and the one labelled H3
at x = 0.496 m (the first rises at 0.218 s, the second at 0.920 s: the front cannot reach
0.496 m, 1.5 m from the column, in 0.22 s), so they are compared with the runs' gauges at those
positions: ours are named by position (H1 0.496, H2 0.992, H3 1.488, H4 2.638).
"""
import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
MEAS_COLS = ["t", "P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8", "H1", "H2", "H3", "H4"]
# our gauge (by position) -> the measured file's column
H_MAP = {"H1": "H3", "H2": "H2", "H3": "H1", "H4": "H4"}
KEEP_E = ["t", "E_K", "dE_P", "dE_C", "E_I", "dE_DB", "dE_visc_wall", "dE_wall", "dE_delta",
          "residual", "residual_internal"]
KEEP_DEC = ["dE_omega", "dE_FS_sub"]


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head, body = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    return {k: body[:, i] for i, k in enumerate(head)}


def write_csv(path, cols, names):
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in zip(*(cols[n] for n in names)):
            f.write(",".join("%.7g" % v for v in row) + "\n")


def measured():
    rows = [list(map(float, line.split())) for line in open(DATA / "measurements.dat")
            if line[:1].isdigit()]
    a = np.array(rows)
    return {k: a[:, i] for i, k in enumerate(MEAS_COLS)}


def copy_runs(src):
    DATA.mkdir(exist_ok=True)
    for run in sorted(src.iterdir()):
        if not (run / "gauges.csv").exists() or not run.name.startswith("pc"):
            continue
        g = read_csv(run / "gauges.csv")
        # thinned to one row per 2 ms (the gauges are read at every step end, ≈ 1 ms)
        keep = np.concatenate([[0], np.nonzero(np.diff(np.floor(g["t"] / 0.002)))[0] + 1])
        names = list(g.keys())
        write_csv(DATA / f"{run.name}-gauges.csv", {k: g[k][keep] for k in names}, names)
        e = read_csv(run / "energy.csv")
        write_csv(DATA / f"{run.name}-energy.csv", e, KEEP_E + [k for k in KEEP_DEC if k in e])
        if (run / "summary.json").exists():
            (DATA / f"{run.name}-summary.json").write_text((run / "summary.json").read_text())


def runs():
    return sorted({p.name.rsplit("-", 1)[0] for p in DATA.glob("pc*-gauges.csv")},
                  key=lambda n: (int(n[2:].split("-")[0]), n))


def rise(t, v, level):
    i = np.nonzero(v > level)[0]
    return t[i[0]] if len(i) else float("nan")


def running_mean(t, v, window):
    """The mean of v over the last `window` seconds, on a 0.1-ms grid (the gauges are read at
    uneven step ends)."""
    grid = np.arange(t[0], t[-1], 1e-4)
    vg = np.interp(grid, t, v)
    k = max(1, int(round(window / 1e-4)))
    c = np.concatenate([[0.0], np.cumsum(vg)])
    return grid[k - 1:], (c[k:] - c[:-k]) / k


def mean_gap(ts, vs, tm, vm, t_max):
    """Mean |sim − measured| over 0 … t_max, the measurement interpolated at the run's times."""
    sel = ts <= min(t_max, ts[-1])
    return np.mean(np.abs(vs[sel] - np.interp(ts[sel], tm, vm))), ts[sel][-1]


def main():
    if len(sys.argv) > 1:
        copy_runs(Path(sys.argv[1]))
    m = measured()
    names = runs()
    import json
    print("| run | particles over the column | fluid particles | wall particles | to | steps | wall time | largest residual (abs) | residual at the end |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in names:
        e = read_csv(DATA / f"{n}-energy.csv")
        sj = DATA / f"{n}-summary.json"
        per = n[2:].split("-")[0]
        if sj.exists():
            su = json.loads(sj.read_text())
            cells = f"{su['particles']} | {su['wall_particles']} | {e['t'][-1]:.2f} s | {su['steps']} | {su['wall_seconds']:.0f} s"
        else:
            cells = f"– | – | {e['t'][-1]:.2f} s (stopped) | – | –"
        print(f"| {n} | {per} | {cells} | {np.abs(e['residual']).max():.1e} | {e['residual'][-1]:.1e} |")
    print()
    print("| run | first rise of P1 (> 1 kPa) | P1 peak | P2 peak | H2: mean gap 0–2 s | H4: mean gap 0–2 s | H at 1.488: rise | data to |")
    print("|---|---|---|---|---|---|---|---|")
    h2m, h4m = np.mean(m["H2"][m["t"] <= 2]), np.mean(m["H4"][m["t"] <= 2])
    print(f"| measured | {rise(m['t'], m['P1'], 1000):.3f} s | {m['P1'].max()/1e3:.1f} kPa at "
          f"{m['t'][m['P1'].argmax()]:.3f} s | {m['P2'].max()/1e3:.1f} kPa | (mean H2 {h2m:.3f} m) "
          f"| (mean H4 {h4m:.3f} m) | {rise(m['t'], m['H1'], 0.02):.3f} s | 7.39 s |")
    for n in names:
        g = read_csv(DATA / f"{n}-gauges.csv")
        t = g["t"]
        gap2, until = mean_gap(t, g["H2"], m["t"], m["H2"], 2.0)
        gap4, _ = mean_gap(t, g["H4"], m["t"], m["H4"], 2.0)
        print(f"| {n} | {rise(t, g['P1'], 1000):.3f} s | {g['P1'].max()/1e3:.1f} kPa at "
              f"{t[g['P1'].argmax()]:.3f} s | {g['P2'].max()/1e3:.1f} kPa | {gap2:.3f} m "
              f"({100*gap2/h2m:.0f} % of its mean) | {gap4:.3f} m ({100*gap4/h4m:.0f} %) | "
              f"{rise(t, g['H3'], 0.02):.3f} s | {t[-1]:.2f} s |")
    print()
    print("| run | P1 10-ms peak | P1 mean 0.6–1.2 s | P2 10-ms peak | P2 mean 0.6–1.2 s |")
    print("|---|---|---|---|---|")
    for n, g in [("measured", m)] + [(n, read_csv(DATA / f"{n}-gauges.csv")) for n in names]:
        cells = []
        for p in ("P1", "P2"):
            tt, pp = running_mean(g["t"], g[p], 0.01)
            sel = (g["t"] >= 0.6) & (g["t"] <= 1.2)
            level = np.mean(g[p][sel]) if sel.any() and g["t"][-1] >= 1.2 else float("nan")
            cells += [f"{pp.max()/1e3:.1f} kPa at {tt[pp.argmax()]:.3f} s", f"{level/1e3:.2f} kPa"]
        print(f"| {n} | " + " | ".join(cells) + " |")
    print()
    long = [n for n in names
            if "nodelta" not in n and read_csv(DATA / f"{n}-energy.csv")["t"][-1] >= 1.5]
    common = min(read_csv(DATA / f"{n}-energy.csv")["t"][-1] for n in long)
    print(f"At the runs' common time t = {common:.2f} s (with δ-SPH), divided by the energy released:")
    print()
    print("| run | E_K | −ΔE_DB | −ΔE_wall | −ΔE_δ | ΔE_C | −ΔE_ω | −ΔE_FS^sub |")
    print("|---|---|---|---|---|---|---|---|")
    for n in long:
        e = read_csv(DATA / f"{n}-energy.csv")
        k = int(np.argmin(np.abs(e["t"] - common)))
        rel = -e["dE_P"][k]
        om = -e["dE_omega"][k] if "dE_omega" in e else float("nan")
        fs = -e["dE_FS_sub"][k] if "dE_FS_sub" in e else float("nan")
        print(f"| {n} | {e['E_K'][k]/rel:.3f} | {-e['dE_DB'][k]/rel:.4f} | {-e['dE_wall'][k]/rel:.3f} | "
              f"{-e['dE_delta'][k]/rel:.3f} | {e['dE_C'][k]/rel:.4f} | {om/rel:.5f} | {fs/rel:.4f} |")
    print()
    print("| run | t | E_K | released −ΔE_P | −ΔE_DB | −ΔE_wall | −ΔE_δ | ΔE_C | largest residual (abs) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in names:
        e = read_csv(DATA / f"{n}-energy.csv")
        k = -1
        rel = -e["dE_P"][k]
        print(f"| {n} | {e['t'][k]:.2f} s | {e['E_K'][k]:.2f} J ({e['E_K'][k]/rel:.3f}) | "
              f"{rel:.2f} J | {-e['dE_DB'][k]:.2f} J ({-e['dE_DB'][k]/rel:.3f}) | "
              f"{-e['dE_wall'][k]:.2f} J ({-e['dE_wall'][k]/rel:.3f}) | "
              f"{-e['dE_delta'][k]:.2f} J ({-e['dE_delta'][k]/rel:.3f}) | {e['dE_C'][k]:.2f} J | "
              f"{np.abs(e['residual']).max():.1e} |")

    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for a, (ours, title) in zip(ax.flat, [("H2", "H2, x = 0.992 m"), ("H4", "H4, x = 2.638 m"),
                                          ("H3", "x = 1.488 m (file's H1)"),
                                          ("H1", "x = 0.496 m (file's H3)")]):
        a.plot(m["t"], m[H_MAP[ours]], color="k", lw=1.2, label="experiment")
        for n in names:
            g = read_csv(DATA / f"{n}-gauges.csv")
            a.plot(g["t"], g[ours], lw=1, label=n)
        a.set_title(title)
        a.set_ylabel("water height (m)")
        a.set_xlim(0, 6)
        a.grid(alpha=0.3)
    ax[1, 0].set_xlabel("t (s)")
    ax[1, 1].set_xlabel("t (s)")
    ax[0, 0].legend(fontsize=8)
    fig.suptitle("SPHERIC test 2: water heights")
    fig.tight_layout()
    fig.savefig(HERE / "heights.png", dpi=110)

    fig, ax = plt.subplots(2, 2, figsize=(11, 7))
    for a, p in zip(ax.flat, ["P1", "P2", "P5", "P7"]):
        a.plot(m["t"], m[p] / 1e3, color="k", lw=1, label="experiment")
        for n in names:
            g = read_csv(DATA / f"{n}-gauges.csv")
            a.plot(g["t"], g[p] / 1e3, lw=0.8, label=n)
        a.set_title(p + (" (box front)" if p in ("P1", "P2") else " (box top)"))
        a.set_ylabel("p (kPa)")
        a.set_xlim(0, 2.5)
        a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=8)
    ax[1, 0].set_xlabel("t (s)")
    ax[1, 1].set_xlabel("t (s)")
    fig.suptitle("SPHERIC test 2: pressures on the box")
    fig.tight_layout()
    fig.savefig(HERE / "pressures.png", dpi=110)

    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    with_delta = [n for n in long if "ca" not in n]
    without = [n for n in names if "nodelta" in n]
    for ax, group, title in [(axes[0], with_delta, "with δ-SPH"),
                             (axes[1], without, "without δ-SPH")]:
        for n, ls in zip(group, ["-", "--", ":"]):
            e = read_csv(DATA / f"{n}-energy.csv")
            ax.plot(e["t"], -e["dE_P"], "k", ls=ls, lw=1, label=f"released −ΔE_P ({n})")
            ax.plot(e["t"], e["E_K"], "C0", ls=ls, label=f"E_K ({n})")
            ax.plot(e["t"], -e["dE_delta"], "C3", ls=ls, label=f"δ-SPH −ΔE_δ ({n})")
            ax.plot(e["t"], -e["dE_wall"], "C2", ls=ls, label=f"walls −ΔE_wall ({n})")
            ax.plot(e["t"], -e["dE_DB"], "C1", ls=ls, label=f"viscous −ΔE_DB ({n})")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("energy (J)")
        ax.set_title(f"Where the released potential energy goes, {title}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(HERE / "budget.png", dpi=110)


if __name__ == "__main__":
    main()
