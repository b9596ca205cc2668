description: >
  8x8 armoured vehicle close to Project Chrono's MROLE model (a simplified Boxer), DESIGN.md section 4.
  Axle positions from the CG; the CG is placed 0.20 m ahead of the axle centroid (see x_m of the front axle).
name: {value: 8x8_boxer_like, source: "preset name"}
mass_kg: {value: 36800, source: "DESIGN.md section 4: derived total mass (Chrono MROLE chassis 31 200 kg plus running gear)"}
yaw_inertia_kgm2: {value: 2.16e5, source: "DESIGN.md section 4: derived total yaw inertia (Chrono MROLE chassis Izz 189 800 kg m^2 plus wheels)"}
cg_height_m: {value: 1.5, source: "DESIGN.md section 4: derived CG height"}
ackermann_turn_centre_x_m: {value: -2.219, source: "derived: turn-centre line 4.519 m behind the front axle, which gives the second axle the ratio 0.657 of Chrono MROLE (DESIGN.md section 4): (0.75 + 2.219)/(2.30 + 2.219) = 0.6570"}
axles:
  - x_m: {value: 2.30, source: "Chrono MROLE axle 1 at 0 m; CG assumed 2.30 m behind it (Chrono chassis CG 2.5 m), because a forward power pack and turret put the total CG ahead of the axle centroid and a CG at the centroid is exactly neutral-steer (DESIGN.md section 4)"}
    cornering_stiffness_n_per_rad: {value: 8.600e5, source: "derived: slope of the symmetrised Magic Formula axle (2 tyres) at the static load 102.8 kN, vehicle/MODEL_NOTES.md"}
    steer_ratio: {value: 1.0, source: "actuated axle"}
    track_m: {value: 2.58, source: "Chrono MROLE track, DESIGN.md section 4"}
    roll_stiffness_nm_per_rad: {value: 1.0e6, source: "assumed: 4.0e6 N m/rad in total, equal per axle, gives a roll gradient of about 5 deg/g, typical of heavy wheeled vehicles"}
    roll_damping_nms_per_rad: {value: 1.0e5, source: "assumed: roll damping ratio about 0.4"}
  - x_m: {value: 0.75, source: "Chrono MROLE axle 2 at -1.55 m from axle 1 (DESIGN.md section 4), CG as for the front axle"}
    cornering_stiffness_n_per_rad: {value: 8.193e5, source: "derived: Magic Formula axle slope at the static load 95.0 kN"}
    ackermann: {value: true, source: "Chrono MROLE: axles 1 and 2 steered, axle 2 at about 0.657 of axle 1 (DESIGN.md section 4)"}
    track_m: {value: 2.58, source: "Chrono MROLE track, DESIGN.md section 4"}
    roll_stiffness_nm_per_rad: {value: 1.0e6, source: "assumed: see the front axle"}
    roll_damping_nms_per_rad: {value: 1.0e5, source: "assumed: see the front axle"}
  - x_m: {value: -1.15, source: "Chrono MROLE axle 3 at -3.45 m from axle 1 (DESIGN.md section 4), CG as for the front axle"}
    cornering_stiffness_n_per_rad: {value: 7.631e5, source: "derived: Magic Formula axle slope at the static load 85.4 kN"}
    steer_ratio: {value: 0.0, source: "Chrono MROLE: axle 3 not steered"}
    track_m: {value: 2.58, source: "Chrono MROLE track, DESIGN.md section 4"}
    roll_stiffness_nm_per_rad: {value: 1.0e6, source: "assumed: see the front axle"}
    roll_damping_nms_per_rad: {value: 1.0e5, source: "assumed: see the front axle"}
  - x_m: {value: -2.70, source: "Chrono MROLE axle 4 at -5.0 m from axle 1 (DESIGN.md section 4), CG as for the front axle"}
    cornering_stiffness_n_per_rad: {value: 7.122e5, source: "derived: Magic Formula axle slope at the static load 77.6 kN"}
    steer_ratio: {value: 0.0, source: "Chrono MROLE: axle 4 not steered"}
    track_m: {value: 2.58, source: "Chrono MROLE track, DESIGN.md section 4"}
    roll_stiffness_nm_per_rad: {value: 1.0e6, source: "assumed: see the front axle"}
    roll_damping_nms_per_rad: {value: 1.0e5, source: "assumed: see the front axle"}
tyre:
  model: {value: magic_formula, source: "nonlinear load-sensitive tyre by default"}
  coefficient_set: {value: goodyear_335_65r22_5_g275, source: "DESIGN.md section 4 heavy-tyre fit (Project Chrono data)"}
  nominal_load_scale: {value: 2.0, source: "assumed: LFZO 2 scales the fit (FNOMIN 21.7 kN) to the 4.5 t class wheel load of this vehicle, so the static loads (39-51 kN) lie at dfz -0.11..+0.19, inside the fit's dfz range -0.50..+0.41 (DESIGN.md section 4: the 4.5 t load is above the fit's range)"}
  road_friction_scale: {value: 1.0, source: "dry road of the tyre fit"}
  relaxation_length_m: {value: 0.75, source: "assumed: 1.5 times the unloaded radius 0.4987 m, inside DESIGN.md section 4's range of one to two radii"}
  relaxation_enabled: {value: true, source: "relaxation matters at recoil time scales (DESIGN.md section 4)"}
roll:
  enabled: {value: true, source: "roll and lateral load transfer on by default"}
  sprung_mass_kg: {value: 32800, source: "assumed: total minus 8 x 500 kg unsprung (Chrono MROLE wheel and tyre 220 kg per corner plus an estimated 280 kg of hub, brake and arms)"}
  sprung_roll_inertia_kgm2: {value: 3.4e4, source: "assumed: uniform box 2.9 m wide and 2.0 m high, m (w^2 + h^2)/12"}
  sprung_cg_height_m: {value: 1.62, source: "derived: (36 800 x 1.5 - 4 000 x 0.5)/32 800 with the unsprung CG at about the wheel radius"}
  roll_centre_height_m: {value: 0.6, source: "assumed: double-wishbone roll centre of a heavy wheeled vehicle, a little above the wheel centre"}
