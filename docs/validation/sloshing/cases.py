"""Write the case files of docs/validation/sloshing/README.md (the committed cases under cases/ at other
resolutions, frequencies and fill levels) and the commands that run them.

    python3 docs/validation/sloshing/cases.py OUT_DIR     # writes OUT_DIR/<run>.toml, OUT_DIR/queue-{1,2}.sh

Resolutions are L/dx (L = 1 the tank's breadth). Only numpy-free text edits of the TOML files.
"""
import math, os, re, sys

HERE = os.path.dirname(os.path.abspath(__file__))
CASES = os.path.join(HERE, "..", "..", "..", "cases")
G = 1.0


def omega1(depth, L=1.0):
    k = math.pi / L
    return math.sqrt(G * k * math.tanh(k * depth))


def edit(text, **kv):
    """Replace `key = value` lines (the first of each key) of a TOML text."""
    for key, val in kv.items():
        pat = re.compile(rf"^{re.escape(key)} = .*$", re.M)
        assert pat.search(text), key
        text = pat.sub(f"{key} = {val}", text, count=1)
    return text


def read(name):
    with open(os.path.join(CASES, name)) as f:
        return f.read()


def forced(out, text, prefix, ratios, t1, ns=(30, 50, 100)):
    """Eight periods of a forced case at omega/omega_1 in `ratios`, two of them ramp, at each
    L/dx of `ns`: runs PREFIX-w{ratio}-L{n}."""
    for r in ratios:
        tp = t1 / r
        for n in ns:
            name = f"{prefix}-w{r}-L{n}"
            out[name] = (edit(text, name=f'"{name}"', dx=1.0 / n, period=round(tp, 6),
                              ramp=round(2 * tp, 6), t_end=round(8 * tp, 4),
                              snapshot_interval=0), "--no-decomposition")


def runs():
    out = {}
    fd = read("sloshing_free_decay.toml")
    for depth, ns in ((0.5, (50, 100, 200)), (0.25, (40, 60, 100))):
        w1 = omega1(depth)
        t1 = 2 * math.pi / w1
        for n in ns:
            name = f"fd-d{depth}-L{n}"
            out[name] = (edit(fd, name=f'"{name}"', dx=1.0 / n, block_z=f"[0.0, {depth}]",
                              depth=depth, om=w1, t_end=round(5 * t1, 4),
                              snapshot_interval=0), "--no-decomposition")
    # the same at ν = 1e-4: the Stokes layers' share of the frequency shift a tenth as large
    for depth, ns in ((0.5, (50, 100)), (0.25, (40, 100, 200))):
        w1 = omega1(depth)
        t1 = 2 * math.pi / w1
        for n in ns:
            name = f"fdn-d{depth}-L{n}"
            out[name] = (edit(fd, name=f'"{name}"', nu=1e-4, dx=1.0 / n, block_z=f"[0.0, {depth}]",
                              depth=depth, om=w1, t_end=round(5 * t1, 4),
                              snapshot_interval=0), "--no-decomposition")
    fs = read("sloshing_forced_sway.toml")
    w1 = omega1(0.5)
    t1 = 2 * math.pi / w1
    forced(out, fs, "fs", (0.6, 0.9, 1.0, 1.1, 1.4), t1)
    # forced roll about the bottom's centre (theta0 = 0.004), the same frequencies
    fr = read("sloshing_forced_roll.toml")
    forced(out, fr, "fr", (0.6, 0.9, 1.1, 1.4), t1)
    for n in (30, 50):
        name = f"fr-w1.0-L{n}-long"
        out[name] = (edit(fr, name=f'"{name}"', dx=1.0 / n, period=round(t1, 6),
                          ramp=round(2 * t1, 6), t_end=round(24 * t1, 4), snapshot_interval=0),
                     "--no-decomposition")
    br = read("sloshing_breaking.toml")
    for n in (50, 100, 200):
        name = f"br-L{n}"
        out[name] = (edit(br, name=f'"{name}"', dx=1.0 / n), "")
    # at resonance, long enough to reach the periodic state (the input per cycle = the loss)
    for n in (50,):
        name = f"fs-w1.0-L{n}-long"
        out[name] = (edit(fs, name=f'"{name}"', dx=1.0 / n, period=round(t1, 6),
                          ramp=round(2 * t1, 6), t_end=round(24 * t1, 4), snapshot_interval=0),
                     "--no-decomposition")
    tld = read("tld_sway.toml")
    for n in (30, 50, 100):
        name = f"tld-L{n}"
        out[name] = (edit(tld, name=f'"{name}"', dx=1.0 / n, snapshot_interval=0),
                     "--no-decomposition")
    return out


if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1].startswith("-"):
        sys.exit(__doc__)
    od = sys.argv[1]
    os.makedirs(od, exist_ok=True)
    for name, (text, opts) in runs().items():
        with open(os.path.join(od, name + ".toml"), "w") as f:
            f.write(text)
    print("\n".join(runs()))
