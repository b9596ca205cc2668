description: "30 mm class automatic cannon (Mk44 Bushmaster II class), bursts at the rate of fire. Ballistic values are estimates that give DESIGN.md section 5's about 0.6 kN s per round."
name: {value: 30mm_class, source: "catalogue name"}
calibre_m: {value: 0.030, source: "30 x 173 mm class"}
automatic: {value: true, source: "automatic cannon"}
rate_of_fire_rounds_per_min: {value: 200, source: "DESIGN.md section 5: Mk44 100-200 rounds/min (upper value)"}
recoiling_mass_kg: {value: 90, source: "estimate: recoiling parts of a 160 kg class chain-driven cannon"}
recoil_stroke_m: {value: 0.035, source: "estimate"}
projectile_mass_kg: {value: 0.40, source: "estimate: 30 x 173 mm projectile"}
charge_mass_kg: {value: 0.16, source: "estimate: 30 x 173 mm propellant charge"}
muzzle_velocity_m_s: {value: 1080, source: "estimate: 30 x 173 mm muzzle velocity"}
propellant_gas_velocity_m_s: {value: 1500, source: "estimate: as for the 105 mm class"}
muzzle_brake_impulse_fraction: {value: 0.10, source: "estimate: light muzzle brake; gives about 0.6 kN s transmitted (DESIGN.md section 5)"}
pulse_shape: {value: half_sine, source: "estimate: short recoil stroke, no flat brake phase"}
pulse_duration_s: {value: 0.012, source: "estimate: recoil time 2 x stroke / free-recoil velocity is about 10 ms"}
pulse_rise_time_s: {value: 0.0, source: "unused for a half-sine pulse"}
mechanism:
  in_bore_time_s: {value: 0.003, source: "estimate: about 2.4 m of travel at a mean shot velocity of about 650 m/s"}
  after_effect_time_constant_s: {value: 0.001, source: "estimate"}
  brake_design_stroke_m: {value: 0.030, source: "estimate: 5 mm margin to the stroke"}
  brake_bleed_velocity_m_s: {value: 0.3, source: "estimate"}
  counter_recoil_brake_n_s2_per_m2: {value: 1.0e3, source: "estimate: counter-recoil velocity about 1.5 m/s, back in battery well within the 0.3 s round interval"}
  buffer_length_m: {value: 0.008, source: "estimate"}
  buffer_damping_n_s_per_m: {value: 8.0e3, source: "estimate"}
  recuperator_preload_n: {value: 2500, source: "estimate: holds the recoiling mass in battery at 60 deg elevation with a factor of about 3"}
  recuperator_stiffness_n_per_m: {value: 5.0e4, source: "estimate"}
  stop_stiffness_n_per_m: {value: 5.0e7, source: "estimate: stiff stops"}
  stop_damping_n_s_per_m: {value: 2.0e4, source: "estimate: stop damping ratio about 0.15"}
