description: "Generic 20 t 6x6 armoured vehicle with the front axle steered (explicit steer ratios)."
name: {value: 6x6_generic, source: "preset name"}
mass_kg: {value: 20000, source: "assumed: 20 t class 6x6"}
yaw_inertia_kgm2: {value: 9.5e4, source: "assumed: uniform slab 7.0 m x 2.6 m, m (l^2 + w^2)/12 = 9.3e4, rounded up for the turret"}
cg_height_m: {value: 1.35, source: "assumed"}
axles:
  - x_m: {value: 1.80, source: "assumed: axles at 0, -2.2, -3.7 m, CG 1.80 m behind the front axle, 0.17 m ahead of the axle centroid for mild understeer"}
    cornering_stiffness_n_per_rad: {value: 6.326e5, source: "derived: Magic Formula axle slope at the static load 74.7 kN"}
    steer_ratio: {value: 1.0, source: "actuated axle"}
    track_m: {value: 2.20, source: "assumed"}
    roll_stiffness_nm_per_rad: {value: 6.6e5, source: "assumed: 1.98e6 N m/rad in total gives about 5 deg/g"}
    roll_damping_nms_per_rad: {value: 6.1e4, source: "assumed: roll damping ratio about 0.4"}
  - x_m: {value: -0.40, source: "assumed: see the front axle"}
    cornering_stiffness_n_per_rad: {value: 5.736e5, source: "derived: Magic Formula axle slope at the static load 64.3 kN"}
    steer_ratio: {value: 0.0, source: "not steered"}
    track_m: {value: 2.20, source: "assumed"}
    roll_stiffness_nm_per_rad: {value: 6.6e5, source: "assumed: see the front axle"}
    roll_damping_nms_per_rad: {value: 6.1e4, source: "assumed: see the front axle"}
  - x_m: {value: -1.90, source: "assumed: see the front axle"}
    cornering_stiffness_n_per_rad: {value: 5.272e5, source: "derived: Magic Formula axle slope at the static load 57.2 kN"}
    steer_ratio: {value: 0.0, source: "not steered"}
    track_m: {value: 2.20, source: "assumed"}
    roll_stiffness_nm_per_rad: {value: 6.6e5, source: "assumed: see the front axle"}
    roll_damping_nms_per_rad: {value: 6.1e4, source: "assumed: see the front axle"}
tyre:
  model: {value: magic_formula, source: "nonlinear load-sensitive tyre by default"}
  coefficient_set: {value: goodyear_335_65r22_5_g275, source: "DESIGN.md section 4 heavy-tyre fit (Project Chrono data)"}
  nominal_load_scale: {value: 1.5, source: "assumed: LFZO 1.5 puts the mean static wheel load (32.7 kN) at the scaled nominal load"}
  road_friction_scale: {value: 1.0, source: "dry road of the tyre fit"}
  relaxation_length_m: {value: 0.75, source: "assumed: 1.5 times the unloaded radius (DESIGN.md section 4: one to two radii)"}
  relaxation_enabled: {value: true, source: "relaxation matters at recoil time scales (DESIGN.md section 4)"}
roll:
  enabled: {value: true, source: "roll and lateral load transfer on by default"}
  sprung_mass_kg: {value: 17600, source: "assumed: total minus 6 x 400 kg unsprung"}
  sprung_roll_inertia_kgm2: {value: 1.4e4, source: "assumed: uniform box 2.5 m wide and 1.8 m high"}
  sprung_cg_height_m: {value: 1.47, source: "derived: (20 000 x 1.35 - 2 400 x 0.5)/17 600"}
  roll_centre_height_m: {value: 0.55, source: "assumed: a little above the wheel centre"}
