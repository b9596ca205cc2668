"""Reductions against ``driver_only`` over a sweep's runs: worst case and median per variant and metric.

A run's reduction of a metric is ``1 - variant / driver_only`` (positive: the FOMA helps). It is
taken only where the driver-only value is a real effect: at least :data:`BASELINE_FLOOR_SHARE` of
the median driver-only value over the sweep's fired runs. Where it is smaller (a round fired along
the hull's axis, a misfire) a ratio says nothing and the run is summarised by what the variant adds
to the driver's value instead (``excess``, in the metric's unit). Runs whose first round misfires
(``firing.events.0.misfire`` true) are reported apart: the variant's value as a share of the median
driver-only effect of the fired runs, the misfire's cost relative to a real shot.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

BASELINE = "driver_only"
MISFIRE_PATH = "firing.events.0.misfire"
#: (metric, label, display scale, display unit) of the headline reductions
HEADLINE_METRICS: tuple[tuple[str, str, float, str], ...] = (
    ("peak_heading_dev_rad", "peak heading deviation", 180.0 / math.pi, "deg"),
    ("peak_yaw_rate_dev_rad_s", "peak yaw-rate deviation", 180.0 / math.pi, "deg/s"),
    ("peak_path_error_m", "peak road-path error", 1.0, "m"),
)
#: a driver-only value below this share of the sweep's median is no baseline for a ratio: at 10 % the
#: sensor noise and the manoeuvre's own error (a few percent of a broadside shot's effect) are
#: already a large part of it
BASELINE_FLOOR_SHARE = 0.1


def column_values(rows: list[dict[str, Any]], key: str) -> np.ndarray:
    """Column ``key`` of the table rows as floats (NaN where a row has none)."""
    return np.array([np.nan if r.get(key) is None else float(r[key]) for r in rows], dtype=float)


def _stats(x: np.ndarray) -> dict[str, float | int]:
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"runs": 0}
    return {"runs": int(x.size), "min": float(x.min()), "median": float(np.median(x)), "max": float(x.max())}


def _finished(rows: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], np.ndarray]:
    """The rows of the runs that finished, and which of them misfired."""
    ok = [r for r in rows if r.get("error") is None]
    return ok, np.array([bool(r.get(MISFIRE_PATH)) for r in ok], dtype=bool)


def _with_effect(base: np.ndarray, misfire: np.ndarray, typical: float) -> np.ndarray:
    """The fired runs whose driver-only value is a baseline for a ratio (:data:`BASELINE_FLOOR_SHARE`)."""
    return ~misfire & (base >= BASELINE_FLOOR_SHARE * typical)


def reduction_table(rows: list[dict[str, Any]], variants: list[str]) -> dict[str, Any]:
    """Per variant and headline metric: reduction statistics (fractions; ``min`` is the worst case) over the
    runs with a real driver-only effect, the excess over driver-only of the others (metric unit; ``max`` is
    the worst), and the misfire runs' value as a share of the median shot effect (``max`` is the worst)."""
    ok, misfire = _finished(rows)
    out: dict[str, Any] = {"runs": len(ok), "misfire_runs": int(misfire.sum()), "metrics": {}}
    if BASELINE not in variants or not ok:
        return out
    for metric, label, scale, unit in HEADLINE_METRICS:
        base = column_values(ok, f"{BASELINE}.{metric}")
        if not np.isfinite(base).any():
            continue
        fired = base[~misfire & np.isfinite(base)]
        typical = float(np.median(fired)) if fired.size else math.nan
        real = _with_effect(base, misfire, typical)
        small = ~misfire & ~real
        entry: dict[str, Any] = {"label": label, "unit": unit, "scale": scale,
                                 "median_driver_only": typical, "runs_with_effect": int(real.sum()), "variants": {}}
        for v in variants:
            if v == BASELINE:
                continue
            val = column_values(ok, f"{v}.{metric}")
            entry["variants"][v] = {
                "reduction": _stats(1.0 - val[real] / base[real]),
                "excess_where_small": _stats(val[small] - base[small]),
                "misfire_share_of_shot": (_stats(val[misfire] / typical) if misfire.any() and typical > 0
                                          else {"runs": 0}),
            }
        out["metrics"][metric] = entry
    return out


def format_reduction_table(table: dict[str, Any]) -> list[str]:
    """Console lines: worst and median reduction per variant and metric, then the misfire cost."""
    lines: list[str] = []
    metrics = table.get("metrics", {})
    if not metrics:
        return lines
    lines.append(f"reduction against {BASELINE} over {table['runs']} run(s) (worst / median; runs with a "
                 f"driver-only effect of at least {BASELINE_FLOOR_SHARE:.0%} of the median):")
    variants = next(iter(metrics.values()))["variants"]
    head = "  variant          " + "".join(f"{m['label']:>30}" for m in metrics.values())
    lines.append(head)
    for v in variants:
        cells = []
        for m in metrics.values():
            s = m["variants"][v]["reduction"]
            cells.append(f"{_pct(s, 'min')} / {_pct(s, 'median')}".rjust(30))
        lines.append(f"  {v:<16} " + "".join(cells))
    if table.get("misfire_runs"):
        h = metrics.get("peak_heading_dev_rad")
        if h is not None:
            lines.append(f"misfire runs ({table['misfire_runs']}): peak heading deviation as a share of the median "
                         f"driver-only shot effect ({math.degrees(h['median_driver_only']):.3f} deg), worst / median:")
            for v, e in h["variants"].items():
                s = e["misfire_share_of_shot"]
                if s.get("runs"):
                    lines.append(f"  {v:<16} {100 * s['max']:6.1f} % / {100 * s['median']:6.1f} %")
    return lines


def _pct(stats: dict[str, Any], key: str) -> str:
    return f"{100 * stats[key]:6.1f} %" if stats.get("runs") else "     n/a"


def reduction_figure(plt, rows: list[dict[str, Any]], variants: list[str], table: dict[str, Any]):
    """Per headline metric of ``table`` (:func:`reduction_table` of ``rows``), every run's reduction (%) per
    variant as points over a box (worst case visible); None without metrics."""
    from scenarios.outputs.runfolder import variant_colour_mpl

    metrics = table["metrics"]
    if not metrics:
        return None
    ok, misfire = _finished(rows)
    others = [v for v in variants if v != BASELINE]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 4.2), squeeze=False)
    for ax, (metric, m) in zip(axes[0], metrics.items(), strict=True):
        base = column_values(ok, f"{BASELINE}.{metric}")
        real = _with_effect(base, misfire, m["median_driver_only"])
        data = [100.0 * (1.0 - column_values(ok, f"{v}.{metric}")[real] / base[real]) for v in others]
        ax.boxplot(data, showfliers=False)
        rng = np.random.default_rng(0)
        for i, (v, d) in enumerate(zip(others, data, strict=True)):
            ax.plot(i + 1 + rng.uniform(-0.15, 0.15, d.size), d, "o", ms=3, alpha=0.6,
                    color=variant_colour_mpl(v, variants))
        ax.set_xticks(range(1, len(others) + 1), others, rotation=30, ha="right", fontsize=8)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_ylabel(f"reduction of {m['label']} (%)")
        ax.set_title(f"{m['label']} ({m['runs_with_effect']} runs)", fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(f"reduction against {BASELINE} per run (higher is better; 0 = the driver alone)", fontsize=10)
    fig.tight_layout()
    return fig
