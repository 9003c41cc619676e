#!/usr/bin/env python3
"""Figures and tables of docs/validation/sloshing/README.md.

    python3 docs/validation/sloshing/cases.py CASES_DIR      # the case files of every run
    sph-energy --threads 1 run CASES_DIR/<name>.toml --out RUNS_DIR/<name> --no-snapshots [--no-decomposition]
    python3 docs/validation/sloshing/sloshing.py RUNS_DIR [OUT_DIR]

Runs are named fd-d{depth}-L{n} (free decay), fs-w{omega/omega_1}-L{n} (forced sway), br-L{n}
(breaking at resonance, with snapshots and the decomposition) and tld-L{n} (the tuned liquid
damper), n = L/dx. Missing runs are left out. Figures go to OUT_DIR (default
docs/validation/sloshing/), the tables to standard output (markdown). Needs numpy, matplotlib.
"""
import csv
import json
import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "breaking-wave"))
from breaking_wave import read_vtu  # noqa: E402  (the one VTU reader of these scripts)

HERE = Path(__file__).resolve().parent
L, G, NU, RHO = 1.0, 1.0, 1e-3, 1.0


# -- linear theory (docs/theory.md §10.5; the same formulas as analytic::sloshing) ----------
def k_n(n):
    return n * np.pi / L


def omega_n(n, d):
    k = k_n(n)
    return np.sqrt(G * k * np.tanh(k * d))


def decay_rate(n, d):
    k, w = k_n(n), omega_n(n, d)
    inv_s = 1.0 / np.sinh(k * d)
    u2 = w * w * (L / 2 * inv_s ** 2 + 1.0 / (k * np.tanh(k * d)) - d * inv_s ** 2)
    diss = 0.5 * RHO * np.sqrt(NU * w / 2) * u2
    return 2 * NU * k * k + diss / (2 * RHO * G * L / 4)


def force_ratio(w, d, damped=True, modes=200, gamma1=None):
    r = 1.0 + 0j
    for j in range(modes):
        n = 2 * j + 1
        wn, kn = omega_n(n, d), k_n(n)
        g = decay_rate(n, d) if damped else 0.0
        if n == 1 and gamma1 is not None:
            g = gamma1
        c = 8 * L * np.tanh(kn * d) * w * w / (d * (n * np.pi) ** 3)
        r += c / (wn * wn - w * w + 2j * g * w)
    return r


# -- fits --------------------------------------------------------------------------------------
def fit_damped(t, y, w0, gmax=0.5):
    """(omega, gamma) of y = e^{-gt}(a cos wt + b sin wt) + c, least squares, refined grid."""
    def rss(w, g):
        e = np.exp(-g * t)
        B = np.vstack([e * np.cos(w * t), e * np.sin(w * t), np.ones_like(t)]).T
        c = np.linalg.lstsq(B, y, rcond=None)[0]
        return np.sum((B @ c - y) ** 2)
    wl, wh, gl, gh = 0.9 * w0, 1.1 * w0, 0.0, gmax
    best = (np.inf, w0, 0.0)
    for _ in range(5):
        for w in np.linspace(wl, wh, 41):
            for g in np.linspace(gl, gh, 41):
                r = rss(w, g)
                if r < best[0]:
                    best = (r, w, g)
        dw, dg = (wh - wl) / 40, (gh - gl) / 40
        wl, wh, gl, gh = best[1] - 2 * dw, best[1] + 2 * dw, max(0.0, best[2] - 2 * dg), best[2] + 2 * dg
    return best[1], best[2]


def first_harmonic(t, y, w, free=None):
    cols = [np.cos(w * t), np.sin(w * t), np.ones_like(t)]
    if free is not None:
        e = np.exp(-free[1] * t)
        cols += [e * np.cos(free[0] * t), e * np.sin(free[0] * t)]
    c = np.linalg.lstsq(np.vstack(cols).T, y, rcond=None)[0]
    return c[0], c[1]


# -- runs ----------------------------------------------------------------------------------------
def load(d):
    rows = list(csv.DictReader(open(d / "energy.csv")))
    cols = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    summary = json.loads((d / "summary.json").read_text()) if (d / "summary.json").exists() else None
    case = (d / "case.toml").read_text()
    return {"c": cols, "s": summary, "case": case, "dir": d}


