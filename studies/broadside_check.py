"""Broadside 105 mm shot on ``8x8_boxer_like`` at 40 km/h, no driver, no FOMA (steer angle 0).

Run ``python -m studies.broadside_check`` to print the peak yaw rate, the heading change and the
lateral drift 5 s after the shot, for the parametric pulse and for the recoil-mechanism force
history. DESIGN.md section 5 gives the rough figures about 2.3 deg/s, about 1 deg, about 1 m.

Scenario values (assumed, stated here because this is a check, not a preset): trunnion 0.5 m
ahead of the CG on the centre line (DESIGN.md section 5) and 0.9 m above it (turret roof of a
2.4 m high hull over a 1.5 m CG), azimuth +90 deg (gun to the left), elevation 0, shot at 0.5 s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import firing
from vehicle import model
from vehicle.params import VehicleParams, load_preset

SPEED_MPS = 40.0 / 3.6
SHOT_TIME_S = 0.5
WINDOW_S = 5.0
STEP_S = 1e-3
TRUNNION_FORWARD_OF_CG_M = 0.5
TRUNNION_ABOVE_CG_M = 0.9


@dataclass(frozen=True)
class BroadsideFigures:
    """Response figures (human units for the report) of one broadside shot."""

    recoil_model: str
    peak_yaw_rate_deg_s: float
    time_of_peak_after_shot_s: float
    heading_change_deg: float
    lateral_drift_m: float
    peak_roll_deg: float


def broadside(params: VehicleParams | None = None, recoil_model: str = "pulse",
              azimuth_rad: float = np.pi / 2) -> BroadsideFigures:
    """Simulate the shot (RK4, 1 ms, inputs at the stage times) and return the figures.

    ``recoil_model``: ``"pulse"`` (catalogue trapezoid) or ``"mechanism"`` (recoil-mechanism ODE).
    Heading change and drift are taken ``WINDOW_S`` after the shot; drift is the world Y offset
    from the initial straight line.
    """
    params = load_preset("8x8_boxer_like") if params is None else params
    p = params.numeric()
    gun = firing.load_gun("105mm_class")
    if recoil_model == "pulse":
        recoil = firing.pulse_recoil(gun, shot_times_s=(SHOT_TIME_S,))
    elif recoil_model == "mechanism":
        recoil, _ = firing.mechanism_recoil(gun, shot_times_s=(SHOT_TIME_S,))
    else:
        raise ValueError(f"recoil_model: expected 'pulse' or 'mechanism', got {recoil_model!r}")
    geo = firing.geometry(ring_centre_x_m=TRUNNION_FORWARD_OF_CG_M, ring_centre_y_m=0.0,
                          ring_centre_z_m=TRUNNION_ABOVE_CG_M, trunnion_forward_m=0.0, trunnion_height_m=0.0)
    turret = firing.fixed_turret(geo, azimuth_rad, 0.0)
    u = np.zeros(model.N_INPUTS)

    def inputs(t, x):
        loads = firing.firing_loads(t, x[model.HEADING], recoil, turret)
        u[model.DISTURBANCE_FX] = loads[firing.loadpath.FX]
        u[model.DISTURBANCE_FY] = loads[firing.loadpath.FY]
        u[model.DISTURBANCE_MX] = loads[firing.loadpath.MX]
        u[model.DISTURBANCE_MZ] = loads[firing.loadpath.MZ]
        return u.copy()

    ts, xs, _ = model.simulate(p, model.initial_state(SPEED_MPS), SHOT_TIME_S + WINDOW_S, STEP_S, inputs)
    r = xs[:, model.YAW_RATE]
    k = int(np.argmax(np.abs(r)))
    return BroadsideFigures(
        recoil_model=recoil_model,
        peak_yaw_rate_deg_s=float(np.degrees(r[k])),
        time_of_peak_after_shot_s=float(ts[k] - SHOT_TIME_S),
        heading_change_deg=float(np.degrees(xs[-1, model.HEADING])),
        lateral_drift_m=float(xs[-1, model.WORLD_Y]),
        peak_roll_deg=float(np.degrees(np.max(np.abs(xs[:, model.ROLL_ANGLE])))),
    )


def main() -> None:
    """Print the figures for both recoil models."""
    print("105 mm broadside (azimuth +90 deg, gun left) on 8x8_boxer_like at 40 km/h, steer 0, "
          f"window {WINDOW_S:g} s after the shot")
    for name in ("pulse", "mechanism"):
        f = broadside(recoil_model=name)
        print(f"  {name:9s}: peak yaw rate {f.peak_yaw_rate_deg_s:+.2f} deg/s "
              f"at +{f.time_of_peak_after_shot_s * 1e3:.0f} ms, "
              f"heading change {f.heading_change_deg:+.2f} deg, lateral drift {f.lateral_drift_m:+.2f} m, "
              f"peak roll {f.peak_roll_deg:.2f} deg")


if __name__ == "__main__":
    main()
