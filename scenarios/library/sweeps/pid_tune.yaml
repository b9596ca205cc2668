# yaml-language-server: $schema=../schema/sweep.schema.json
# Tune the flagship's FOMA PID over four cases: broadside and quartering shots at 30 and 50 km/h.
# foma tune scenarios/library/sweeps/pid_tune.yaml --out out/tuned_pid.yaml --workers 2
# A scenario names the result by file, relative to the scenario file: controllers: {preset: out/tuned_pid.yaml}
schema_version: 1
name: pid_tune
description: >
  The flagship (8x8, one 105 mm class round, here at t = 1.5 s of a 5 s run) at turret azimuths
  90 deg (broadside) and 45 deg, at 30 and 50 km/h: the cases over which foma tune tunes the PID
  gains of the foma_pid variant (foma sweep runs the same cases with driver_only and foma_pid).
base: ../broadside_105mm_8x8.yaml
overrides:
  variants: [driver_only, foma_pid]
  duration_s: 5
  firing.events.0.time_s: 1.5
parameters:
  - path: turret.azimuth_deg
    values: [90, 45]
  - path: speed_km_h
    values: [30, 50]
tune:
  variant: foma_pid
  # the PID's non-zero gains, a quarter to four times the default preset's value (log scale);
  # the heading integral (0 in the preset) stays off
  parameters:
    - {path: pid.yaw_rate_gain_s, low: 0.0625, high: 1.0}
    - {path: pid.heading_gain, low: 0.3, high: 4.8}
    - {path: pid.lateral_gain_rad_per_m, low: 0.005, high: 0.08}
    - {path: pid.lateral_integral_gain_rad_per_m_s, low: 0.00125, high: 0.02}
  cost: {heading: 1.0, lateral: 1.0, yaw_rate: 1.0, road_path: 1.0, correction: 0.2, correction_rate: 0.0}
  method: nelder-mead
  maxiter: 30
  max_evaluations: 40
