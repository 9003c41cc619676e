#!/usr/bin/env python3
"""Tables and figures of docs/validation/free-surface-term/README.md.

    python3 docs/validation/free-surface-term/free_surface_term.py SPH_ENERGY WORK_DIR [RUNS_DIR]

SPH_ENERGY is the built binary (target/release/sph-energy). WORK_DIR receives the t = 0
evaluations: the standing wave, Re 125, ε 0.1, IC-N, at H/Δx 50, 100, 200, 400, each run for a
single step (`--t-end 0.001`), plus the exact reference from `sph-energy analytic`. RUNS_DIR
(optional) holds finished standing-wave runs named Re125-eps{0.1,0.4}-N{50,100,200,400}. Their
summaries give the mismatch at t_f. Missing runs are left out. Tables go to standard output
(markdown), the figure to docs/validation/free-surface-term/. Needs numpy and matplotlib.
"""
import csv
import json
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
RESOLUTIONS = [50, 100, 200, 400]


def first_row(path):
    with open(path) as f:
        return {k: float(v) for k, v in next(csv.DictReader(f)).items()}


def exact_powers(exe, work):
    """P_FS and P_ω at t = 0 over E_M0 from the linear reference (one-sided 3-point rule)."""
    ref = work / "reference.csv"
    subprocess.run(
        [exe, "analytic", "--re", "125", "--samples-per-period", "20000", "--t-end", "0.01",
         "--out", str(ref)],
        check=True, capture_output=True)
    r = np.loadtxt(ref, delimiter=",", skiprows=1)
    dt = r[1, 0] - r[0, 0]

    def d0(c):
        return (-3 * r[0, c] + 4 * r[1, c] - r[2, c]) / (2 * dt)

    return d0(5), d0(4)


def t0_errors(exe, work):
    p_fs, p_om = exact_powers(exe, work)
    out = {}
    for n in RESOLUTIONS:
        d = work / f"t0-N{n}"
        if not (d / "energy.csv").exists():
            subprocess.run(
                [exe, "--threads", "1", "standing-wave", "--re", "125", "--eps", "0.1",
                 "--resolution", str(n), "--t-end", "0.001", "--no-snapshots", "--out", str(d)],
                check=True, capture_output=True)
        row = first_row(d / "energy.csv")
        e0 = row["E_K"]

        def rel(x, exact):
            return x / e0 / exact - 1.0

        out[n] = {
            "FS_mls": rel(row["P_FS_mls"], p_fs),
            "FS_q": rel(row["P_FS_q"], p_fs),
            "omega": rel(row["P_omega"], p_om),
            "omega_q": rel(row["P_omega_q"], p_om),
            "DB": rel(row["P_DB"], p_fs + p_om),
            "DB_q": rel(row["P_DB_q"], p_fs + p_om) if "P_DB_q" in row else float("nan"),
            "sub": rel(row["P_DB"] - row["P_omega"], p_fs),
            "sub_q": rel(row["P_DB"] - row["P_omega_q"] - row["P_B_q"], p_fs),
        }
    return out


