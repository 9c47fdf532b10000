"""Table II and Fig. 6 of the paper, redrawn with pandas and matplotlib from
dualctl's Monte Carlo study.

    python examples/python/montecarlo_pandas.py [TRIALS] [OUT.png]

TRIALS defaults to 40 (the paper: 500); the figure is written atomically
(temporary name, then renamed).
"""

import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import dualctl  # noqa: E402

trials = int(sys.argv[1]) if len(sys.argv) > 1 else 40
out = sys.argv[2] if len(sys.argv) > 2 else "fig6-boxplot.png"

mc = dualctl.montecarlo(trials=trials, progress=True)
df = mc.to_pandas()                                   # the rows of costs.csv

# Table II: median, IQR, mean and variance of the cost per controller.
order = ["EKF-HCE", "EKF-CAU", "EKF-DUA", "UT-HCE", "UT-CAU", "UT-DUA", "NTNA", "PTNA"]
g = df.groupby("controller")["cost"]
table = (
    g.agg(median="median", mean="mean", variance="var")
    .assign(IQR=g.quantile(0.75) - g.quantile(0.25))
    .reindex(order)[["median", "IQR", "mean", "variance"]]
)
print(f"Table II ({trials} trials), cost C(k_end) in m^2:")
print(table.to_string(float_format=lambda v: f"{v:.4g}"))
print("\ndualctl's own Table II (stats.json) agrees:")
print(mc.table)

# Fig. 6: box plot of the costs per controller (log scale).
fig, ax = plt.subplots(figsize=(8, 4))
data = [df.loc[df.controller == c, "cost"].replace(np.inf, np.nan).dropna() for c in order]
ax.boxplot(data, showfliers=True)
ax.set_xticks(range(1, len(order) + 1), order, rotation=30)
ax.set_yscale("log")
ax.set_ylabel("cost C(k_end) [m^2]")
ax.set_title(f"Fig. 6: costs over {trials} Monte Carlo trials")
fig.tight_layout()

d = os.path.dirname(os.path.abspath(out))
fd, tmp = tempfile.mkstemp(prefix=".fig6-", suffix=".png", dir=d)
os.close(fd)
try:
    fig.savefig(tmp, dpi=120)
    os.replace(tmp, out)
finally:
    if os.path.exists(tmp):
        os.remove(tmp)
print(f"-> {out}")
