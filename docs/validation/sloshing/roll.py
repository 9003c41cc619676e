#!/usr/bin/env python3
"""The forced-roll table and figure of docs/validation/sloshing/README.md (section 2b).

    python3 docs/validation/sloshing/cases.py CASES_DIR      # writes fr-w{omega/omega_1}-L{n}.toml among others
    sph-energy --threads 1 run CASES_DIR/fr-w0.6-L50.toml --out RUNS_DIR/fr-w0.6-L50 --no-snapshots --no-decomposition
    python3 docs/validation/sloshing/roll.py RUNS_DIR [OUT_DIR]  > table.md

The linear solution is docs/theory.md section 10.7 (eq. 10.13-10.17), the same formulas as
analytic::roll: a rectangular tank L = 1, depth 0.5, rolled about the centre of its bottom.
Needs numpy, matplotlib.
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sloshing as sl  # noqa: E402  (the runs' loader, the fits, the modes and their decay)

DEPTH, Z_O = 0.5, -0.5


def roll_loads(w, d=DEPTH, z_o=Z_O, damped=True, layers=True, modes=200):
    """(M_O, F_x) per unit theta-hat, complex, e^{i w t} (eq. 10.13-10.16; with the wall layers' shear
    of eq. 10.17 if damped and layers)."""
    L, rho, g = sl.L, sl.RHO, sl.G
    ang = lin = first = side = bottom = 0j
    series = 0.0
    for j in range(modes):
        n = 2 * j + 1
        k, wn = sl.k_n(n), sl.omega_n(n, d)
        sig = 1.0 if j % 2 == 0 else -1.0
        x = 4 * sig / (L * k * k)
        th, sech, half = np.tanh(k * d), 1 / np.cosh(k * d), np.tanh(0.5 * k * d)
        a = x * (1 + k * th * z_o - 2 * sech)
        gam = sl.decay_rate(n, d) if damped else 0.0
        zeta = w * w * a / (wn * wn - w * w + 2j * gam * w)
        p = 1j * w * (zeta + x) / (k * th)
        ang += 0.5 * L * p * (a + x)
        lin += p * 2 * sig * th / k
        first += 0.5 * L * zeta * x
        series += L * x * x * 2 * half / k
        side -= 1j * w * 2 * sig * x * half / k + p * sig * (1 - sech)
        bottom += (1j * w * 2 * x / th - p * k * sech) * 2 * sig / k
    J = -d * L**3 / 12 + L * ((d + z_o) ** 3 - z_o**3) / 3 + series - L**3 * (d + z_o) / 6
    angular = rho * (1j * w * J + ang)
    gravity = -rho * g * (L * d * (0.5 * d + z_o) - L**3 / 12 + first)
    momentum = rho * (1j * w * (L * d * (0.5 * d + z_o) - L**3 / 6) + lin)
    m, f = -1j * w * angular + gravity, -1j * w * momentum
    if damped and layers:
        side += 1j * w * L * d
        shear = -rho * np.sqrt(sl.NU * w) * np.exp(0.25j * np.pi)
        m += shear * (L * side + (d + z_o) * bottom)
        f += shear * bottom
    return m, f


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs_dir = Path(sys.argv[1])
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else sl.HERE
    w1, g1 = sl.omega_n(1, DEPTH), sl.decay_rate(1, DEPTH)
    names = sorted((p.name for p in runs_dir.iterdir()
                    if p.name.startswith("fr-") and (p / "summary.json").exists()),
                   key=lambda k: (float(k.split("-w")[1].split("-")[0]), int(k.split("L")[1].split("-")[0]), k))
    print("| ω/ω₁ | L/Δx | \\|M_O\\|/θ0 SPH | modes damped | + wall layers | phase SPH | modes damped | + wall layers "
          "| \\|F_x\\|/θ0 SPH | modes damped | + wall layers | phase SPH | modes damped | + wall layers "
          "| W per cycle / dissipated | max abs residual_lab | particles | steps | wall s |")
    print("|" + "---|" * 19)
    pts = {}
    for name in names:
        r = sl.load(runs_dir / name)
        c = r["c"]
        ratio, n = float(name.split("-w")[1].split("-")[0]), int(name.split("L")[1].split("-")[0])
        w = ratio * w1
        period = 2 * np.pi / w
        theta0 = sl.case_value(r["case"], "amplitude")
        win = c["t"] >= c["t"][-1] - 3 * period - 1e-9
        free = None if abs(ratio - 1) < 1e-9 else (w1, g1)
        # theta = theta0 sin wt = Re(-i theta0 e^{iwt}): a load theta0 (Re R sin wt + Im R cos wt)
        got = []
        for col in ("M_O", "F_x"):
            a, b = sl.first_harmonic(c["t"][win], c[col][win], w, free)
            got.append((b + 1j * a) / theta0)
        lin = roll_loads(w, layers=False), roll_loads(w)
        i0, i1 = np.searchsorted(c["t"], c["t"][-1] - period - 1e-9), len(c["t"]) - 1
        w_in = c["W_tank"][i1] - c["W_tank"][i0]
        lost = -sum(c[k][i1] - c[k][i0] for k in ("dE_DB", "dE_wall", "dE_delta"))
        pts.setdefault((n, name.endswith("-long")), []).append((ratio, got[0], got[1]))
        periods = round(c["t"][-1] / period)
        deg = lambda z: f"{np.degrees(np.angle(z)):+.1f}°"  # noqa: E731
        cells = []
        for j in (0, 1):
            cells += [f"{abs(got[j]):.4f}", f"{abs(lin[0][j]):.4f}", f"{abs(lin[1][j]):.4f}",
                      deg(got[j]), deg(lin[0][j]), deg(lin[1][j])]
        print(f"| {ratio} | {n} ({periods} T) | " + " | ".join(cells) + f" | {w_in / lost:.3f} | "
              f"{np.max(np.abs(c['residual_lab'][c['t'] > period])):.1e} | {sl.cost(r)} |")
    if not pts:
        return
    fig, axs = plt.subplots(2, 2, figsize=(11, 6.4), sharex=True)
    ws = np.linspace(0.3, 1.7, 500) * w1
    lin = np.array([roll_loads(w) for w in ws])
    modal = np.array([roll_loads(w, layers=False) for w in ws])
    # the force's phase drawn in (−90°, 270°], where it stays clear of the ±180° cut
    wraps = (lambda d: d, lambda d: (d + 90.0) % 360.0 - 90.0)
    for j, lab in enumerate(("M_O", "F_x")):
        ph = lambda z: wraps[j](np.degrees(np.angle(z)))  # noqa: E731
        axs[0][j].semilogy(ws / w1, np.abs(lin[:, j]), "k-", lw=1,
                           label="linear, modes damped + wall layers (eq. 10.13–10.17)")
        axs[0][j].semilogy(ws / w1, np.abs(modal[:, j]), "k:", lw=0.8,
                           label="linear potential, modes damped (eq. 10.13–10.16)")
        axs[1][j].plot(ws / w1, ph(lin[:, j]), "k-", lw=1)
        axs[1][j].plot(ws / w1, ph(modal[:, j]), "k:", lw=0.8)
        for (n, long), p in sorted(pts.items()):
            rr = np.array([q[0] for q in p])
            z = np.array([q[1 + j] for q in p])
            mk, lb = ("*", f"SPH L/Δx {n}, 24 periods") if long else ("o", f"SPH L/Δx {n}")
            axs[0][j].semilogy(rr, np.abs(z), mk, ms=6, label=lb)
            axs[1][j].plot(rr, ph(z), mk, ms=6, label=lb)
        axs[0][j].set_ylabel(f"|{lab}| / θ0")
        axs[1][j].set_ylabel(f"phase of {lab} against θ (°)")
        axs[1][j].set_xlabel("ω/ω₁")
        axs[0][j].legend(fontsize=7, loc="lower right" if j == 0 else "lower left")
        for ax in (axs[0][j], axs[1][j]):
            ax.grid(alpha=0.3)
    fig.suptitle("Forced roll about the bottom's centre, θ0 = 0.004, depth 0.5 L: the liquid's moment and force")
    fig.tight_layout()
    fig.savefig(out / "forced_roll.png", dpi=110)


if __name__ == "__main__":
    main()
