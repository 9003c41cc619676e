#!/usr/bin/env python3
"""Tables and figures of docs/validation/tld-roll/README.md (SPHERIC benchmark 9).

    python3 docs/validation/tld-roll/figures.py [RUNS_DIR]

With RUNS_DIR (run directories named LIQUID-DXmm, e.g. water-4mm, written by `sph-energy run` from
cases/spheric9_water.toml with the liquid changed), the columns this page needs are copied into
data/ first; without it, the page is drawn from data/ alone. Needs numpy and matplotlib.

The empty structure is integrated here on its own (RK4, 1e-3 s): the benchmark's equation with
the liquid's moment left out (docs/theory.md §10.6, eq. 10.12).
"""
import csv
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
KEEP = ["t", "E_K", "tank_theta", "tank_omega", "W_rig", "dE_rig", "W_tank", "dE_DB", "dE_wall",
        "dE_delta", "dE_SGS", "residual_lab", "dE_visc_wall", "dE_omega", "dE_FS_sub", "dE_DB_q",
        "dE_faces"]
# every EVERY-th energy row is kept (0.04 s at the case's 0.02: 48 samples a drive period)
EVERY = 2
# the structure (Bulian et al. 2010)
I0, SG, M, KDF, B, G, EPS, SPAN = 26.9, -29.2, 4.978, 0.540, 0.326, 9.81, 1e-3, 0.062
AMP, T = 0.1, 1.94
MEASURED = {"water": 0.76, "glycerin": 0.57}
# the liquids (ρ, ν) of the runs
LIQUIDS = {"water": (998.0, 8.96e-7), "oil": (990.0, 4.55e-5), "glycerin": (1261.0, 7.41e-4)}


def empty_structure(t_end, dt=1e-3):
    w = 2.0 * math.pi / T

    def acc(t, th, om):
        xi, dxi = AMP * math.sin(w * t), AMP * w * math.cos(w * t)
        return (-KDF * math.tanh(om / EPS) - B * om - 2 * M * xi * dxi * om + G * SG * math.sin(th)
                - M * G * xi * math.cos(th)) / (I0 + M * xi * xi)

    t, th, om = 0.0, 0.0, 0.0
    ts, ths = [0.0], [0.0]
    while t < t_end - 1e-12:
        k1 = (om, acc(t, th, om))
        k2 = (om + 0.5 * dt * k1[1], acc(t + 0.5 * dt, th + 0.5 * dt * k1[0], om + 0.5 * dt * k1[1]))
        k3 = (om + 0.5 * dt * k2[1], acc(t + 0.5 * dt, th + 0.5 * dt * k2[0], om + 0.5 * dt * k2[1]))
        k4 = (om + dt * k3[1], acc(t + dt, th + dt * k3[0], om + dt * k3[1]))
        th += dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        om += dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        t += dt
        ts.append(t)
        ths.append(th)
    return np.array(ts), np.array(ths)


