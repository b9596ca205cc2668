description: "105 mm class tank gun (M68 / L7 family), single shot. Ballistic values are estimates for a full-calibre round; they reproduce DESIGN.md section 5's free-recoil impulse of about 16.6 kN s."
name: {value: 105mm_class, source: "catalogue name"}
calibre_m: {value: 0.105, source: "M68 / L7 calibre"}
automatic: {value: false, source: "single-shot gun, loaded by hand"}
rate_of_fire_rounds_per_min: {value: 8, source: "estimate: manual loading cycle of about 7.5 s"}
recoiling_mass_kg: {value: 1128, source: "DESIGN.md section 5 (M68, estimate)"}
recoil_stroke_m: {value: 0.305, source: "DESIGN.md section 5 (M68, estimate)"}
projectile_mass_kg: {value: 10.5, source: "estimate: full-calibre 105 mm HEAT-class projectile"}
charge_mass_kg: {value: 2.8, source: "estimate: chosen with the other ballistic estimates to give the 16.6 kN s free-recoil impulse of DESIGN.md section 5"}
muzzle_velocity_m_s: {value: 1174, source: "estimate: 105 mm HEAT-class muzzle velocity"}
propellant_gas_velocity_m_s: {value: 1500, source: "estimate: mean exit velocity of the propellant gas, about 1.3 times the muzzle velocity"}
muzzle_brake_impulse_fraction: {value: 0.0, source: "DESIGN.md section 5: the 105 mm figure is without a muzzle brake (M68 has a bore evacuator, no brake)"}
pulse_shape: {value: trapezoid, source: "DESIGN.md section 5: roughly constant trunnion pull with a constant-force brake"}
pulse_duration_s: {value: 0.045, source: "estimate: DESIGN.md section 5 about 40 ms at about 400 kN; 45 ms with 5 ms ramps gives 413 kN"}
pulse_rise_time_s: {value: 0.005, source: "estimate: build-up of brake pressure"}
mechanism:
  in_bore_time_s: {value: 0.009, source: "estimate: about 5.5 m of travel at a mean shot velocity of about 600 m/s"}
  after_effect_time_constant_s: {value: 0.003, source: "estimate: gas outflow after shot exit"}
  brake_design_stroke_m: {value: 0.28, source: "estimate: 25 mm margin to the 305 mm stroke"}
  brake_bleed_velocity_m_s: {value: 0.5, source: "estimate: throttling groove never closes fully (finite orifice coefficient at the end of stroke)"}
  counter_recoil_brake_n_s2_per_m2: {value: 2.0e4, source: "estimate: limits the counter-recoil velocity to about 0.8 m/s"}
  buffer_length_m: {value: 0.05, source: "estimate: counter-recoil buffer acting over the last 50 mm before battery"}
  buffer_damping_n_s_per_m: {value: 1.2e5, source: "estimate: brings the gun into battery at about 0.1 m/s"}
  recuperator_preload_n: {value: 12000, source: "estimate: holds the recoiling mass in battery at 20 deg elevation with a factor of about 3"}
  recuperator_stiffness_n_per_m: {value: 4.0e4, source: "estimate: recuperator force rising by about 90 % over the stroke"}
  stop_stiffness_n_per_m: {value: 2.0e8, source: "estimate: stiff battery and end-of-stroke stops"}
  stop_damping_n_s_per_m: {value: 2.0e5, source: "estimate: stop damping ratio about 0.2"}
