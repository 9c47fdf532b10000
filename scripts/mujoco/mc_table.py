"""Issue 16: Monte Carlo runs side by side from their costs.csv (the MuJoCo
command's and `dualctl montecarlo`'s have the same columns): per controller
median, IQR, mean of C and mean ln C (with its standard error) and diverged
runs, then the paper's claims on mean ln C with Welch's t (docs/mujoco.md).

    python3 scripts/mujoco/mc_table.py MuJoCo=runs/mc200 ideal=runs/ideal200
"""
import csv
import math
import sys

import numpy as np

runs = [a.split("=", 1) for a in sys.argv[1:]]
data = {}
for name, d in runs:
    rows = list(csv.DictReader(open(f"{d}/costs.csv")))
    per = {}
    for r in rows:
        per.setdefault(r["controller"], []).append(float(r["cost"]) if r["cost"] not in ("", "inf") else math.inf)
    data[name] = per
ctrls = list(next(iter(data.values())))
print("| controller | " + " | ".join(f"{n}: median C / IQR / mean C / mean ln C ± se / diverged" for n, _ in runs) + " |")
print("|---|" + "---|" * len(runs))
for c in ctrls:
    cells = []
    for n, _ in runs:
        x = np.array(data[n][c])
        fin = x[np.isfinite(x)]
        lc = np.log(fin)
        q1, q3 = np.percentile(fin, [25, 75])
        cells.append(f"{np.median(fin):.3g} / {q3 - q1:.3g} / {fin.mean():.3g} / {lc.mean():.2f} ± {lc.std(ddof=1) / math.sqrt(len(lc)):.2f} / {len(x) - len(fin)}")
    print(f"| {c} | " + " | ".join(cells) + " |")


def welch(a, b):
    a, b = np.log(a[np.isfinite(a)]), np.log(b[np.isfinite(b)])
    se = math.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    return a.mean() - b.mean(), (a.mean() - b.mean()) / se


print()
pairs = [("UT-DUA", "EKF-DUA"), ("UT-CAU", "EKF-CAU"), ("UT-HCE", "EKF-HCE"), ("UT-DUA", "UT-CAU"),
         ("UT-DUA", "UT-HCE"), ("EKF-DUA", "EKF-CAU"), ("EKF-DUA", "EKF-HCE"), ("EKF-DUA", "NTNA"), ("UT-DUA", "NTNA")]
print("| mean ln C difference (Welch t) | " + " | ".join(n for n, _ in runs) + " |")
print("|---|" + "---|" * len(runs))
for a, b in pairs:
    cells = []
    for n, _ in runs:
        d, t = welch(np.array(data[n][a]), np.array(data[n][b]))
        cells.append(f"{d:+.2f} (t = {t:+.1f})")
    print(f"| {a} − {b} | " + " | ".join(cells) + " |")