def case_value(case, key):
    m = re.search(rf"^{key} = (.+)$", case, re.M)
    return float(m.group(1)) if m else None


def cost(r):
    s = r["s"]
    return f"{s['particles']} | {s['steps']} | {s['wall_seconds']:.0f}"


def main():
    runs_dir = Path(sys.argv[1])
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else HERE
    out.mkdir(parents=True, exist_ok=True)
    runs = {p.name: load(p) for p in sorted(runs_dir.iterdir())
            if (p / "summary.json").exists()}

    # 1. free decay: frequency and decay rate of the fluid's force on the tank
    print("### Free decay\n")
    print("| ν | depth | L/Δx | ω/ω₁ − 1 | Stokes-layer shift −(γ_BL − 2νk²)/ω₁ | γ | γ (eq. 10.11) | γ/γ_BL | max abs residual | particles | steps | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    fig, axs = plt.subplots(1, 2, figsize=(11, 3.6))
    global NU
    for (prefix, nu), (j, depth) in [((p, v), jd) for p, v in (("fd", 1e-3), ("fdn", 1e-4))
                                     for jd in enumerate([0.5, 0.25])]:
        NU = nu
        w1, g_bl = omega_n(1, depth), decay_rate(1, depth)
        shift = -(g_bl - 2 * nu * k_n(1) ** 2) / w1
        for name in sorted((k for k in runs if k.startswith(f"{prefix}-d{depth}-")),
                           key=lambda k: int(k.split("L")[-1])):
            r, n = runs[name], int(name.split("L")[-1])
            c = r["c"]
            t1 = 5 * 2 * np.pi / w1
            m = c["t"] <= t1 + 1e-9
            w, g = fit_damped(c["t"][m], c["F_x"][m], w1)
            print(f"| {nu:g} | {depth} | {n} | {100 * (w / w1 - 1):+.3f} % | {100 * shift:+.2f} % | {g:.4f} | {g_bl:.4f} | {g / g_bl:.2f} "
                  f"| {r['s']['max_abs_residual']:.1e} | {cost(r)} |")
            if prefix == "fd":
                axs[j].plot(c["t"][m] * w1 / (2 * np.pi), c["F_x"][m], lw=0.8, label=f"L/Δx {n}")
        if prefix == "fd" and any(k.startswith(f"fd-d{depth}-") for k in runs):
            tt = np.linspace(0, 5, 400)
            ref = next(runs[k]["c"] for k in sorted(runs) if k.startswith(f"fd-d{depth}-"))
            a0 = np.max(np.abs(ref["F_x"][ref["t"] * w1 / (2 * np.pi) < 1]))
            axs[j].plot(tt, a0 * np.exp(-g_bl * tt * 2 * np.pi / w1), "k--", lw=0.8,
                        label="envelope, eq. 10.11")
            axs[j].set_title(f"Free decay, depth {depth} L, ν = 1e-3 (ω₁ = {w1:.4f})")
            axs[j].set_xlabel("t ω₁/2π")
            axs[j].set_ylabel("F_x on the tank")
            axs[j].legend(fontsize=7)
            axs[j].grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "free_decay.png", dpi=110)

    NU = 1e-3
    # the first mode's decay rate measured in the free decay at each resolution (depth 0.5)
    gamma_sph = {}
    for name in runs:
        if name.startswith("fd-d0.5-"):
            c = runs[name]["c"]
            w1_ = omega_n(1, 0.5)
            m = c["t"] <= 5 * 2 * np.pi / w1_ + 1e-9
            gamma_sph[int(name.split("L")[-1])] = fit_damped(c["t"][m], c["F_x"][m], w1_)[1]

    # 2. forced sway: first harmonic of the force against the linear solution; energy per cycle
    depth = 0.5
    w1, g1 = omega_n(1, depth), decay_rate(1, depth)
    mass = RHO * L * depth
    print("\n### Forced sway, A = 0.002 L\n")
    print("| ω/ω₁ | L/Δx | F/(MAω²) SPH (amplitude) | linear (damped) | linear (γ₁ of the SPH free decay) | linear (potential) | phase SPH | phase linear (damped) "
          "| W per cycle SPH / linear (damped) | c_eq/(Mω₁) SPH | linear | W per cycle / dissipated | max abs residual_lab | particles | steps | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    pts = {}
    for name in sorted((k for k in runs if k.startswith("fs-")),
                       key=lambda k: (float(k.split("-w")[1].split("-")[0]),
                                      int(k.split("L")[1].split("-")[0]), k)):
        r = runs[name]
        ratio, n = float(name.split("-w")[1].split("-")[0]), int(name.split("L")[1].split("-")[0])
        c = r["c"]
        w = ratio * w1
        period = 2 * np.pi / w
        amp = case_value(r["case"], "amplitude")
        win = c["t"] >= c["t"][-1] - 3 * period - 1e-9
        a, b = first_harmonic(c["t"][win], c["F_x"][win], w, None if abs(ratio - 1) < 1e-9 else (w1, g1))
        # F = M A ω² (re sin + im cos) for a_O = −Aω² sin ωt; phase of F relative to −M a_O
        f_sph = (b + 1j * a) / (mass * amp * w * w)
        f_lin, f_pot = force_ratio(w, depth), force_ratio(w, depth, damped=False)
        g_n = gamma_sph.get(n, gamma_sph.get(min(gamma_sph, key=lambda k: abs(k - n)), None)) if gamma_sph else None
        f_own = force_ratio(w, depth, gamma1=g_n) if g_n is not None else np.nan
        # last whole period: the work put in and the energy the liquid took out of the motion
        t_end = c["t"][-1]
        i0, i1 = np.searchsorted(c["t"], t_end - period - 1e-9), len(c["t"]) - 1
        w_in = c["W_tank"][i1] - c["W_tank"][i0]
        lost = -((c["dE_DB"][i1] - c["dE_DB"][i0]) + (c["dE_wall"][i1] - c["dE_wall"][i0])
                 + (c["dE_delta"][i1] - c["dE_delta"][i0]))
        long = name.endswith("-long")
        if not long:
            pts.setdefault(n, []).append((ratio, abs(f_sph), np.degrees(np.angle(f_sph))))
        periods = round(c["t"][-1] / period)
        print(f"| {ratio} | {n} ({periods} T) | {abs(f_sph):.4f} | {abs(f_lin):.4f} | {abs(f_own):.4f} | {abs(f_pot):.4f} | "
              f"{np.degrees(np.angle(f_sph)):+.1f}° | {np.degrees(np.angle(f_lin)):+.1f}° | "
              f"{w_in / (-np.pi * mass * amp ** 2 * w * w * f_lin.imag):.3f} | "
              f"{w_in / (np.pi * w * amp ** 2) / (mass * w1):.4f} | {-w * f_lin.imag / w1:.4f} | {w_in / lost:.3f} | "
              f"{np.max(np.abs(c['residual_lab'][c['t'] > period])):.1e} | {cost(r)} |")
    if pts:
        fig, axs = plt.subplots(1, 2, figsize=(11, 3.6))
        ws = np.linspace(0.3, 1.7, 600) * w1
        lin = np.array([force_ratio(w, depth) for w in ws])
        pot = np.array([force_ratio(w, depth, damped=False) for w in ws])
        axs[0].semilogy(ws / w1, np.abs(lin), "k-", lw=1, label="linear, modes damped (eq. 10.10, 10.11)")
        axs[0].semilogy(ws / w1, np.abs(pot), "k:", lw=0.8, label="linear potential")
        if gamma_sph:
            gf = gamma_sph[max(gamma_sph)]
            own = np.array([force_ratio(w, depth, gamma1=gf) for w in ws])
            axs[0].semilogy(ws / w1, np.abs(own), "k--", lw=0.8,
                            label=f"linear, γ₁ of the SPH free decay (L/Δx {max(gamma_sph)})")
            axs[1].plot(ws / w1, np.degrees(np.angle(own)), "k--", lw=0.8)
        axs[1].plot(ws / w1, np.degrees(np.angle(lin)), "k-", lw=1)
        for n, p in sorted(pts.items()):
            p = np.array(p)
            axs[0].semilogy(p[:, 0], p[:, 1], "o", ms=5, label=f"SPH L/Δx {n}")
            axs[1].plot(p[:, 0], p[:, 2], "o", ms=5, label=f"SPH L/Δx {n}")
        axs[0].set_ylabel("|F| / (M A ω²)")
        axs[1].set_ylabel("phase of F against −M ẍ_O (°)")
        for ax in axs:
            ax.set_xlabel("ω/ω₁")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle("Forced sway, A = 0.002 L, depth 0.5 L: the fluid's force on the tank")
        fig.tight_layout()
        fig.savefig(out / "forced_sway.png", dpi=110)

    # 3. breaking at resonance: where the energy the tank puts in goes
    brs = sorted((k for k in runs if k.startswith("br-")), key=lambda k: int(k.split("L")[-1]))
    if brs:
        print("\n### Breaking at resonance, depth 0.2 L, A = 0.05 L, ω = ω₁\n")
        print("Energies at t = 3 T₁ and 6 T₁ (ρ g L³ per unit width; dissipated terms as positive losses):\n")
        print("| L/Δx | t/T₁ | W_tank | ΔE_M,lab | −ΔE_D+B | −ΔE_visc,wall (walls) | −ΔE_ω (enstrophy) | −ΔE_FS^sub (free surface) "
              "| −ΔE_FS^MLS | −ΔE_ω^Q | −ΔE_FS^sub,Q | −ΔE_δ | −ΔE_wall,p | escaped | max abs residual | max abs residual_lab | particles | steps | wall s |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        w1b = omega_n(1, 0.2)
        fig, axs = plt.subplots(1, len(brs), figsize=(4.2 * len(brs), 3.6), squeeze=False)
        for j, name in enumerate(brs):
            r, n = runs[name], int(name.split("L")[-1])
            c = r["c"]
            t = c["t"] * w1b / (2 * np.pi)
            esc = int(np.max(c["escaped"]))
            for tk in (3.0, 6.0):
                if t[-1] < tk - 1e-6:
                    continue
                v = {k: np.interp(tk, t, c[k]) for k in ["W_tank", "dE_M_lab", "dE_DB", "dE_visc_wall", "dE_omega",
                                                        "dE_FS_sub", "dE_FS_mls", "dE_omega_q", "dE_FS_sub_q",
                                                        "dE_delta", "dE_wall"]}
                print(f"| {n} | {tk:.0f} | {v['W_tank']:.4f} | {v['dE_M_lab']:.4f} | {-v['dE_DB']:.4f} | "
                      f"{-v['dE_visc_wall']:.4f} | {-v['dE_omega']:.4f} | {-v['dE_FS_sub']:.4f} | {-v['dE_FS_mls']:.4f} | "
                      f"{-v['dE_omega_q']:.4f} | {-v['dE_FS_sub_q']:.4f} | {-v['dE_delta']:.4f} | {-v['dE_wall']:.4f} | {esc} | "
                      f"{r['s']['max_abs_residual']:.1e} | {np.max(np.abs(c['residual_lab'])):.1e} | {cost(r)} |")
            ax = axs[0][j]
            ax.plot(t, c["W_tank"], "k-", lw=1.2, label="W_tank (put in)")
            ax.plot(t, c["dE_M_lab"], "k:", lw=1, label="ΔE_M,lab")
            ax.plot(t, -c["dE_DB"], lw=1.2, label="−ΔE_D+B")
            ax.plot(t, -c["dE_omega"], lw=1, label="−ΔE_ω (enstrophy, IV.35)")
            ax.plot(t, -c["dE_FS_sub"], lw=1, label="−ΔE_FS^sub (free surface, IV.37)")
            ax.plot(t, -c["dE_visc_wall"], lw=1, label="−ΔE_visc,wall (walls)")
            ax.plot(t, -(c["dE_delta"] + c["dE_wall"]), lw=0.8, label="−(ΔE_δ + ΔE_wall,p)")
            ax.set_title(f"L/Δx {n}")
            ax.set_xlabel("t/T₁")
            ax.grid(alpha=0.3)
            if j == 0:
                ax.set_ylabel("energy (ρ g L³ per unit width)")
                ax.legend(fontsize=6)
        fig.suptitle("Sway at resonance, depth 0.2 L, A = 0.05 L: the work of the tank and where it goes")
        fig.tight_layout()
        fig.savefig(out / "breaking_budget.png", dpi=110)
        # vorticity snapshots of the finest run with snapshots
        fine = [k for k in brs if (runs[k]["dir"] / "snapshots.pvd").exists()]
        if fine:
            r = runs[fine[-1]]
            n = int(fine[-1].split("L")[-1])
            pvd = (r["dir"] / "snapshots.pvd").read_text()
            ents = [(float(t), f) for t, f in re.findall(r'timestep="([^"]+)"[^>]*part="0"[^>]*file="([^"]+)"', pvd)]
            want = [2.5, 2.6, 2.7, 2.8, 2.9, 3.0]
            fig, axs = plt.subplots(2, 3, figsize=(12, 5.6))
            for ax, tw in zip(axs.flat, want):
                tt, f = min(ents, key=lambda e: abs(e[0] * w1b / (2 * np.pi) - tw))
                d = read_vtu(r["dir"] / f)
                sc = ax.scatter(d["pos"][:, 0], d["pos"][:, 1], c=d["vorticity"],
                                s=(120.0 / n) ** 2, cmap="RdBu_r", vmin=-5, vmax=5, linewidths=0,
                                rasterized=True)
                ax.set_aspect("equal")
                ax.set_xlim(0, 1)
                ax.set_ylim(0, 0.75)
                ax.set_title(f"t/T₁ = {tt * w1b / (2 * np.pi):.2f}", fontsize=9)
            for ax in axs[1]:
                ax.set_xlabel("x / L")
            for ax in axs[:, 0]:
                ax.set_ylabel("z / L")
            fig.colorbar(sc, ax=axs, shrink=0.9, label="ω / √(g/L)")
            fig.suptitle(f"Vorticity (tank frame), L/Δx {n}")
            fig.savefig(out / "breaking_vorticity.png", dpi=110, bbox_inches="tight")

    # 4. the tuned liquid damper
    tlds = sorted((k for k in runs if k.startswith("tld-")), key=lambda k: int(k.split("L")[-1]))
    if tlds:
        print("\n### Tuned liquid damper (m_s = 10, k_s = m_s ω₁², X(0) = 0.02)\n")
        print("| L/Δx | E_s/E_s0 at 5 T₁ | at 10 T₁ | −ΔE_D+B/E_s0 at 10 T₁ | ζ_eq (first 5 T₁) | max abs residual_lab | particles | steps | wall s |")
        print("|---|---|---|---|---|---|---|---|---|")
        fig, axs = plt.subplots(1, 2, figsize=(11, 3.6))
        ms, ks, x0 = 10.0, 10.0 * w1 * w1, 0.02
        es0 = 0.5 * ks * x0 * x0
        for name in tlds:
            r, n = runs[name], int(name.split("L")[-1])
            c = r["c"]
            t1 = 2 * np.pi / w1
            es = (es0 + c["dE_rig"]) / es0
            e5 = np.interp(5 * t1, c["t"], es)
            e10 = np.interp(10 * t1, c["t"], es)
            # equivalent viscous damping ratio of the structure: E_s ∝ e^{-2ζω t} over 5 periods
            zeta = -np.log(e5) / (2 * w1 * 5 * t1)
            print(f"| {n} | {e5:.3f} | {e10:.3f} | {-np.interp(10 * t1, c['t'], c['dE_DB']) / es0:.3f} | "
                  f"{zeta:.4f} | {np.max(np.abs(c['residual_lab'])):.1e} | {cost(r)} |")
            axs[0].plot(c["t"] / t1, c["tank_x"], lw=0.9, label=f"with liquid, L/Δx {n}")
            axs[1].plot(c["t"] / t1, es, lw=0.9, label=f"E_s/E_s0, L/Δx {n}")
        tt = np.linspace(0, 10, 800) * 2 * np.pi / w1
        m_tot = ms + RHO * L * 0.5
        axs[0].plot(tt * w1 / (2 * np.pi), x0 * np.cos(np.sqrt(ks / m_tot) * tt), "k:", lw=0.8,
                    label="liquid frozen (mass m_s + M)")
        axs[0].set_ylabel("X")
        axs[1].set_ylabel("structure energy / E_s0")
        for ax in axs:
            ax.set_xlabel("t/T₁")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle("Tuned liquid damper: the structure released from X = 0.02 L")
        fig.tight_layout()
        fig.savefig(out / "tld.png", dpi=110)


if __name__ == "__main__":
    main()
