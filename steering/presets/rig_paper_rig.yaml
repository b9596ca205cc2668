description: >
  Emulated Pitman arm rig: the paper's plant plus the imperfections that section 4 attributes
  to the real rig (gear backlash, link friction, encoder quantisation, actuation dead time).
  No measured data of the rig exist; each value is chosen to give the effects the paper reports.

plant_overrides:
  backlash_rad: {value: 0.01, source: "assumed: half gap of the motor-to-column gear, 0.57 deg at the column (3 deg at the motor shaft), typical of a spur stage"}
  link_static_friction_n: {value: 1000.0, source: "assumed: break-away excess over Coulomb at the Pitman arm link (paper section 4.1): 2700 N total break-away, 24 N m at the column, a third of the motor stall torque"}
  link_coulomb_friction_n: {value: 1700.0, source: "assumed: extra sliding friction at the Pitman arm link, 15 N m at the column (G = 112 rad/m), enough to give the lag and edge overshoot the paper reports without compensation"}
  link_viscous_friction_n_s_per_m: {value: 0.0, source: "assumed: the rig's extra friction is dry"}
  link_stick_velocity_m_s: {value: 1.0e-4, source: "assumed: Karnopp stick band D_v of the link (paper eq. 18)"}
imperfections:
  column_encoder_counts_per_rev: {value: 2000, source: "assumed: 500-line incremental encoder read in quadrature on the column (paper section 3.1)"}
  wheel_encoder_counts_per_rev: {value: 720, source: "assumed: 180-line incremental encoder in quadrature at the wheel, 0.5 deg per count (paper section 3.1); the paper blames part of its HILS step overshoot on the rotary sensors (section 4.2), and one count is 11 % of the 4.5 deg step"}
  actuation_dead_time_s: {value: 0.02, source: "assumed: DAQ output, PWM amplifier and xPC scheduling latency of 20 ms (paper section 4.2 reports up to 0.08 s dead time from rest, most of it static friction)"}
