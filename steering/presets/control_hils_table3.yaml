description: >
  The literal reading of Table 3 for HILS (MODEL_NOTES C1-C7), kept as a reference: cascade of paper Fig. 12
  with the HILS gains of Table 3 and the Karnopp friction compensation of section 4.1 after the PID clamp.
  On the emulated rig it holds the voltage at the supply rail (C6); the rig design is preset hils.

sample_time_s: {value: 1.0e-3, source: "paper section 4.2 (fixed step 0.001 s)"}
inner:
  p: {value: 15.0, source: "paper Table 3, HILS inner loop P"}
  i_per_s: {value: 0.01, source: "paper Table 3, HILS inner loop I (ideal form, MODEL_NOTES C1)"}
  d_s: {value: 6.0, source: "paper Table 3, HILS inner loop D (ideal form)"}
outer:
  p: {value: 40.0, source: "paper Table 3, HILS outer loop P"}
  i_per_s: {value: 0.15, source: "paper Table 3, HILS outer loop I (ideal form)"}
  d_s: {value: 0.03, source: "paper Table 3, HILS outer loop D (ideal form)"}
derivative_filter_s: {value: 0.01, source: "assumed: Simulink PID block default filter coefficient N = 100 (T_f = 1/N)"}
derivative_on_measurement: {value: true, source: "assumed: derivative on the measured angle (set-point weight c = 0), MODEL_NOTES C2"}
column_reference_limit_rad: {value: 60.0, source: "assumed: 2.7 rad of wheel-equivalent demand. The paper's HILS steps of 4.5 and 9 deg rise in nearly the same time (0.38 and 0.43 s), so its outer loop was not rate-limited by a lock-sized clamp; the clamp stays for anti-windup (MODEL_NOTES C4)"}
friction_compensation:
  static_nm: {value: 9.0, source: "identified on the emulated rig: the link break-away excess (1000 N) reflected to the column through G = 112 rad/m (MODEL_NOTES R2)"}
  coulomb_nm: {value: 15.0, source: "identified on the emulated rig: the link Coulomb friction (1700 N) reflected to the column"}
  viscous_nm_s_per_rad: {value: 0.0, source: "identified on the emulated rig: no viscous part in the link friction"}
  stick_rate_rad_s: {value: 0.05, source: "assumed: Karnopp band D_v on the column-rate estimate, above its encoder noise"}
  voltage_limit_v: {value: 6.0, source: "assumed: cap on the compensation voltage (a quarter of the supply) so a wrong friction estimate cannot drive the motor alone"}
friction_compensation_entry: {value: after_pid_clamp, source: "assumed: the compensation added after the PID's own clamp and the sum clamped again, the reading of MODEL_NOTES C6 (no effect without a friction_compensation block)"}
