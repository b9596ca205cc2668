"""The paper's experiments reproduced and compared with its numbers (``foma validate``).

:func:`build_validation` computes the document and writes one PNG per experiment into a folder;
:func:`format_report` prints it. The command (output folder, measured logs) is
:mod:`scenarios.apps.validate`.
"""

from __future__ import annotations

from pathlib import Path

from steering import figures
from steering.convergence import convergence_study
from steering.experiments import MODES, PAPER_CASES, Step, case_metrics, mode_setup, no_step, rail_share, run_case
from steering.open_loop import run_open_loop_validation
from steering.tuning import ziegler_nichols

# paper section 4.2, HILS with friction compensation: (t10, t90, overshoot %, dead time up to)
PAPER_STEPS = {4.5: (3.07, 3.45, 11.3, 0.08), 9.0: (3.05, 3.48, 10.2, 0.08)}
# what the paper reports for the periodic cases (section 4.2): curves only, no numbers
PAPER_CURVES = {
    "sine": "curve only (Figs. 13-14): both follow; without FC a minor phase shift",
    "square": "curve only (Figs. 15-16): without FC overshoot at the edges, delay up to 0.4 s; reduced with FC",
    "sawtooth": "curve only (Figs. 17-18): without FC a deviation mid-period; reduced with FC",
}


def paper_result(case) -> str:
    """The paper's reported result for ``case`` as one line (its numbers, or that it gives a curve)."""
    if case.kind == "step":
        t10, t90, overshoot, dead = PAPER_STEPS[case.amplitude_deg]
        fig = 19 if case.amplitude_deg == 4.5 else 20
        return f"HILS with FC rise {t90 - t10:.2f} s, overshoot {overshoot} %, dead time <= {dead} s (Fig. {fig})"
    return PAPER_CURVES[case.kind]


def _legend_metrics(case, row: dict) -> str:
    if case.kind == "step":
        return (f"rise {_fmt(row['rise_time_10_90_s'], 2)} s, overshoot {_fmt(row['overshoot_pct'], 1)} %, "
                f"dead {_fmt(row['dead_time_s'], 3)} s")
    return f"RMS error {row['rms_error_pct']:.1f} %, amplitude {row['amplitude_error_pct']:+.1f} %"


def _case_label(case) -> str:
    return f"step_{case.amplitude_deg:g}deg" if case.kind == "step" else f"{case.kind}_{case.freq_hz:g}hz"


def _fmt(value, digits: int = 3) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "NO"
    return f"{value:.{digits}f}"


def step_count() -> int:
    """Steps that :func:`build_validation` reports: one per tracking case, open loop, convergence, tuning."""
    return len(PAPER_CASES) + 3


def run_tracking_validation(figure_dir: Path | None, step: Step = no_step) -> list[dict]:
    """Every paper case in every mode; one figure per case when ``figure_dir`` is given."""
    rows = []
    setups = {mode: mode_setup(mode) for mode in MODES}
    for case in PAPER_CASES:
        with step(f"tracking {_case_label(case)}"):
            rows.extend(_tracking_case(case, setups, figure_dir))
    return rows


def _tracking_case(case, setups: dict, figure_dir: Path | None) -> list[dict]:
    rows = []
    runs = {mode: run_case(setups[mode], case) for mode in MODES}
    legend = {}
    for mode, traces in runs.items():
        row = {"mode": mode, "signal": case.kind, "freq_hz": case.freq_hz, "amplitude_deg": case.amplitude_deg}
        row.update(case_metrics(case, traces))
        row["rail_share_pct"] = 100.0 * rail_share(setups[mode], traces)
        if case.kind == "step" and mode == "hils_fc":
            t10, t90, overshoot, dead = PAPER_STEPS[case.amplitude_deg]
            row["paper"] = {
                "rise_time_10_90_s": round(t90 - t10, 3),
                "overshoot_pct": overshoot,
                "dead_time_s_max": dead,
            }
        legend[mode] = _legend_metrics(case, row)
        rows.append(row)
    if figure_dir is not None:
        title = f"Wheel angle, {case.kind} input" + (
            f" at {case.freq_hz:g} Hz" if case.freq_hz else f" of {case.amplitude_deg:g} deg"
        )
        figures.tracking_figure(title, runs, figure_dir / f"tracking_{_case_label(case)}.png", legend,
                                paper_result(case))
    return rows


