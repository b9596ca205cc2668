"""Parameters of the driver model and of the FOMA controllers: frozen models and sourced presets.

Bundled presets live in ``foma_control/presets`` (``driver_<name>.yaml``, ``foma_<name>.yaml``); every
value carries its source or the reason it was chosen (:func:`scenarios.core.parameters.load_sourced_yaml`).
A scenario names a preset and may override single values by dotted path (:func:`with_overrides`).
A preset name that ends in ``.yaml`` or ``.yml`` is a preset file instead (e.g. one written by
``foma tune``), absolute or relative to the scenario file (``relative_to``).
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, model_validator

from scenarios.core.parameters import (
    FrozenParams,
    ParameterError,
    load_sourced_yaml,
    mutable_dump,
    set_dotted,
    validate_model,
)

PRESET_DIR = Path(__file__).resolve().parent / "presets"
#: a preset name with one of these endings is a file path, not a bundled preset's name
PRESET_FILE_SUFFIXES = (".yaml", ".yml")


class DriverParams(FrozenParams):
    """Path-following driver: single-point preview (pure pursuit), reaction delay, neuromuscular lag.

    The steering law is ``delta = gain * (L_eff + K_us * u^2) * 2 * y_t / l^2`` (the road-wheel
    angle that puts the vehicle on the circle through the preview point, from the driver's internal
    steady-state model of the vehicle: effective wheelbase and understeer gradient), with ``y_t`` the
    lateral offset of the preview point in vehicle axes and ``l`` its distance.
    """

    period_s: float = Field(gt=0, le=0.1)
    preview_time_s: float = Field(gt=0, le=5.0)
    min_preview_distance_m: float = Field(gt=0, le=100.0)
    gain: float = Field(gt=0, le=5.0)
    reaction_delay_s: float = Field(ge=0, le=1.0)
    neuromuscular_time_constant_s: float = Field(gt=0, le=1.0)
    max_wheel_angle_rad: float = Field(gt=0, le=1.0)


class CorrectionLimits(FrozenParams):
    """Authority of the FOMA correction added to the driver's road-wheel angle."""

    angle_rad: float = Field(gt=0, le=0.5)
    rate_rad_s: float = Field(gt=0, le=10.0)


class ActuatorModelParams(FrozenParams):
    """The actuator models of the designs on the SIL actuator.

    The receding-horizon FOMA (``preview``), the feedforward plan and the LQR (with or without the plan) use the
    loaded model of ``loaded_model_order`` with the aligning-moment input
    (:func:`foma_control.actuator_model.identify_loaded_actuator`), fitted to steps and rate-limited
    ramps at ``identification_amplitudes_rad`` and a moment step of ``K_al * identification_step_rad``.
    The reference model and the PID use the first-order model ``1/(tau s + 1)``:

    ``sil``: ``identified`` fits tau to the SIL actuator's step response under the scenario vehicle's
    aligning stiffness before time zero (:mod:`foma_control.actuator_model`); ``fixed`` uses
    ``sil_time_constant_s``. ``ideal``: the commanded angle is applied at once (no actuator state).
    """

    sil_method: Literal["identified", "fixed"]
    sil_time_constant_s: float = Field(gt=0, le=2.0)
    identification_step_rad: float = Field(gt=0, le=0.1)
    identification_window_s: float = Field(gt=0, le=5.0)
    loaded_model_order: int = Field(ge=2, le=4)
    identification_amplitudes_rad: tuple[float, ...] = Field(min_length=1, max_length=6)


class PidGains(FrozenParams):
    """PID on heading (P, I; the D term is the measured yaw-rate error) plus P and I on the lateral path,
    and on the SIL actuator a P term on the road-wheel angle error.

    ``correction = -(k_r e_r + k_psi e_psi + k_psi_i int e_psi + k_y e_y + k_y_i int e_y + k_w e_w)``; the
    integrals are forward-Euler sums at the controller period, frozen while the output is limited. ``e_w``
    is the wheel angle against the reference model's actuator angle; ``k_w`` stiffens a steering that
    yields to the aligning moment (``foma_control/MODEL_NOTES.md``). It acts where the wheel angle is measured,
    on the SIL actuator and on the rig a SIL variant is run on; the ideal actuator's wheel is the command.
    """

    yaw_rate_gain_s: float = Field(ge=0, description="rad of wheel per rad/s of yaw-rate error")
    heading_gain: float = Field(ge=0, description="rad of wheel per rad of heading error")
    heading_integral_gain_per_s: float = Field(ge=0)
    lateral_gain_rad_per_m: float = Field(ge=0)
    lateral_integral_gain_rad_per_m_s: float = Field(ge=0)
    wheel_gain: float = Field(ge=0, le=10, description="rad of correction per rad of road-wheel angle error "
                              "(SIL actuator and rig; not the ideal actuator)")


