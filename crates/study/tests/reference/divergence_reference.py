#!/usr/bin/env python3
"""Reference values for the Table II analysis of a study with diverged runs.

The convention (issue 12): a diverged run's cost is +inf. Order statistics
(median, quartiles) and the Kruskal-Wallis ranks count it as the worst cost;
the mean, the variance, the moments of ln C, Levene, Welch and Games-Howell
use only the runs that did not diverge. Every value here comes from numpy,
scipy and pingouin, never from the Rust code under test.

Usage (from the repository root)::

    python3 -m venv /tmp/statsvenv
    /tmp/statsvenv/bin/pip install numpy scipy pingouin pandas
    /tmp/statsvenv/bin/python crates/study/tests/reference/divergence_reference.py

The committed JSON was made with Python 3.11, numpy 2.4, scipy 1.17.1 and
pingouin 0.7.0. JSON has no infinity: a diverged run is written as null.
"""

import json
import math

import numpy as np
import pandas as pd
import pingouin as pg
from scipy import stats

NAMES = ["EKF-HCE", "EKF-CAU", "EKF-DUA", "UT-HCE", "UT-CAU", "UT-DUA"]
rng = np.random.default_rng(20261215)
n = 15
groups = []
# Log-normal costs; HCE diverges in most trials (more than half: its median
# and upper quartile fall on diverged runs), cautious once, dual never.
diverged = {"EKF-HCE": 9, "EKF-CAU": 1, "EKF-DUA": 0, "UT-HCE": 4, "UT-CAU": 2, "UT-DUA": 0}
for i, name in enumerate(NAMES):
    c = np.round(np.exp(rng.normal(-3.0 + 0.3 * i, 0.8, n)), 6)
    c[: diverged[name]] = np.inf
    rng.shuffle(c)
    groups.append(c)

finite_logs = [np.log(g[np.isfinite(g)]) for g in groups]
out = {"tools": {"numpy": np.__version__, "scipy": __import__("scipy").__version__, "pingouin": pg.__version__},
       "groups": {name: [None if math.isinf(v) else float(v) for v in g] for name, g in zip(NAMES, groups)}}
def inf_or(v):
    """None (= +inf) for a quantile on diverged runs. numpy interpolates
    inf - inf to nan where both order statistics are diverged runs; under
    the convention that quantile is +inf."""
    return None if (math.isinf(v) or math.isnan(v)) else float(v)


per = {}
for name, g, lg in zip(NAMES, groups, finite_logs):
    f = g[np.isfinite(g)]
    q = np.quantile(g, [0.25, 0.5, 0.75], method="weibull")  # R type 6
    med = float(np.median(g))
    per[name] = {
        "n": int(g.size),
        "n_diverged": int(np.sum(~np.isfinite(g))),
        "median": inf_or(med),
        "q1": inf_or(q[0]),
        "q3": inf_or(q[2]),
        "mean": float(np.mean(f)),
        "variance": float(np.var(f, ddof=1)),
        "log_mean": float(np.mean(lg)),
        "log_sd": float(np.std(lg, ddof=1)),
    }
out["controllers"] = per
h, p = stats.kruskal(*groups)
out["kruskal_wallis"] = {"statistic": float(h), "p": float(p)}
w, p = stats.levene(*finite_logs, center="mean")
out["levene"] = {"statistic": float(w), "p": float(p)}
df = pd.DataFrame({"g": np.concatenate([[nm] * len(l) for nm, l in zip(NAMES, finite_logs)]),
                   "y": np.concatenate(finite_logs)})
wa = pg.welch_anova(data=df, dv="y", between="g")
out["welch"] = {"statistic": float(wa["F"].iloc[0]), "df2": float(wa["ddof2"].iloc[0]), "p": float(wa["p_unc"].iloc[0] if "p_unc" in wa else wa["p-unc"].iloc[0])}
gh = pg.pairwise_gameshowell(data=df, dv="y", between="g")
out["games_howell"] = [
    {"a": r["A"], "b": r["B"], "p": float(r["pval"])} for _, r in gh.iterrows()
]
path = "crates/study/tests/data/divergence_reference.json"
with open(path, "w") as fh:
    json.dump(out, fh, indent=1)
    fh.write("\n")
print("wrote", path)
