"""Link, receiver and rig-safety settings (pydantic, frozen), loaded from sourced presets.

``hil/presets/link_<name>.yaml`` holds every value with its source; see
:func:`load_link_preset`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from scenarios.core.parameters import FrozenParams, ParameterError, load_sourced_yaml

PRESET_DIR = Path(__file__).with_name("presets")


class ReceiverConfig(FrozenParams):
    """E2E receiver state machine (see :mod:`hil.receiver`); counts in frames or cycles."""

    max_delta_counter: int = Field(ge=1, le=14)
    fault_after_bad_frames: int = Field(ge=1, le=1000)
    clear_after_good_frames: int = Field(ge=1, le=1000)
    valid_after_good_frames_at_start: int = Field(ge=1, le=1000)
    timeout_cycles: int = Field(ge=2, le=100000)

    @model_validator(mode="after")
    def _debounce_acts_before_the_timeout(self) -> ReceiverConfig:
        if self.fault_after_bad_frames >= self.timeout_cycles:
            raise ValueError(
                f"fault_after_bad_frames {self.fault_after_bad_frames} must be below timeout_cycles "
                f"{self.timeout_cycles} (one frame a cycle: N bad frames are N cycles without a good one, so a "
                "debounce at or above the timeout would never act)"
            )
        return self


class RigLimits(FrozenParams):
    """Command limits the rig enforces (and the host should enforce too)."""

    wheel_angle_limit_rad: float = Field(gt=0.0, le=0.8)
    wheel_rate_limit_rad_per_s: float = Field(gt=0.0)
    range_clear_after_good_frames: int = Field(ge=1, le=1000)


class FeedbackPlausibility(FrozenParams):
    """What the host accepts as a measured road-wheel angle (beyond it: the safe state)."""

    wheel_angle_limit_rad: float = Field(gt=0.0, le=0.8191)
    wheel_rate_limit_rad_per_s: float = Field(gt=0.0)


class LinkConfig(FrozenParams):
    """Everything both ends of the rig link need to agree on, plus each end's receiver."""

    cycle_time_s: float = Field(gt=0.0, le=0.1)
    heartbeat_period_cycles: int = Field(ge=1, le=10000)
    rx_budget_frames_per_cycle: int = Field(ge=2, le=10000)
    rx_read_limit_frames_per_cycle: int = Field(ge=2, le=100000)
    max_frame_age_s: float = Field(gt=0.0, le=10.0)
    rig_receiver: ReceiverConfig
    host_receiver: ReceiverConfig
    limits: RigLimits
    feedback_plausibility: FeedbackPlausibility
    rig_mode: Literal["hils_fc", "hils_nofc", "sils"]

    @model_validator(mode="after")
    def _cycle_matches_the_cascade(self) -> LinkConfig:
        from steering.experiments import mode_setup

        dt = mode_setup(self.rig_mode).control.sample_time_s
        if abs(self.cycle_time_s - dt) > 1e-12:
            raise ValueError(
                f"cycle_time_s {self.cycle_time_s} differs from the rig cascade's sample time {dt}"
                " (the rig ticks its inner loop once per link cycle)"
            )
        if self.rx_read_limit_frames_per_cycle < self.rx_budget_frames_per_cycle:
            raise ValueError("rx_read_limit_frames_per_cycle must be at least rx_budget_frames_per_cycle")
        if self.feedback_plausibility.wheel_angle_limit_rad < self.limits.wheel_angle_limit_rad:
            raise ValueError("feedback_plausibility.wheel_angle_limit_rad must be at least the commanded lock "
                             "limits.wheel_angle_limit_rad")
        return self


def list_link_presets() -> list[str]:
    return sorted(p.stem.removeprefix("link_") for p in PRESET_DIR.glob("link_*.yaml"))


def load_link_preset(name: str = "default") -> tuple[LinkConfig, dict[str, str]]:
    """Load ``hil/presets/link_<name>.yaml``; returns (config, sources per field)."""
    path = PRESET_DIR / f"link_{name}.yaml"
    if not path.is_file():
        raise ParameterError(f"link preset {name!r} not found (available: {', '.join(list_link_presets())})")
    return load_sourced_yaml(path, LinkConfig)


def with_overrides(cfg: LinkConfig, **changes) -> LinkConfig:
    """A validated copy of ``cfg`` with top-level fields replaced (tests, command line)."""
    from scenarios.core.parameters import validate_model

    return validate_model(LinkConfig, {**cfg.model_dump(), **changes}, "link")
