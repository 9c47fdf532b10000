"""Result files of the MuJoCo commands, each written to a temporary name and
renamed: summary.json, timeseries-<kind>.csv, seeds.csv, costs.csv,
report.md and fig9ab/fig9cd.png (Fig. 9 style). The Monte Carlo's
summary.csv, stats.json, figures and report.md are the CLI's, written by
``dualctl.write_montecarlo``."""

from __future__ import annotations

import csv
import io
import json
import math
import os
from typing import Any, Dict, List, Sequence

import numpy as np

from .mjcf import write_atomic
from .run import COLUMNS


def _clean(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, np.generic):
        return _clean(v.item())
    return v


def write_json(path: str, obj: Any) -> None:
    write_atomic(path, json.dumps(_clean(obj), indent=2) + "\n")


def write_rows(path: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow(["" if (isinstance(x, float) and math.isnan(x)) else x for x in r])
    write_atomic(path, buf.getvalue())


def write_timeseries(path: str, columns: Dict[str, np.ndarray]) -> None:
    n = len(columns["t"])
    rows = [[columns[c][i] for c in COLUMNS] for i in range(n)]
    write_rows(path, COLUMNS, rows)


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isinf(v):
            return "inf"
        return f"{v:.3e}" if (v != 0 and (abs(v) < 1e-2 or abs(v) >= 1e3)) else f"{v:.3f}"
    return str(v)


def md_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_fmt(x) for x in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


SUMMARY_HEADER = ("controller", "peak err [m, rad]", "t_peak [s]", "recover [s]",
                  "steady err [m, rad]", "cost [m², rad²]", "peak |tau| [N m]", "saturated [s]", "diverged",
                  "peak slip [m/s]", "slipping [s]", "first slip [s]")


def summary_rows(sums: List[Dict[str, Any]]) -> List[List[Any]]:
    """A row per run; the wheel slip's three (run.py's ``summarize``) last."""
    return [[s["controller"], s["peak_error"], s["peak_error_time"], s["recovery_time"],
             s["steady_state_error"], s["cost"], s["peak_applied_torque"], s["time_saturated"],
             s["diverged"], s["peak_slip_speed"], s["time_slipping"], s["first_slip_time"]] for s in sums]


def _png(fig, path: str) -> None:
    folder = os.path.dirname(os.path.abspath(path))
    tmp = os.path.join(folder, ".tmp-" + os.path.basename(path))
    fig.savefig(tmp, dpi=110, format="png")
    os.replace(tmp, path)


def fig9(path: str, runs: Dict[str, Any], labels: Dict[str, str], title: str, event_time: float) -> None:
    """Fig. 9 style: the path (x, y) against the reference, and ``||p_r - p||``
    over time, one line per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    first = next(iter(runs.values())).columns
    a.plot(first["x_ref"].astype(float), first["y_ref"].astype(float), "k--", lw=1, label="reference")
    for kind, r in runs.items():
        c = r.columns
        a.plot(c["x_true"].astype(float), c["y_true"].astype(float), lw=1, label=labels[kind])
        b.semilogy(c["t"].astype(float), np.maximum(c["pose_error"].astype(float), 1e-7), lw=1, label=labels[kind])
    if event_time > 0:
        b.axvline(event_time, color="grey", ls=":")
    a.set_xlabel("x [m]"); a.set_ylabel("y [m]"); a.axis("equal"); a.legend(fontsize=7)
    b.set_xlabel("t [s]"); b.set_ylabel("||p_r - p|| [m, rad]"); b.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    _png(fig, path)
    plt.close(fig)