class LqrWeights(FrozenParams):
    """Bryson's rule: each weight is 1/(acceptable maximum)^2 of its error state or of the input (the static
    LQR, :func:`foma_control.design.lqr_design`, and the compensator, :mod:`foma_control.output_feedback`,
    whose observer takes its noise from :class:`PreviewParams`: ``observer_*``, ``wheel_encoder_std_rad``)."""

    max_lateral_velocity_m_s: float = Field(gt=0)
    max_yaw_rate_rad_s: float = Field(gt=0)
    max_heading_rad: float = Field(gt=0)
    max_lateral_m: float = Field(gt=0)
    max_actuator_rad: float = Field(gt=0)
    max_correction_rad: float = Field(gt=0)


class FeedbackOnlyLqrWeights(LqrWeights):
    """The Bryson maxima of the feedback-only LQR on the SIL actuator (the compensator whose cost weighs the
    correction's step, :func:`foma_control.output_feedback.observer_lqr_design`): those of :class:`LqrWeights`
    and of the correction's step per FOMA tick [rad]."""

    max_correction_step_rad: float = Field(gt=0)


class FeedforwardParams(FrozenParams):
    """Fire-control feedforward: a corrective profile planned before the run on the linear model.

    The profile minimises the predicted yaw-rate, heading and lateral deviations (each divided by its
    scale, Bryson-style) plus the correction and its step per controller period, over the window from
    ``lead_s`` before the first shot to ``horizon_s`` after the last, through the closed loop with the
    variant's feedback, subject to the correction angle limit. The plan is armed by the announcement
    and confirmed by the first round's fired signal: without the signal at the announced time it is
    withdrawn (:func:`foma_control.feedforward.withdrawal_profile`); a round that fires up to
    ``confirm_window_s`` late recommits it, its shot part playing from the fired time.
    """

    feedback: Literal["pid", "lqr"]
    lead_s: float = Field(ge=0, le=5.0)
    horizon_s: float = Field(gt=0, le=20.0)
    yaw_rate_scale_rad_s: float = Field(gt=0)
    heading_scale_rad: float = Field(gt=0)
    lateral_scale_m: float = Field(gt=0)
    correction_scale_rad: float = Field(gt=0)
    correction_step_scale_rad: float = Field(gt=0)
    confirm_window_s: float = Field(ge=0, le=0.5)
    misfire_weight: float = Field(ge=0, le=100)


class PreviewParams(FrozenParams):
    """Receding-horizon FOMA (:mod:`foma_control.preview`): LQ preview weights and the observer's noise.

    Cost per tick: ``(e_r/s_r)^2 + (e_psi/s_psi)^2 + (e_y/s_y)^2 + (u/s_u)^2 + (du/s_du)^2`` over an
    infinite horizon, the announced recoil loads previewed from ``feedforward.lead_s`` before the first
    round. Observer: process noise of the loads (force, moment) and of the correction channel per
    tick, measurement noise of the sensors (the scenario's) and of the wheel encoder.
    ``waiting``: between the announced tick and the confirmation window's end without a fired signal,
    ``imminent`` keeps the round in the preview one tick ahead, ``withdrawn`` removes it.
    ``misfire_weight`` w: the cost of a misfire's errors relative to the shot's. Before the fired signal
    the states of the two outcomes agree, and after it each is controlled optimally (cost-to-go
    ``x'Px + 2x'g`` with the shot, ``x'Px`` without), so the expected cost is minimised by the preview
    term times ``1/(1 + w)`` until the round is confirmed (:mod:`foma_control.preview`).
    ``moment_bias_time_constant_s``, ``moment_bias_noise_nm``: the design model's unmodelled yaw moment,
    a state decaying with that time constant and driven by that process noise per tick
    (:func:`foma_control.preview.with_moment_bias`; this law's observer only).
    ``late_share``: the share of the prior on the first round's fire time spread evenly over the
    confirmation window after the announced tick (the rest at the announced tick); before the announced
    tick the preview term is its mean over that prior (:func:`foma_control.preview.prior_terms`).
    """

    yaw_rate_scale_rad_s: float = Field(gt=0)
    heading_scale_rad: float = Field(gt=0)
    lateral_scale_m: float = Field(gt=0)
    correction_scale_rad: float = Field(gt=0)
    correction_step_scale_rad: float = Field(gt=0)
    observer_force_n: float = Field(gt=0)
    observer_moment_nm: float = Field(gt=0)
    observer_correction_rad: float = Field(gt=0)
    wheel_encoder_std_rad: float = Field(gt=0)
    waiting: Literal["imminent", "withdrawn"]
    misfire_weight: float = Field(ge=0, le=100)
    late_share: float = Field(ge=0, lt=1)
    #: at most 1000 s: 200 000 FOMA ticks, beyond which the decay is below the bias pole's round-off
    moment_bias_time_constant_s: float = Field(gt=0, le=1000)
    #: at most 1 MN m per tick, five times the flagship 105 mm round's peak yaw moment (0.21 MN m): a larger
    #: number is a unit error, and from about 1e14 N m the Riccati solution loses the observer's stability
    moment_bias_noise_nm: float = Field(ge=0, le=1e6)


