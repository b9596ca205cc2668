"""Static figures of the validation in the style of the paper's Figs. 7-10 and 13-20 (matplotlib)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MODE_STYLE = {
    "sils": ("SILS (model)", "tab:blue", "-"),
    "hils_nofc": ("HILS without FC (emulated rig)", "tab:red", "--"),
    "hils_fc": ("HILS with FC (emulated rig)", "tab:green", "-"),
    "hils_table3_nofc": ("HILS Table 3 reading without FC", "tab:gray", ":"),
    "hils_table3_fc": ("HILS Table 3 reading with FC", "tab:olive", ":"),
}


def _finish(fig, ax, title: str, path: Path) -> None:
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def tracking_figure(title: str, runs: dict[str, dict], path: Path, metrics: dict[str, str] | None = None,
                    paper: str | None = None) -> None:
    """Target and the wheel angle of every mode against time.

    ``metrics`` (mode -> text) is appended to each mode's legend entry; ``paper`` is the paper's
    reported result for this experiment (or a note that it gives only a curve), shown as a legend row.
    """
    fig, ax = plt.subplots(figsize=(9, 4.5))
    first = next(iter(runs.values()))
    ax.plot(first["time_s"], [math.degrees(v) for v in first["wheel_angle_ref_rad"]], "k:", lw=1.5, label="Target")
    for mode, traces in runs.items():
        label, colour, style = MODE_STYLE[mode]
        if metrics and mode in metrics:
            label = f"{label}: {metrics[mode]}"
        ax.plot(
            traces["time_s"],
            [math.degrees(v) for v in traces["wheel_angle_rad"]],
            style,
            color=colour,
            lw=1.1,
            label=label,
        )
    if paper:
        ax.plot([], [], " ", label=f"Paper: {paper}")
    ax.set_xlabel("Time, t [s]")
    ax.set_ylabel("Wheel angle [deg]")
    _finish(fig, ax, title, path)


def open_loop_figure(title: str, traces: dict, path: Path, row: dict) -> None:
    """The model's wheel angle for an imposed steering-wheel angle, with the paper's Table 2 values."""
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(
        traces["time_s"],
        [math.degrees(v) for v in traces["model"]],
        "k-",
        lw=1.1,
        label=f"Simulation (model): RMS {row['rms_wheel_angle_rad']:.4g} rad",
    )
    ax.plot([], [], " ", label=f"Paper Table 2: RMS actual {row['paper_rms_actual']:g}, sim {row['paper_rms_sim']:g} "
            f"(no unit given); model vs rig max error {row['paper_max_error_pct']} %, "
            f"RMS difference {row['paper_rms_difference_pct']} %")
    ax.plot([], [], " ", label="Paper's rig curve (Figs. 7-10) not published as data")
    ax.set_xlabel("Time, t [s]")
    ax.set_ylabel("Wheel angle [deg]")
    _finish(fig, ax, title, path)


def measured_figure(traces: dict, path: Path) -> None:
    """Measured and simulated wheel angle of a user's rig log."""
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(traces["time_s"], [math.degrees(v) for v in traces["measured"]], "tab:red", lw=1.5, label="Measured")
    ax.plot(traces["time_s"], [math.degrees(v) for v in traces["model"]], "k--", lw=1.1, label="Simulation (model)")
    ax.set_xlabel("Time, t [s]")
    ax.set_ylabel("Wheel angle [deg]")
    _finish(fig, ax, "Measured rig log against the model", path)


def convergence_figure(study: dict, path: Path) -> None:
    """Log-log error of the sub-stepped RK4 loop against the Radau reference."""
    steps = [study["substep_s"][k] for k in study["max_error_rad"]]
    errors = list(study["max_error_rad"].values())
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog(steps, errors, "o-", label=f"RK4 sub-steps (observed order {study['observed_order']:.2f})")
    ref = [errors[0] * (h / steps[0]) ** study["nominal_order"] for h in steps]
    ax.loglog(steps, ref, "k:", label=f"order {study['nominal_order']}")
    ax.set_xlabel("Sub-step h [s]")
    ax.set_ylabel("Max road-wheel angle error [rad]")
    _finish(fig, ax, "Convergence against scipy Radau", path)