def build_validation(figure_dir: Path | None, step: Step = no_step) -> dict:
    """The whole validation document (and figures into ``figure_dir`` when given).

    ``step`` is entered around each of the :func:`step_count` steps, with its name (progress).
    """
    tracking = run_tracking_validation(figure_dir, step)
    with step("open loop"):
        open_loop, open_traces = run_open_loop_validation()
        if figure_dir is not None:
            for row in open_loop:
                name = row["maneuver"]
                figures.open_loop_figure(f"Wheel angle, {name.replace('_', ' ')}", open_traces[name],
                                         figure_dir / f"open_loop_{name}.png", row)
    with step("convergence study"):
        convergence = convergence_study()
        if figure_dir is not None:
            figures.convergence_figure(convergence, figure_dir / "convergence.png")
    sils = mode_setup("sils").plant
    with step("Ziegler-Nichols tuning"):
        zn = ziegler_nichols(sils).as_dict()
    step90 = next(r for r in open_loop if r["maneuver"] == "step_steer_90")
    return {
        "tracking": tracking,
        "open_loop": open_loop,
        "convergence": convergence,
        "steering_ratio": {
            "static_column_to_wheel": sils.overall_steering_ratio,
            "step_steer_90_deg_wheel_angle_deg": step90["steady_wheel_angle_deg"],
            "step_steer_90_deg_peak_wheel_angle_deg": step90["peak_wheel_angle_deg"],
            "step_steer_90_ratio": step90["steering_ratio"],
            "paper": "90 deg at the steering wheel gives about 4 deg at the road wheel (Fig. 9)",
        },
        "ziegler_nichols": zn,
    }


def format_report(doc: dict) -> str:
    """Human-readable tables: ours beside the paper's wherever the paper gives a number."""
    lines = ["Tracking (paper section 4.2): errors in % of the target peak; rail % = share of ticks at the supply"]
    lines.append(
        f"{'mode':16} {'signal':9} {'f Hz':>5} {'amp':>4} {'stable':>6} {'rms%':>7} {'ampl%':>7} {'delay s':>7} "
        f"{'rise s':>7} {'os %':>6} {'dead s':>6} {'rail%':>6}  paper (HILS with FC)"
    )
    for r in doc["tracking"]:
        paper = r.get("paper")
        paper_txt = (
            f"rise {paper['rise_time_10_90_s']:.2f} s, os {paper['overshoot_pct']} %, "
            f"dead <= {paper['dead_time_s_max']} s"
            if paper
            else ("curve only" if r["mode"] == "hils_fc" else "")
        )
        lines.append(
            f"{r['mode']:16} {r['signal']:9} {_fmt(r['freq_hz'], 1):>5} {r['amplitude_deg']:>4.1f} "
            f"{_fmt(r['stable']):>6} "
            f"{_fmt(r['rms_error_pct'], 1):>7} {_fmt(r['amplitude_error_pct'], 1):>7} {_fmt(r['delay_s']):>7} "
            f"{_fmt(r['rise_time_10_90_s']):>7} {_fmt(r['overshoot_pct'], 1):>6} {_fmt(r['dead_time_s']):>6} "
            f"{_fmt(r['rail_share_pct'], 1):>6}  {paper_txt}"
        )
    lines.append("")
    lines.append(
        "Open loop (paper section 3.3): the model's RMS wheel angle beside Table 2 (RMS of the paper's rig and "
        "model, no unit given; read as rad)"
    )
    lines.append(
        f"{'manoeuvre':20} {'sw deg':>7} {'wheel deg':>9} {'ratio':>6} {'rms':>8} {'paper rig':>9} {'paper sim':>9} "
        f"{'diff %':>7}  paper model vs rig: max err %, rms diff %"
    )
    for r in doc["open_loop"]:
        lines.append(
            f"{r['maneuver']:20} {r['peak_steering_wheel_deg']:>7.1f} {r['peak_wheel_angle_deg']:>9.2f} "
            f"{r['steering_ratio']:>6.1f} {r['rms_wheel_angle_rad']:>8.4f} {r['paper_rms_actual']:>9g} "
            f"{r['paper_rms_sim']:>9g} {r['rms_difference_vs_paper_actual_pct']:>7.1f}  "
            f"{r['paper_max_error_pct']}, {r['paper_rms_difference_pct']}"
        )
    lines.append(
        "  (the paper's histories and rig data are not published: the manoeuvres are reconstructed from Figs. 7-10, "
        "so the difference measures the reconstruction too)"
    )
    c = doc["convergence"]
    lines.append("")
    lines.append(
        f"Convergence: observed order {c['observed_order']:.2f} (nominal {c['nominal_order']}), "
        f"error at the default {c['default_substeps']} sub-steps {c['error_at_default_step_rad']:.2e} rad; "
        f"reference {c['reference']}"
    )
    zn = doc["ziegler_nichols"]
    lines.append(
        f"Ziegler-Nichols on the linearised model: inner K_u {zn['inner']['gain']:.1f} V/rad, "
        f"T_u {zn['inner']['period_s']:.4f} s; outer K_u {zn['outer']['gain']:.1f}, "
        f"T_u {zn['outer']['period_s']:.4f} s (paper Table 3 SILS: inner P 9.5, outer P 33)"
    )
    sr = doc["steering_ratio"]
    lines.append(
        f"Steering ratio: static {sr['static_column_to_wheel']:.2f}:1; 90 deg step steer gives "
        f"{sr['step_steer_90_deg_wheel_angle_deg']:.3f} deg steady at the road wheel "
        f"({sr['step_steer_90_ratio']:.1f}:1; "
        f"overshoot peak {sr['step_steer_90_deg_peak_wheel_angle_deg']:.2f} deg; paper: about 4 deg)"
    )
    return "\n".join(lines)
