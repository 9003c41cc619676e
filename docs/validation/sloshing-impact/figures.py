#!/usr/bin/env python3
"""Tables and figures of docs/validation/sloshing-impact/README.md (SPHERIC benchmark 10).

    python3 docs/validation/sloshing-impact/figures.py [RUNS_DIR]

With RUNS_DIR (run directories water-DXmm and water-DXmm-cC0, written by `sph-energy run` from
cases/spheric10_water.toml with `particles.dx` and `fluid.c0` changed), the columns this page
needs are copied into data/ first; without it, the page is drawn from data/ alone. Needs numpy
and matplotlib.

An impact at Sensor 1 is a cluster of gauge readings above P_MIN, apart from the next by more
than half a roll period; its peak is the largest reading (the gauge is read at every step), its
1-ms and 5-ms peaks the largest running means over 1 and 5 ms (the series interpolated on a
0.02-ms grid). The energy an impact takes is what the liquid dissipates (its viscous term,
δ-SPH, the walls' pressure work; docs/theory.md §10.2) over ±T/8 around the peak.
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
T = 1.6295  # the roll's period (s)
P_MIN = 1000.0  # Pa: a reading above it is part of an impact
MEASURED = (3710.0, 732.0)  # first peak at Sensor 1, water, mean and standard deviation (Pa)
KEEP_E = ["t", "E_K", "tank_theta", "W_tank", "dE_DB", "dE_wall", "dE_delta", "residual"]
KEEP_P = ["t", "S1_p", "S1_right_p"]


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


def copy_runs(src):
    DATA.mkdir(exist_ok=True)
    for run in sorted(src.iterdir()):
        if not (run / "energy.csv").exists() or not run.name.startswith("water-"):
            continue
        write_csv(DATA / f"{run.name}-energy.csv", read_csv(run / "energy.csv"), KEEP_E)
        write_csv(DATA / f"{run.name}-probes.csv", read_csv(run / "probes.csv"), KEEP_P)


def runs():
    names = sorted({p.name.rsplit("-", 1)[0] for p in DATA.glob("water-*-probes.csv")})
    return {n: (read_csv(DATA / f"{n}-energy.csv"), read_csv(DATA / f"{n}-probes.csv"))
            for n in names}


def impacts(t, p):
    """The impacts in the series p(t): (peak time, peak, 1-ms peak, 5-ms peak) each."""
    above = np.flatnonzero(p > P_MIN)
    if above.size == 0:
        return []
    groups, start = [], 0
    for k in range(1, above.size + 1):
        if k == above.size or t[above[k]] - t[above[k - 1]] > T / 2:
            groups.append(above[start:k])
            start = k
    grid = np.arange(t[0], t[-1], 2e-5)
    pg = np.interp(grid, t, p)
    def running_mean(span):
        width = int(round(span / 2e-5))
        return np.convolve(pg, np.ones(width) / width, mode="same")

    mean_1ms, mean_5ms = running_mean(1e-3), running_mean(5e-3)
    out = []
    for g in groups:
        k = g[np.argmax(p[g])]
        tp = t[k]
        near = (grid > tp - 0.05) & (grid < tp + 0.05)
        out.append((tp, p[k], mean_1ms[near].max(), mean_5ms[near].max()))
    return out


def lost(e):
    """What the liquid has dissipated since t = 0: −(ΔE_D+B + ΔE_wall + ΔE_δ), and its parts."""
    return -(e["dE_DB"] + e["dE_wall"] + e["dE_delta"])


def at(e, key, t):
    return float(np.interp(t, e["t"], e[key]))


def dx_of(name):
    return float(name.split("-")[1][:-2])


def main():
    if len(sys.argv) > 1:
        copy_runs(Path(sys.argv[1]))
    rs = runs()
    order = sorted(rs, key=lambda n: (("-c" in n), -dx_of(n)))
    print("| run | Δx (mm) | rows | impact | t (s) | peak (kPa) | 1-ms peak (kPa) | 5-ms peak (kPa) "
          "| lost ±T/8 (J/m) | of it viscous | δ-SPH | walls | E_K before (J/m) | lost / E_K before |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    table = {}
    for n in order:
        e, pr = rs[n]
        imp = impacts(pr["t"], pr["S1_p"])[:4]
        table[n] = imp
        d = lost(e)
        for i, (tp, pk, pk1, pk5) in enumerate(imp):
            a, b = tp - T / 8, tp + T / 8
            part = [-(at(e, k, b) - at(e, k, a)) for k in ("dE_DB", "dE_delta", "dE_wall")]
            took = float(np.interp(b, e["t"], d) - np.interp(a, e["t"], d))
            print(f"| {n} | {dx_of(n):g} | {round(93 / dx_of(n))} | {i + 1} | {tp:.3f} | "
                  f"{pk / 1e3:.2f} | {pk1 / 1e3:.2f} | {pk5 / 1e3:.2f} | {took:.2f} | "
                  f"{part[0]:.2f} | {part[1]:.2f} | {part[2]:.2f} | {at(e, 'E_K', a):.2f} | "
                  f"{took / at(e, 'E_K', a):.2f} |")
    print(f"\nmeasured (Sensor 1, first peak, 100 runs): {MEASURED[0] / 1e3:.2f} ± "
          f"{MEASURED[1] / 1e3:.2f} kPa")
    t_c = min(rs[n][0]["t"][-1] for n in order)
    print(f"\n| run | max \\|residual\\| (J/m) | W_tank to {t_c:g} s (J/m) | lost to {t_c:g} s (J/m) "
          "| of it δ-SPH |")
    print("|---|---|---|---|---|")
    for n in order:
        e, _ = rs[n]
        print(f"| {n} | {np.abs(e['residual']).max():.2e} | {at(e, 'W_tank', t_c):.2f} | "
              f"{float(np.interp(t_c, e['t'], lost(e))):.2f} | {-at(e, 'dE_delta', t_c):.2f} |")

    fig, axes = plt.subplots(2, 4, figsize=(14, 6.5), sharey="row")
    finest = min((n for n in order if "-c" not in n), key=dx_of)
    ref = table[finest]
    fp = rs[finest][1]
    grid = np.arange(fp["t"][0], fp["t"][-1], 2e-5)
    mean5 = np.convolve(np.interp(grid, fp["t"], fp["S1_p"]), np.ones(250) / 250, mode="same")
    for n in order:
        e, pr = rs[n]
        style = dict(lw=0.8, ls="--" if "-c" in n else "-")
        for i in range(min(4, len(table[n]))):
            tp = ref[i][0] if i < len(ref) else table[n][i][0]
            win = (pr["t"] > tp - 0.08) & (pr["t"] < tp + 0.12)
            axes[0, i].plot(1e3 * (pr["t"][win] - tp), pr["S1_p"][win] / 1e3, label=n, **style)
            axes[0, i].set_title(f"impact {i + 1} (t ≈ {tp:.2f} s)")
            axes[0, i].set_xlabel("t − t_peak of the finest run (ms)")
    for i in range(min(4, len(ref))):
        win = (grid > ref[i][0] - 0.08) & (grid < ref[i][0] + 0.12)
        axes[0, i].plot(1e3 * (grid[win] - ref[i][0]), mean5[win] / 1e3, color="k", lw=1.6,
                        label=f"{finest}, 5-ms mean")
    for i in range(4):
        axes[0, i].axhspan((MEASURED[0] - MEASURED[1]) / 1e3, (MEASURED[0] + MEASURED[1]) / 1e3,
                           color="0.85", zorder=0)
    axes[0, 0].set_ylabel("Sensor 1 pressure (kPa)")
    axes[0, 0].legend(fontsize=7)
    gs = axes[1, 0].get_gridspec()
    for ax in axes[1]:
        ax.remove()
    big = fig.add_subplot(gs[1, :])
    for n in order:
        e, _ = rs[n]
        big.plot(e["t"], lost(e), lw=1, ls="--" if "-c" in n else "-", label=f"{n}: dissipated")
        big.plot(e["t"], e["W_tank"], lw=0.6, ls=":", label=f"{n}: work of the tank")
    for i, (tp, *_rest) in enumerate(ref):
        big.axvline(tp, color="0.6", lw=0.5)
    big.set_xlabel("t (s)")
    big.set_ylabel("J per metre of span")
    big.legend(fontsize=7, ncol=2)
    fig.suptitle("SPHERIC 10, lateral impact (water, 93 mm, 4° at 0.85 T1): Sensor 1 "
                 "(grey band: measured first peak, mean ± SD) and where the energy goes")
    fig.tight_layout()
    fig.savefig(HERE / "impact.png", dpi=110)


if __name__ == "__main__":
    main()
