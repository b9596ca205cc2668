# yaml-language-server: $schema=../schema/sweep.schema.json
# Robustness of the flagship's FOMA to a plant that is not its design model, and to the fire control's timing.
# foma sweep scenarios/library/sweeps/robustness_8x8.yaml --out out/robustness_8x8 --workers 2
schema_version: 1
name: robustness_8x8
description: >
  The flagship (8x8, one 105 mm class round at t = 2 s, 6 s runs) with the controllers designed on the
  nominal 8x8_boxer_like while the plant varies: mass +-15 % (axle loads and tyre stiffness follow),
  yaw inertia +-20 %, tyre cornering stiffness +-20 % (PAC2002 LKY), speed 20-70 km/h, turret azimuth
  0-180 deg, the round 50 ms early to 50 ms late, and a misfire in a quarter of the runs; a Latin
  hypercube of 64 runs. Printed and in reductions.json: worst-case and median reductions per variant.
base: ../broadside_105mm_8x8.yaml
overrides:
  duration_s: 6
  controllers.design_vehicle.preset: 8x8_boxer_like
parameters:
  - path: vehicle.overrides.mass_kg
    low: 31280      # 36800 kg -15 %
    high: 42320     # +15 %
  - path: vehicle.overrides.yaw_inertia_kgm2
    low: 172800     # 2.16e5 kg m^2 -20 %
    high: 259200    # +20 %
  - path: vehicle.overrides.tyre.cornering_stiffness_scale
    low: 0.8
    high: 1.2
  - path: speed_km_h
    low: 20
    high: 70
  - path: turret.azimuth_deg
    low: 0
    high: 180
  - path: firing.events.0.fire_offset_s
    linspace: {start: -0.05, stop: 0.05, num: 11}   # whole milliseconds (the base step)
  - path: firing.events.0.misfire
    values: [false, false, false, true]
sampling: {method: lhs, samples: 64, seed: 20261217}