def read(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head = rows[0]
    # a run still writing may end in a partial row
    cols = np.array([[float(x) for x in r] for r in rows[1:] if len(r) == len(head) and r[-1]])
    return {h: cols[:, k] for k, h in enumerate(head)}


def copy_runs(root):
    DATA.mkdir(exist_ok=True)
    for run in sorted(p for p in root.rglob("*") if (p / "energy.csv").exists()):
        src = run / "energy.csv"
        if not src.exists():
            continue
        e = read(src)
        zero = np.zeros_like(e["t"])
        with open(DATA / f"{run.name}.csv", "w") as f:
            f.write(",".join(KEEP) + "\n")
            for k in range(0, len(e["t"]), EVERY):
                f.write(",".join(f"{e.get(c, zero)[k]:.7g}" for c in KEEP) + "\n")


def cycles(e):
    """Per drive period n (from the start): the rail drive's work, the structure's friction and
    damper, the liquid's intake and what it lost, per unit span (J/m)."""
    t, om = e["t"], e["tank_omega"]
    lost_liquid = -(e["dE_DB"] + e["dE_wall"] + e["dE_delta"] + e["dE_SGS"] + faces_of(e))
    # friction and damper dissipation per unit span, integrated from the roll rate
    p_damp = (KDF * np.tanh(om / EPS) * om + B * om * om) / SPAN
    damp = np.concatenate([[0.0], np.cumsum(0.5 * (p_damp[1:] + p_damp[:-1]) * np.diff(t))])
    drive = e["W_rig"] + damp
    out = []
    n = int(t[-1] / T)
    for k in range(n):
        a, b = np.searchsorted(t, k * T), np.searchsorted(t, (k + 1) * T)
        b = min(b, len(t) - 1)
        d = lambda v: v[b] - v[a]  # noqa: E731
        out.append((k + 1, d(drive), d(damp), d(e["W_tank"]), d(lost_liquid), d(e["dE_DB"]),
                    d(e["dE_delta"]), d(e["dE_wall"]), d(e["dE_rig"]), d(e["dE_SGS"]),
                    d(faces_of(e))))
    return out


def faces_of(e):
    """ΔE_faces of a run with `[faces]`, zeros for the others (their files have no column)."""
    return e["dE_faces"] if "dE_faces" in e else np.zeros_like(e["t"])


def faces_model(runs, te, the):
    """The runs with the faces' friction (`[faces]`, docs/theory.md §3.6; named LIQUID-DXmm-faces)
    beside the same liquid and spacing without it where that run reached 20 s: max |θ| and the
    indicator up to the shorter run's end, and per drive period over the last four the faces'
    loss against the 2D liquid's."""
    faced = [n for n in runs if n.endswith("-faces")]
    if not faced:
        return
    print("\nThe faces' friction as a model (the same time for both runs; J per metre of span per "
          "drive period over the last four):\n")
    print("| liquid, Δx | t_c | max \\|θ\\| without | indicator without | max \\|θ\\| with | "
          "indicator with | measured | faces' loss | viscous + walls' pressure work | δ-SPH's |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in faced:
        plain, b = name[:-len("-faces")], runs[name]
        a = runs.get(plain)
        if a is not None and a["t"][-1] < 20.0:
            a = None  # stopped before the roll had grown
        tc = min(b["t"][-1], a["t"][-1]) if a is not None else b["t"][-1]
        empty = np.abs(the[te <= tc + 1e-9]).max()
        peak = lambda e: np.abs(e["tank_theta"][e["t"] <= tc + 1e-9]).max()  # noqa: E731
        meas = next((v for k, v in MEASURED.items() if plain.startswith(k)), None)
        per = lambda v: (np.interp(tc, b["t"], v) - np.interp(tc - 4 * T, b["t"], v)) / 4  # noqa: E731
        without = (f"{math.degrees(peak(a)):.2f}° | {100 * (1 - peak(a) / empty):.1f} %"
                   if a is not None else "— | —")
        print(f"| {plain} | {tc:.0f} s | {without} | "
              f"{math.degrees(peak(b)):.2f}° | {100 * (1 - peak(b) / empty):.1f} % | "
              f"{'%.0f %%' % (100 * meas) if meas else 'between'} | {-per(faces_of(b)):.1f} | "
              f"{-per(b['dE_DB'] + b['dE_wall'] + b['dE_SGS']):.1f} | {-per(b['dE_delta']):.1f} |")


def resolution_series(runs, te, the):
    """Per liquid run at several spacings: max |θ| up to a common time, its indicator, and the
    observed order and Richardson limit of the three finest (constant ratio)."""
    groups = {}
    for name, e in runs.items():
        # LIQUID-DXmm (2D) and LIQUID-DXmm-faces (with the faces' friction) make two series each
        liquid, dx, *variant = name.split("-")
        if variant not in ([], ["faces"]):
            continue
        key = liquid + (" with the faces" if variant else "")
        # a run stopped before the roll has grown (20 s: ten periods) is left out
        if dx.endswith("mm") and e["t"][-1] >= 20.0:
            groups.setdefault(key, []).append((float(dx[:-2]), name, e))
    groups = {k: sorted(v, reverse=True) for k, v in groups.items() if len(v) > 1}
    if not groups:
        return
    print("\nResolution series (max |θ| over t ≤ t_c, the shortest run's end, and the indicator "
          "against the empty structure over the same time; runs that stopped before 20 s left "
          "out):\n")
    print("| liquid | t_c | Δx (mm) | rows | max \\|θ\\| | indicator | observed order | Richardson limit "
          "| its indicator | measured |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    cols = (len(groups) + 1) // 2
    fig, axs = plt.subplots(2, cols, figsize=(5 * cols, 7.2), squeeze=False)
    axs = [[ax for row in axs for ax in row]]
    for j, (liquid, series) in enumerate(sorted(groups.items())):
        t_c = min(e["t"][-1] for _, _, e in series)
        empty = np.abs(the[te <= t_c + 1e-9]).max()
        peaks = [np.abs(e["tank_theta"][e["t"] <= t_c + 1e-9]).max() for _, _, e in series]
        order = limit = None
        if len(series) >= 3:
            (h1, _, _), (h2, _, _), (h3, _, _) = series[-3:]
            f1, f2, f3 = peaks[-3:]
            r = h1 / h2
            if abs(f2 - f3) < 0.01 * abs(f3):
                order, limit = float("inf"), f3  # the finest two agree to 1 %: converged
            elif abs(h2 / h3 - r) < 0.05 and (f1 - f2) * (f2 - f3) > 0:
                order = math.log((f1 - f2) / (f2 - f3)) / math.log(r)
                limit = f3 + (f3 - f2) / (r**order - 1)
        meas = MEASURED.get(liquid.split()[0])
        for k, ((dx, name, e), pk) in enumerate(zip(series, peaks)):
            rows = math.floor(0.092 / (dx * 1e-3) + 1e-9)
            last = k == len(series) - 1
            extra = " | | "
            if last and order is not None and order <= 0:
                # the increments grow with refinement: no limit to extrapolate to
                extra = f"{order:.2f} (the increments grow) | — | —"
            elif last and order is not None:
                shown = "converged (finest two within 1 %)" if math.isinf(order) else f"{order:.2f}"
                extra = f"{shown} | {math.degrees(limit):.2f}° | {100 * (1 - limit / empty):.1f} %"
            print(f"| {liquid} | {t_c:.0f} s | {dx:g} | {rows} | {math.degrees(pk):.2f}° | "
                  f"{100 * (1 - pk / empty):.1f} % | {extra} | "
                  f"{'%.0f %%' % (100 * meas) if meas else '57–76 %'} |")
            m = e["t"] <= t_c + 1e-9
            axs[0][j].plot(e["t"][m], np.degrees(e["tank_theta"][m]), lw=0.7, label=f"Δx {dx:g} mm")
        axs[0][j].set_title(liquid)
        axs[0][j].set_xlabel("t (s)")
        axs[0][j].grid(alpha=0.3)
        axs[0][j].legend(fontsize=7)
    for ax in axs[0][len(groups):]:
        ax.remove()
    axs[0][0].set_ylabel("θ (degrees)")
    fig.suptitle("SPHERIC 9: the roll at three spacings")
    fig.tight_layout()
    fig.savefig(HERE / "roll_resolution.png", dpi=110)


def faces(runs):
    """What the tank's front and back faces (62 mm apart), absent from the 2D runs, would take
    from the liquid moving as it does in them: over the last four periods the mean of ∫|u|² dA
    (the tank-frame E_K, per unit span, times 2/ρ) dissipated by two thin Stokes layers,
    ρ√(νω/2)⟨u²⟩ per unit area and face, and in the opposite limit by a Hele-Shaw gap,
    12μ⟨u²⟩/D² per unit volume; against the liquid's own loss in the 2D run."""
    print("\nThe front and back faces the 2D runs leave out, per drive period (J per metre of "
          "span; Womersley number α = (D/2)√(ω/ν)):\n")
    print("| run | δ_s = √(2ν/ω) | α | mean E_K | liquid lost (2D) | faces, thin layers | "
          "faces, Hele-Shaw | thin layers / lost |")
    print("|---|---|---|---|---|---|---|---|")
    w = 2 * math.pi / T
    for name, e in runs.items():
        liquid = name.rsplit("-", 1)[0]
        if liquid not in LIQUIDS or "E_K" not in e or e["t"][-1] < 8 * T:
            continue
        rho, nu = LIQUIDS[liquid]
        m = e["t"] >= e["t"][-1] - 4 * T
        u2 = 2 * e["E_K"][m].mean() / rho
        thin = 2 * rho * math.sqrt(nu * w / 2) * u2 * T / SPAN
        hele = 12 * rho * nu * u2 / SPAN**2 * T
        lost = -(e["dE_DB"] + e["dE_wall"] + e["dE_delta"] + e["dE_SGS"])
        per = (np.interp(e["t"][-1], e["t"], lost) - np.interp(e["t"][-1] - 4 * T, e["t"], lost)) / 4
        print(f"| {name} | {1e3 * math.sqrt(2 * nu / w):.1f} mm | {SPAN / 2 * math.sqrt(w / nu):.1f} | "
              f"{e['E_K'][m].mean():.2f} | {per:.1f} | {thin:.1f} | {hele:.1f} | {thin / per:.2f} |")


def decomposition(runs):
    """The liquid's viscous loss per drive period split as docs/theory.md §7 does (runs with the
    decomposition on): enstrophy (IV.35), free surface by subtraction (IV.37), the walls' viscous
    work, and the continuum dissipation of the particles' field beside the particle-scale excess
    (§7.4); δ-SPH beside them."""
    for name, e in runs.items():
        if not np.any(e["dE_omega"]):
            continue
        print(f"\n{name}: the liquid's loss per drive period (J per metre of span)\n")
        print("| period | viscous −ΔE_D+B | enstrophy −ΔE_ω | free surface −ΔE_FS^sub | walls −ΔE_visc,wall "
              "| continuum of the field −ΔE_DB^Q | particle-scale excess | δ-SPH −ΔE_δ | faces −ΔE_faces "
              "| (δ + walls + excess) / all |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        t = e["t"]
        for k in range(max(0, int(t[-1] / T) - 4), int(t[-1] / T)):
            a, b = np.searchsorted(t, k * T), min(np.searchsorted(t, (k + 1) * T), len(t) - 1)
            d = {c: -(e[c][b] - e[c][a]) for c in ("dE_DB", "dE_omega", "dE_FS_sub", "dE_visc_wall",
                                                    "dE_DB_q", "dE_delta", "dE_wall")}
            fc = faces_of(e)
            d["faces"] = -(fc[b] - fc[a])
            excess = d["dE_DB"] - d["dE_DB_q"]
            numerical = abs(d["dE_delta"]) + abs(d["dE_wall"]) + abs(excess)
            share = numerical / (numerical + d["dE_DB_q"] + d["faces"])
            print(f"| {k + 1} | {d['dE_DB']:.2f} | {d['dE_omega']:.2f} | {d['dE_FS_sub']:.2f} | "
                  f"{d['dE_visc_wall']:.2f} | {d['dE_DB_q']:.2f} | {excess:.2f} | {d['dE_delta']:.2f} | "
                  f"{d['faces']:.2f} | {share:.2f} |")


def main():
    if len(sys.argv) > 1:
        copy_runs(Path(sys.argv[1]))
    runs = {p.stem: read(p) for p in sorted(DATA.glob("*.csv"))}
    # the empty structure over a long record: its roll grows for ~22 periods, then beats (sin θ
    # detunes it from the drive)
    t_end = max(120.0, max(e["t"][-1] for e in runs.values()))
    te, the = empty_structure(t_end)
    steady = np.abs(the).max()
    print(f"Empty structure: max |θ| {math.degrees(steady):.2f}° (its largest, at t = "
          f"{te[np.argmax(np.abs(the) > 0.999 * steady)]:.0f} s)\n")
    print("| run | t_end | max |θ| | of its last 5 periods | empty, same time | indicator, "
          "same time | indicator, empty's largest | measured | max |residual_lab| |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, e in runs.items():
        meas = next((v for k, v in MEASURED.items() if name.startswith(k)), None)
        th = np.abs(e["tank_theta"])
        peak = th.max()
        late = th[e["t"] >= e["t"][-1] - 5 * T].max()
        empty = np.abs(the[te <= e["t"][-1] + 1e-9]).max()
        print(f"| {name} | {e['t'][-1]:.1f} s | {math.degrees(peak):.2f}° | "
              f"{math.degrees(late):.2f}° | {math.degrees(empty):.2f}° | "
              f"{100 * (1 - peak / empty):.1f} % | {100 * (1 - peak / steady):.1f} % | "
              f"{'%.0f %%' % (100 * meas) if meas else '57–76 %'} | "
              f"{np.abs(e['residual_lab']).max():.1e} |")
    resolution_series(runs, te, the)
    faces(runs)
    faces_model(runs, te, the)
    decomposition(runs)
    print("\nPer drive period, J per metre of span (× 0.062 for the tank):")
    for name, e in runs.items():
        print(f"\n{name}\n\n| period | drive in | friction + damper | liquid took (W_tank) | "
              "liquid lost | of it viscous | sub-grid | δ-SPH | walls | faces | ΔE_rig | "
              "dissipated / in |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for c in cycles(e)[-4:]:
            ratio = (c[2] + c[4]) / c[1] if c[1] else float("nan")
            print("| " + " | ".join([str(c[0])] + [f"{v:.2f}" for v in c[1:5]]
                                     + [f"{-c[5]:.2f}", f"{-c[9]:.2f}", f"{-c[6]:.2f}",
                                        f"{-c[7]:.2f}", f"{-c[10]:.2f}", f"{c[8]:.2f}",
                                        f"{ratio:.3f}"]) + " |")
    # the roll: per liquid its finest 2D run and its finest run with the faces' friction, the
    # measured indicator as the level the roll should stay under
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    colours = {"water": "tab:blue", "oil": "tab:orange", "glycerin": "tab:green"}
    for ax, liquid in zip(axes, ["water", "oil", "glycerin"]):
        ax.plot(te, np.degrees(the), color="0.75", lw=0.7, label="empty structure")

        def finest(with_faces):
            named = [(float(n.split("-")[1][:-2]), n) for n in runs
                     if n.startswith(liquid + "-") and n.endswith("-faces") == with_faces
                     and n.split("-")[1].endswith("mm") and n.count("-") == 1 + with_faces]
            return min(named)[1] if named else None

        for with_faces, style in [(False, dict(lw=1.2)), (True, dict(lw=1.0))]:
            name = finest(with_faces)
            if name:
                e = runs[name]
                ax.plot(e["t"], np.degrees(e["tank_theta"]), color=colours[liquid],
                        ls="-" if with_faces else ":", label=name, **style)
        meas = MEASURED.get(liquid)
        if meas:
            level = math.degrees((1 - meas) * np.abs(the).max())
            for sgn in (1, -1):
                ax.axhline(sgn * level, color="k", lw=0.6, ls="--")
            ax.text(1, level + 1.5, f"measured indicator {100 * meas:.0f} %", fontsize=8)
        ax.set_ylabel("θ (degrees)")
        ax.set_ylim(-48, 48)
        ax.legend(fontsize=8, loc="upper right", ncol=3)
        ax.grid(alpha=0.3)
    axes[0].set_title("SPHERIC 9: roll of the structure, moving mass 0.1 m at T = 1.94 s "
                      "(dotted: 2D; solid: with the faces' friction)")
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(HERE / "roll.png", dpi=120)


if __name__ == "__main__":
    main()
