description: >
  Cascade of paper Fig. 11 (ideal-form PIDs, derivative on the filtered measurement, the outer output
  turned into the column reference by the steering ratio) with gains designed for the vehicle-sized
  steerings of steering/sizing.py, software in the loop. Design: python -m studies.sized_cascade (the
  worst case over the four sized steerings, loaded at 40 km/h and unloaded; loaded 0.5-4 deg steps,
  200 Hz command noise).

sample_time_s: {value: 1.0e-3, source: "paper section 4.2 (fixed step 0.001 s)"}
inner:
  p: {value: 6.596, source: "designed: studies/sized_cascade.py (Nelder-Mead optimum, 4 digits)"}
  i_per_s: {value: 0.5058, source: "designed: studies/sized_cascade.py (Nelder-Mead optimum, 4 digits)"}
  d_s: {value: 0.1127, source: "designed: studies/sized_cascade.py (Nelder-Mead optimum, 4 digits)"}
outer:
  p: {value: 13.26, source: "designed: studies/sized_cascade.py (Nelder-Mead optimum, 4 digits)"}
  i_per_s: {value: 1.776, source: "designed: studies/sized_cascade.py (Nelder-Mead optimum, 4 digits)"}
  d_s: {value: 0.005761, source: "designed: studies/sized_cascade.py (Nelder-Mead optimum, 4 digits)"}
derivative_filter_s: {value: 0.005, source: "designed: 5 ms, fixed in the design: the derivative acts on the measurement through a first-order filter of 5 ticks (the optimum with the filter free, 0.4 ms, is an unfiltered difference and gains 3 % in the design cost)"}
derivative_on_measurement: {value: true, source: "assumed: derivative on the measured angle (set-point weight c = 0) so command steps and command noise give no derivative kick (MODEL_NOTES C2)"}
column_reference_limit_rad: {value: 16.8, source: "assumed: the column travel to lock, a 0.75 rad (43 deg) road-wheel lock of a heavy vehicle times the 22.5:1 steering ratio"}
friction_compensation_entry: {value: after_pid_clamp, source: "assumed: the compensation added after the PID's own clamp and the sum clamped again, the reading of MODEL_NOTES C6 (no effect without a friction_compensation block)"}
