# yaml-language-server: $schema=../schema/sweep.schema.json
# Turret azimuth sweep of the flagship: where the FOMA helps, and how much, around the hull.
# foma sweep scenarios/library/sweeps/azimuth_sweep.yaml --out out/azimuth_sweep --workers 2
schema_version: 1
name: azimuth_sweep
description: >
  The flagship (8x8, 40 km/h, one 105 mm class round at t = 2 s) fired at 12 turret azimuths
  (0-330 deg) at 30 and 50 km/h; FOMA off (driver_only) against the fire-control feedforward
  (foma_ff). Figures: peak heading deviation over azimuth (polar), metrics over speed.
base: ../broadside_105mm_8x8.yaml
overrides:
  variants: [driver_only, foma_ff]
  duration_s: 6
parameters:
  - path: turret.azimuth_deg
    linspace: {start: 0, stop: 330, num: 12}
  - path: speed_km_h
    values: [30, 50]
