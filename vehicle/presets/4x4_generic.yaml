description: "Generic 12 t 4x4 protected vehicle (two axles, front steered): the classic bicycle case."
name: {value: 4x4_generic, source: "preset name"}
mass_kg: {value: 12000, source: "assumed: 12 t class 4x4"}
yaw_inertia_kgm2: {value: 4.0e4, source: "assumed: uniform slab 5.8 m x 2.4 m, m (l^2 + w^2)/12 = 3.9e4"}
cg_height_m: {value: 1.3, source: "assumed"}
axles:
  - x_m: {value: 1.55, source: "assumed: wheelbase 3.6 m, CG 1.55 m behind the front axle (57 % front load) for mild understeer"}
    cornering_stiffness_n_per_rad: {value: 5.684e5, source: "derived: Magic Formula axle slope at the static load 67.0 kN"}
    steer_ratio: {value: 1.0, source: "actuated axle"}
    track_m: {value: 2.00, source: "assumed"}
    roll_stiffness_nm_per_rad: {value: 5.9e5, source: "assumed: 1.18e6 N m/rad in total gives about 5 deg/g"}
    roll_damping_nms_per_rad: {value: 5.3e4, source: "assumed: roll damping ratio about 0.4"}
  - x_m: {value: -2.05, source: "assumed: see the front axle"}
    cornering_stiffness_n_per_rad: {value: 4.688e5, source: "derived: Magic Formula axle slope at the static load 50.7 kN"}
    steer_ratio: {value: 0.0, source: "not steered"}
    track_m: {value: 2.00, source: "assumed"}
    roll_stiffness_nm_per_rad: {value: 5.9e5, source: "assumed: see the front axle"}
    roll_damping_nms_per_rad: {value: 5.3e4, source: "assumed: see the front axle"}
tyre:
  model: {value: magic_formula, source: "nonlinear load-sensitive tyre by default"}
  coefficient_set: {value: goodyear_335_65r22_5_g275, source: "DESIGN.md section 4 heavy-tyre fit (Project Chrono data)"}
  nominal_load_scale: {value: 1.35, source: "assumed: LFZO 1.35 puts the mean static wheel load (29.4 kN) at the scaled nominal load"}
  road_friction_scale: {value: 1.0, source: "dry road of the tyre fit"}
  relaxation_length_m: {value: 0.75, source: "assumed: 1.5 times the unloaded radius (DESIGN.md section 4: one to two radii)"}
  relaxation_enabled: {value: true, source: "relaxation matters at recoil time scales (DESIGN.md section 4)"}
roll:
  enabled: {value: true, source: "roll and lateral load transfer on by default"}
  sprung_mass_kg: {value: 10800, source: "assumed: total minus 4 x 300 kg unsprung"}
  sprung_roll_inertia_kgm2: {value: 7.4e3, source: "assumed: uniform box 2.3 m wide and 1.7 m high"}
  sprung_cg_height_m: {value: 1.39, source: "derived: (12 000 x 1.3 - 1 200 x 0.5)/10 800"}
  roll_centre_height_m: {value: 0.5, source: "assumed: about the wheel centre"}