def main():
    exe, work = sys.argv[1], Path(sys.argv[2])
    runs = Path(sys.argv[3]) if len(sys.argv) > 3 else None
    work.mkdir(parents=True, exist_ok=True)
    err = t0_errors(exe, work)
    print("| H/Δx | P_FS^MLS | P_FS^Q | P_ω^MLS | P_ω^Q | P_D+B^SPH | P_D+B^Q | P_FS^sub | P_FS^sub,Q |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n, e in err.items():
        cells = " | ".join(f"{100 * e[k]:+.2f} %" for k in
                           ["FS_mls", "FS_q", "omega", "omega_q", "DB", "DB_q", "sub", "sub_q"])
        print(f"| {n} | {cells} |")
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    ns = np.array(RESOLUTIONS, dtype=float)
    styles = [("FS_mls", "P_FS^MLS (IV.36)", "C0", "o-"), ("FS_q", "P_FS^Q (on the surface)", "C0", "s--"),
              ("omega", "P_ω^MLS", "C1", "o-"), ("omega_q", "P_ω^Q (quadratic MLS)", "C1", "s--"),
              ("DB", "P_D+B^SPH (the scheme)", "C2", "^:")]
    for key, label, color, style in styles:
        ax.loglog(ns, [abs(err[n][key]) for n in RESOLUTIONS], style, color=color, label=label)
    for order, y0 in [(1, 0.1), (2, 0.03)]:
        ax.loglog(ns, y0 * (ns / 50) ** -order, color="0.6", lw=0.8)
        ax.text(ns[-1] * 1.03, y0 * (ns[-1] / 50) ** -order, f"order {order}", color="0.4", va="center")
    ax.set_xlabel("H/Δx")
    ax.set_ylabel("|relative error| at t = 0 against linear theory")
    ax.set_title("Standing wave Re 125, ε 0.1: the terms at t = 0")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "t0_convergence.png", dpi=120)
    if runs is None:
        return
    print()
    print("| case | H/Δx | mismatch, paper's forms | mismatch, Q forms | ΔE_ω/ΔE_D+B paper | Q | ΔE_FS^MLS | ΔE_FS^sub | ΔE_FS^Q | ΔE_FS^sub,Q | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    found = {}
    for eps in ["0.1", "0.4"]:
        for n in RESOLUTIONS:
            p = runs / f"Re125-eps{eps}-N{n}" / "summary.json"
            if not p.exists():
                continue
            s = json.loads(p.read_text())
            found[(eps, n)] = s
            x, e0 = s["decomposition"], s["E_M0"]
            print(f"| Re 125, ε {eps} | {n} | {100 * x['fs_mismatch']:.2f} % | {100 * x['fs_mismatch_q']:.2f} % "
                  f"| {x['enstrophy_share']:.4f} | {x['enstrophy_share_q']:.4f} "
                  f"| {x['dE_FS_mls'] / e0:.4f} | {x['dE_FS_sub'] / e0:.4f} | {x['dE_FS_q'] / e0:.4f} "
                  f"| {x['dE_FS_sub_q'] / e0:.4f} | {s['wall_seconds']:.0f} |")
    # the split of the mismatch (docs/theory.md §7.4): the scheme's excess dissipation over the
    # continuum one of its own field, and the surface sum against its volume form
    print()
    print("| case | H/Δx | ΔE_D+B | ΔE_D+B^Q | excess of the scheme | ΔE_FS^Q | volume form | surface vs volume | mismatch, Q forms |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (eps, n), s in found.items():
        x, e0, db = s["decomposition"], s["E_M0"], s["final_energies"]["dE_DB"]
        if "dE_DB_q" not in x:
            continue
        dbq = x["dE_DB_q"]
        volume = dbq - x["dE_omega_q"] - x["dE_B_q"]
        print(f"| Re 125, ε {eps} | {n} | {db / e0:.4f} | {dbq / e0:.4f} | {100 * (dbq - db) / abs(dbq):+.2f} % "
              f"| {x['dE_FS_q'] / e0:.4f} | {volume / e0:.4f} | {100 * (x['dE_FS_q'] - volume) / abs(volume):+.2f} % "
              f"| {100 * x['fs_mismatch_q']:.2f} % |")
    split_figure(found)
    # where over the run the Q-forms' difference builds up, ε 0.4 (energies over E_M0)
    fractions = [0.12, 0.24, 0.48, 0.72, 0.96, 2.4]
    print()
    print("| H/Δx | " + " | ".join(f"{f} T_lin" for f in fractions) + " |")
    print("|---|" + "---|" * len(fractions))
    for n in RESOLUTIONS:
        path = runs / f"Re125-eps0.4-N{n}" / "energy.csv"
        if not path.exists():
            continue
        with open(path) as f:
            rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
        if ("0.4", n) not in found:
            continue
        e0 = found[("0.4", n)]["E_M0"]
        t_lin = rows[-1]["t"] / 2.4
        cells = []
        for fr in fractions:
            r = min(rows, key=lambda r: abs(r["t"] - fr * t_lin))
            cells.append(f"{(r['dE_FS_q'] - r['dE_FS_sub_q']) / e0:+.4f}")
        print(f"| {n} | " + " | ".join(cells) + " |")

def split_figure(found):
    """The mismatch of the Q forms and its two parts against H/Δx (docs/theory.md §7.4)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, eps in zip(axes, ["0.1", "0.4"]):
        rows = sorted((n, s) for (e, n), s in found.items() if e == eps and "dE_DB_q" in s["decomposition"])
        if not rows:
            continue
        ns = np.array([n for n, _ in rows], dtype=float)
        parts = {"mismatch, Q forms": [], "excess of the scheme": [], "surface vs volume": []}
        for _, s in rows:
            x, db = s["decomposition"], s["final_energies"]["dE_DB"]
            volume = x["dE_DB_q"] - x["dE_omega_q"] - x["dE_B_q"]
            parts["mismatch, Q forms"].append(x["fs_mismatch_q"])
            parts["excess of the scheme"].append(abs(x["dE_DB_q"] - db) / abs(x["dE_DB_q"]))
            parts["surface vs volume"].append(abs(x["dE_FS_q"] - volume) / abs(volume))
        for (label, v), style in zip(parts.items(), ["ko-", "C3s--", "C0^--"]):
            ax.loglog(ns, 100 * np.array(v), style, label=label)
        for order, y0 in [(1, 4.0), (2, 6.0)]:
            ax.loglog(ns, y0 * (ns / ns[0]) ** -order, color="0.6", lw=0.8)
            ax.text(ns[-1] * 1.04, y0 * (ns[-1] / ns[0]) ** -order, f"order {order}", color="0.4", va="center",
                    fontsize=8)
        for level in [0.5, 0.2]:
            ax.axhline(level, color="C2", lw=0.8, ls=":")
            ax.text(ns[0], level * 1.05, f"{level} %", color="C2", fontsize=8, va="bottom")
        ax.set_xticks(ns, [f"{n:.0f}" for n in ns])
        ax.minorticks_off()
        ax.set_title(f"Re 125, ε {eps}: at t_f = 2.4 T_lin")
        ax.set_xlabel("H/Δx")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("per cent")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "mismatch_split.png", dpi=120)


if __name__ == "__main__":
    main()
