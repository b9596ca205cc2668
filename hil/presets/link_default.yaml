description: >
  Rig link over CAN: 1 ms cycle, E2E profile-2 receivers on both ends, rig command limits.
  Debounce and timeout counts follow production steering ECUs (DESIGN.md section 7:
  fault after 5-10 bad frames, cleared after a few good ones, timeout 3-5 cycles).

cycle_time_s: {value: 1.0e-3, source: "issue 6 (1 ms by default); equals the HILS cascade sample time (paper section 4.2)"}
heartbeat_period_cycles: {value: 10, source: "assumed: 10 ms status frame, a common diagnostic rate; not safety relevant (the feedback frame carries state and faults every cycle)"}
rx_budget_frames_per_cycle: {value: 32, source: "assumed: depth of a typical CAN controller receive FIFO serviced once per cycle; a classic CAN bus at 1 Mbit/s carries at most about 8 frames per ms, so 32 only overflows under a flood"}
rig_mode: {value: hils_fc, source: "steering/experiments.py mode hils_fc: emulated rig with Karnopp compensation, the paper's HILS configuration"}
rig_receiver:
  max_delta_counter: {value: 2, source: "assumed: AUTOSAR E2E profile 2 MaxDeltaCounter; one lost frame tolerated without a bad verdict"}
  fault_after_bad_frames: {value: 5, source: "DESIGN.md section 7: production steering ECUs fault after 5-10 bad frames; lower end for a test rig"}
  clear_after_good_frames: {value: 3, source: "DESIGN.md section 7: cleared after a few good frames"}
  valid_after_good_frames_at_start: {value: 1, source: "assumed: AUTOSAR E2E state machine MinOkStateInit = 1; the first intact frame starts the link"}
  timeout_cycles: {value: 4, source: "DESIGN.md section 7: timeout of 3-5 cycles leads to the safe state"}
host_receiver:
  max_delta_counter: {value: 2, source: "assumed: same as the rig side"}
  fault_after_bad_frames: {value: 5, source: "DESIGN.md section 7 (5-10 bad frames)"}
  clear_after_good_frames: {value: 3, source: "DESIGN.md section 7 (a few good frames)"}
  valid_after_good_frames_at_start: {value: 1, source: "assumed: MinOkStateInit = 1"}
  timeout_cycles: {value: 5, source: "DESIGN.md section 7 (3-5 cycles); one more than the rig so the rig reaches its safe state first"}
limits:
  wheel_angle_limit_rad: {value: 0.7, source: "assumed: 40 deg road-wheel lock of a heavy truck front axle; inside the feedback frame's 0.819 rad field"}
  wheel_rate_limit_rad_per_s: {value: 1.0, source: "assumed: 57 deg/s at the road wheel, about 1000 deg/s at the steering wheel for a 18:1 ratio, faster than a driver's emergency steer"}
  range_clear_after_good_frames: {value: 3, source: "assumed: same as clear_after_good_frames"}