class FomaParams(FrozenParams):
    """The FOMA outer loop: period, limits, actuator model and the designs."""

    period_s: float = Field(gt=0, le=0.1)
    limits: CorrectionLimits
    actuator_model: ActuatorModelParams
    pid: PidGains
    lqr: LqrWeights
    lqr_feedback_only: FeedbackOnlyLqrWeights
    feedforward: FeedforwardParams
    preview: PreviewParams

    @model_validator(mode="after")
    def _late_share_needs_a_window(self):
        if self.preview.late_share > 0.0 and self.feedforward.confirm_window_s == 0.0:
            raise ValueError("preview.late_share: a late share needs feedforward.confirm_window_s > 0 (the window "
                             "the prior spreads the late rounds over)")
        return self


def _list(kind: str) -> list[str]:
    return sorted(p.stem.removeprefix(f"{kind}_") for p in PRESET_DIR.glob(f"{kind}_*.yaml"))


def preset_file(name: str, relative_to: Path | None) -> Path | None:
    """The file a preset name denotes (``None`` for a bundled preset's name); it need not exist."""
    if not name.endswith(PRESET_FILE_SUFFIXES):
        return None
    path = Path(name)
    return path if path.is_absolute() or relative_to is None else Path(relative_to) / path


def _path(kind: str, name: str, relative_to: Path | None = None) -> Path:
    file = preset_file(name, relative_to)
    if file is not None:
        if not file.is_file():
            where = f" (relative to {relative_to})" if relative_to is not None and not Path(name).is_absolute() else ""
            raise ParameterError(f"{kind} preset {name!r}: no such file{where}")
        return file
    known = _list(kind)
    if name not in known:
        close = difflib.get_close_matches(name, known, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ParameterError(f"{kind} preset {name!r}: unknown{hint}; available: {', '.join(known)}")
    return PRESET_DIR / f"{kind}_{name}.yaml"


def load_driver_preset(name: str, relative_to: Path | None = None) -> tuple[DriverParams, dict[str, str]]:
    """Driver preset ``foma_control/presets/driver_<name>.yaml`` or a preset file: (parameters, sources)."""
    return load_sourced_yaml(_path("driver", name, relative_to), DriverParams)


def load_foma_preset(name: str, relative_to: Path | None = None) -> tuple[FomaParams, dict[str, str]]:
    """FOMA preset ``foma_control/presets/foma_<name>.yaml`` or a preset file: (parameters, sources)."""
    return load_sourced_yaml(_path("foma", name, relative_to), FomaParams)


def with_overrides(params: FrozenParams, overrides: dict[str, Any], context: str) -> FrozenParams:
    """A re-validated copy with dotted fields replaced (an integer segment indexes a list: ``axles.0.x_m``);
    unknown paths and groups raise :class:`ParameterError` (:func:`scenarios.core.parameters.set_dotted`)."""
    data = mutable_dump(params)
    for dotted, value in overrides.items():
        set_dotted(data, dotted, value, prefix=f"{context}.")
    return validate_model(type(params), data, context)
