description: >
  Cascade of paper Fig. 12 designed for the emulated paper rig (rig_paper_rig.yaml): ideal-form PIDs,
  derivative on the filtered measurement, clamping anti-windup on both loops, the Karnopp friction
  compensation of section 4.1 inside the inner loop's clamp. Design: python -m studies.rig_cascade
  (MODEL_NOTES C8): the paper's HILS step results (rise, overshoot, dead time) from the loop's dynamics
  and a compensation that lowers the tracking error.

sample_time_s: {value: 1.0e-3, source: "paper section 4.2 (fixed step 0.001 s)"}
inner:
  p: {value: 7.65, source: "designed: python -m studies.rig_cascade (Nelder-Mead optimum 7.650, to 4 digits; MODEL_NOTES C8)"}
  i_per_s: {value: 1.0, source: "designed: python -m studies.rig_cascade (Nelder-Mead optimum 1.000, to 4 digits; MODEL_NOTES C8)"}
  d_s: {value: 0.2665, source: "designed: python -m studies.rig_cascade (Nelder-Mead optimum 0.2665, to 4 digits; MODEL_NOTES C8)"}
outer:
  p: {value: 0.7764, source: "designed: python -m studies.rig_cascade (Nelder-Mead optimum 0.7764, to 4 digits; MODEL_NOTES C8)"}
  i_per_s: {value: 5.527, source: "designed: python -m studies.rig_cascade (Nelder-Mead optimum 5.527, to 4 digits; MODEL_NOTES C8)"}
  d_s: {value: 8.831e-4, source: "designed: python -m studies.rig_cascade (Nelder-Mead optimum 8.831e-4, to 4 digits; MODEL_NOTES C8)"}
derivative_filter_s: {value: 0.01, source: "assumed: Simulink PID block default filter coefficient N = 100 (T_f = 1/N)"}
derivative_on_measurement: {value: true, source: "assumed: derivative on the measured angle (set-point weight c = 0), MODEL_NOTES C2"}
column_reference_limit_rad: {value: 16.8, source: "assumed: the column travel to lock, a 0.75 rad (43 deg) road-wheel lock of a heavy vehicle times the 22.5:1 steering ratio"}
friction_compensation_entry: {value: inside_clamp, source: "designed: the compensation added to the PID output before the one clamp, the inner anti-windup on the sum, so it acts in both directions while the loop is off the rail (MODEL_NOTES C8)"}
friction_compensation:
  static_nm: {value: 9.0, source: "identified on the emulated rig: the link break-away excess (1000 N) reflected to the column through G = 112 rad/m (MODEL_NOTES R2)"}
  coulomb_nm: {value: 15.0, source: "identified on the emulated rig: the link Coulomb friction (1700 N) reflected to the column"}
  viscous_nm_s_per_rad: {value: 0.0, source: "identified on the emulated rig: no viscous part in the link friction"}
  stick_rate_rad_s: {value: 0.05, source: "assumed: Karnopp band D_v on the column-rate estimate, above its encoder noise"}
  voltage_limit_v: {value: 6.0, source: "assumed: cap on the compensation voltage (a quarter of the supply) so a wrong friction estimate cannot drive the motor alone"}
