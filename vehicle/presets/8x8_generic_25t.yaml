description: >
  Generic 25 t 8x8 (Stryker / LAV III class upper end), scaled from 8x8_boxer_like: lengths by
  (25/36.8)^(1/3) = 0.879, yaw inertia by mass times length squared.
name: {value: 8x8_generic_25t, source: "preset name"}
mass_kg: {value: 25000, source: "assumed: generic 25 t 8x8 (DESIGN.md section 4 suggests it)"}
yaw_inertia_kgm2: {value: 1.134e5, source: "derived: 2.16e5 x (25/36.8) x 0.879^2 (scaled from 8x8_boxer_like)"}
cg_height_m: {value: 1.4, source: "assumed: a little below the Boxer-like 1.5 m (lower hull)"}
ackermann_turn_centre_x_m: {value: -1.715, source: "assumed: turn-centre line midway between the third and fourth axles (3.715 m behind the front axle), as in many 8x8s with the front two axles steered"}
axles:
  - x_m: {value: 2.00, source: "assumed: axles at 0, -1.36, -3.03, -4.40 m (Boxer-like x 0.879), CG 2.00 m behind the front axle, 0.20 m ahead of the axle centroid for mild understeer"}
    cornering_stiffness_n_per_rad: {value: 5.966e5, source: "derived: Magic Formula axle slope at the static load 70.9 kN"}
    steer_ratio: {value: 1.0, source: "actuated axle"}
    track_m: {value: 2.30, source: "assumed: 2.72 m overall width of the Stryker class (DESIGN.md section 4) less tyre width"}
    roll_stiffness_nm_per_rad: {value: 6.5e5, source: "assumed: 2.6e6 N m/rad in total gives a roll gradient of about 5 deg/g"}
    roll_damping_nms_per_rad: {value: 6.0e4, source: "assumed: roll damping ratio about 0.4"}
  - x_m: {value: 0.64, source: "assumed: see the front axle"}
    cornering_stiffness_n_per_rad: {value: 5.648e5, source: "derived: Magic Formula axle slope at the static load 65.0 kN"}
    ackermann: {value: true, source: "front two axles steered (Stryker / LAV III, DESIGN.md section 4), Ackermann-consistent ratio"}
    track_m: {value: 2.30, source: "assumed: see the front axle"}
    roll_stiffness_nm_per_rad: {value: 6.5e5, source: "assumed: see the front axle"}
    roll_damping_nms_per_rad: {value: 6.0e4, source: "assumed: see the front axle"}
  - x_m: {value: -1.03, source: "assumed: see the front axle"}
    cornering_stiffness_n_per_rad: {value: 5.206e5, source: "derived: Magic Formula axle slope at the static load 57.7 kN"}
    steer_ratio: {value: 0.0, source: "not steered"}
    track_m: {value: 2.30, source: "assumed: see the front axle"}
    roll_stiffness_nm_per_rad: {value: 6.5e5, source: "assumed: see the front axle"}
    roll_damping_nms_per_rad: {value: 6.0e4, source: "assumed: see the front axle"}
  - x_m: {value: -2.40, source: "assumed: see the front axle"}
    cornering_stiffness_n_per_rad: {value: 4.800e5, source: "derived: Magic Formula axle slope at the static load 51.7 kN"}
    steer_ratio: {value: 0.0, source: "not steered"}
    track_m: {value: 2.30, source: "assumed: see the front axle"}
    roll_stiffness_nm_per_rad: {value: 6.5e5, source: "assumed: see the front axle"}
    roll_damping_nms_per_rad: {value: 6.0e4, source: "assumed: see the front axle"}
tyre:
  model: {value: magic_formula, source: "nonlinear load-sensitive tyre by default"}
  coefficient_set: {value: goodyear_335_65r22_5_g275, source: "DESIGN.md section 4 heavy-tyre fit (Project Chrono data)"}
  nominal_load_scale: {value: 1.4, source: "assumed: LFZO 1.4 puts the mean static wheel load (30.6 kN) near the scaled nominal load, keeping dfz inside the fit's range"}
  road_friction_scale: {value: 1.0, source: "dry road of the tyre fit"}
  relaxation_length_m: {value: 0.75, source: "assumed: 1.5 times the unloaded radius 0.4987 m (DESIGN.md section 4: one to two radii)"}
  relaxation_enabled: {value: true, source: "relaxation matters at recoil time scales (DESIGN.md section 4)"}
roll:
  enabled: {value: true, source: "roll and lateral load transfer on by default"}
  sprung_mass_kg: {value: 21800, source: "assumed: total minus 8 x 400 kg unsprung"}
  sprung_roll_inertia_kgm2: {value: 2.0e4, source: "assumed: uniform box 2.7 m wide and 1.9 m high"}
  sprung_cg_height_m: {value: 1.53, source: "derived: (25 000 x 1.4 - 3 200 x 0.5)/21 800"}
  roll_centre_height_m: {value: 0.55, source: "assumed: a little above the wheel centre"}
