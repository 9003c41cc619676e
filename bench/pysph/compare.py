#!/usr/bin/env python3
"""sph-energy side by side with PySPH on PySPH's own 2D dam break, in simulated seconds per wall
second: PySPH's stock WCSPH example (pysph.examples.dam_break_2d: Wendland quintic kernel,
predictor-corrector, artificial viscosity 0.1, dx 0.03 m, h/dx 1.3) against
cases/pysph_dam_break.toml (the same lattice, tank, column, sound speed and the viscosity that
alpha stands for; dummy walls, δ-SPH, the energy budget and its decomposition every 0.01 s, as
users run it). The two codes alternate, round by round, on one thread and on two; each round
writes a row of results.csv (in --out) and the summary prints the medians and the ratios.

PySPH installs into a virtual environment from the Python package index (--venv; made if
missing). Its first run compiles the generated code and is not timed.

    python3 bench/pysph/compare.py [--t-end 0.5] [--rounds 3] [--threads 1 2] [--out DIR]
"""
import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "pysph_dam_break.toml"
PYSPH = "pysph==1.0b2"


def venv_python(venv: Path) -> Path:
    py = venv / "bin" / "python"
    if not py.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    probe = subprocess.run([str(py), "-c", "import pysph"], capture_output=True)
    if probe.returncode != 0:
        subprocess.run([str(py), "-m", "pip", "install", "-q", PYSPH], check=True)
    return py


def timed(cmd, env=None) -> float:
    t0 = time.perf_counter()
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed:\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
    return wall


def pysph(py: Path, t_end: float, threads: int, work: Path) -> float:
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    cmd = [str(py), "-m", "pysph.examples.dam_break_2d", "--tf", str(t_end),
           "--disable-output", "-d", str(work / "pysph")]
    cmd.append("--openmp" if threads > 1 else "--no-openmp")
    return timed(cmd, env)


def ours(binary: Path, t_end: float, threads: int, work: Path) -> float:
    case = work / "case.toml"
    text = CASE.read_text()
    case.write_text(text.replace("t_end = 2.5", f"t_end = {t_end}"))
    cmd = [str(binary), "--threads", str(threads), "run", str(case), "--out",
           str(work / "ours"), "--no-snapshots", "--force"]
    return timed(cmd)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--t-end", type=float, default=0.5, help="simulated seconds per run")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--venv", type=Path, default=Path(tempfile.gettempdir()) / "pysph-venv")
    ap.add_argument("--binary", type=Path, default=ROOT / "target" / "release" / "sph-energy")
    ap.add_argument("--out", type=Path, default=Path("pysph-compare"))
    a = ap.parse_args()
    if not a.binary.exists():
        sys.exit(f"{a.binary}: build it first (cargo build --release)")
    py = venv_python(a.venv)
    a.out.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for n in sorted(set(a.threads)):
            pysph(py, 0.01, n, work)  # compiles PySPH's generated code (cached), untimed
        for r in range(a.rounds):
            for n in a.threads:
                # the order of the two codes alternates round by round
                runs = [("pysph", pysph), ("sph-energy", ours)]
                for code, f in runs if r % 2 == 0 else runs[::-1]:
                    arg = py if code == "pysph" else a.binary
                    wall = f(arg, a.t_end, n, work)
                    rows.append(dict(round=r + 1, code=code, threads=n, t_end=a.t_end,
                                     wall_s=round(wall, 3),
                                     wall_per_simulated_s=round(wall / a.t_end, 3)))
                    print(f"round {r + 1}, {n} thread(s), {code}: {wall:.2f} s", flush=True)
    with open(a.out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for n in a.threads:
        per = {c: [x["wall_per_simulated_s"] for x in rows if x["code"] == c and x["threads"] == n]
               for c in ("pysph", "sph-energy")}
        ratios = [p / s for p, s in zip(per["pysph"], per["sph-energy"])]
        print(f"{n} thread(s): wall s per simulated s, PySPH median {statistics.median(per['pysph']):.2f}, "
              f"sph-energy {statistics.median(per['sph-energy']):.2f}; "
              f"sph-energy faster by {statistics.median(ratios):.2f}x ({min(ratios):.2f}-{max(ratios):.2f})")
    print(f"wrote {a.out / 'results.csv'}")


if __name__ == "__main__":
    main()
