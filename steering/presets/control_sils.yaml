description: Cascade of paper Fig. 11 with the SILS gains of Table 3 (software in the loop, model plant).

sample_time_s: {value: 1.0e-3, source: "paper section 4.2 (fixed step 0.001 s)"}
inner:
  p: {value: 9.5, source: "paper Table 3, SILS inner loop P"}
  i_per_s: {value: 0.01, source: "paper Table 3, SILS inner loop I (ideal form, MODEL_NOTES C1)"}
  d_s: {value: 2.7, source: "paper Table 3, SILS inner loop D (ideal form)"}
outer:
  p: {value: 33.0, source: "paper Table 3, SILS outer loop P"}
  i_per_s: {value: 2.7, source: "paper Table 3, SILS outer loop I (ideal form)"}
  d_s: {value: 0.03, source: "paper Table 3, SILS outer loop D (ideal form)"}
derivative_filter_s: {value: 0.01, source: "assumed: Simulink PID block default filter coefficient N = 100 (T_f = 1/N)"}
derivative_on_measurement: {value: true, source: "assumed: derivative on the measured angle (set-point weight c = 0) so reference steps give no derivative kick (MODEL_NOTES C2)"}
column_reference_limit_rad: {value: 60.0, source: "assumed: anti-windup clamp of the outer output, sized not to bind in the paper's tests (MODEL_NOTES C4): the ideal-form inner loop is a column-rate loop (rate = lead / D), so a lock-sized clamp (16.8 rad) limited the column rate to 6.2 rad/s (16 deg/s at the wheel) where the 4.5 deg sine at 1 Hz needs 28 deg/s; 60 rad as the Table 3 HILS reading"}
friction_compensation_entry: {value: after_pid_clamp, source: "assumed: the compensation added after the PID's own clamp and the sum clamped again, the reading of MODEL_NOTES C6 (no effect without a friction_compensation block)"}
