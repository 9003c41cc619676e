#!/usr/bin/env python3
"""The resolution table of docs/validation/standing-wave/report-N100/resolution.md: what converges in the standing-wave
matrix and what does not.

    python3 docs/validation/standing-wave/resolution_table.py RUN_DIR [RUN_DIR ...]

Each RUN_DIR is either a sweep directory (holding Re{Re}-eps{ε}/ runs, as written by
`sph-energy sweep`) or a single standing-wave run. The runs are grouped by (Re, ε), and each
group gets one row per resolution found. Columns, all at the run's t_f: the enstrophy share
ΔE_ω/ΔE_D+B (paper's MLS and the second-order Q form) against linear theory's; the free-surface
mismatch both ways, and the Q mismatch's two parts (docs/theory.md §7.4: the scheme's excess
dissipation over the continuum one of its field, the surface sum against its volume form); and (E_M + ΔE_C)/E_M0 against linear theory's E_M/E_M0. Markdown goes to
standard output.
"""
import csv
import json
import sys
import tomllib
from pathlib import Path


def runs_in(d):
    d = Path(d)
    if (d / "summary.json").exists():
        yield d
    else:
        for sub in sorted(d.iterdir()):
            if (sub / "summary.json").exists():
                yield sub


def last_row(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: float(v) for k, v in rows[-1].items()}


def main():
    table = {}
    for arg in sys.argv[1:]:
        for d in runs_in(arg):
            s = json.loads((d / "summary.json").read_text())
            if s.get("status") != "completed" or "decomposition" not in s:
                continue
            case = tomllib.loads((d / "case.toml").read_text())
            wave = case.get("standing_wave", {})
            re_, eps, n = wave.get("re"), wave.get("eps"), wave.get("resolution")
            if re_ is None:
                continue
            e = last_row(d / "energy.csv")
            ref = last_row(d / "reference.csv")
            e0 = s["E_M0"]
            x = s["decomposition"]
            # the split of the Q mismatch (docs/theory.md §7.4), where the run has ΔE_D+B^Q
            nan = float("nan")
            excess, surface = nan, nan
            if "dE_DB_q" in x:
                db, dbq = s["final_energies"]["dE_DB"], x["dE_DB_q"]
                volume = dbq - x["dE_omega_q"] - x["dE_B_q"]
                excess = (dbq - db) / abs(dbq)
                surface = (x["dE_FS_q"] - volume) / abs(volume)
            table[(re_, eps, n)] = {
                "excess": excess,
                "surface": surface,
                "share": x["enstrophy_share"],
                "share_q": x.get("enstrophy_share_q", float("nan")),
                "ref_share": ref["dE_omega"] / (ref["dE_omega"] + ref["dE_FS"]),
                "mism": x["fs_mismatch"],
                "mism_q": x.get("fs_mismatch_q", float("nan")),
                "em_ec": (e["E_M"] + e["E_C"]) / e0,
                "ref_em": ref["E_M"],
                "wall": s["wall_seconds"],
            }
    print("| Re | ε | H/Δx | ΔE_ω/ΔE_D+B paper | Q | linear | FS mismatch paper | Q "
          "| excess of the scheme | surface vs volume | (E_M+ΔE_C)/E_M0 | linear E_M/E_M0 | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (re_, eps, n), r in sorted(table.items()):
        print(f"| {re_:g} | {eps:g} | {n} | {r['share']:.4f} | {r['share_q']:.4f} | {r['ref_share']:.4f} "
              f"| {100 * r['mism']:.2f} % | {100 * r['mism_q']:.2f} % "
              f"| {100 * r['excess']:+.2f} % | {100 * r['surface']:+.2f} % "
              f"| {r['em_ec']:.4f} | {r['ref_em']:.4f} | {r['wall']:.0f} |")


if __name__ == "__main__":
    main()
