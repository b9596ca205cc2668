description: >
  Rig link over CAN: 1 ms cycle, E2E profile-2 receivers on both ends, rig command limits,
  feedback plausibility, per-cycle receive bounds. Timeouts after DESIGN.md section 7 (3-5 cycles;
  the host one more than the rig); each debounce one below its timeout so that bad frames are an
  E2E fault before they are a timeout (hil/NOTES.md).

cycle_time_s: {value: 1.0e-3, source: "issue 6 (1 ms by default); equals the HILS cascade sample time (paper section 4.2)"}
heartbeat_period_cycles: {value: 10, source: "assumed: 10 ms status frame, a common diagnostic rate; not safety relevant (the feedback frame carries state and faults every cycle)"}
rx_budget_frames_per_cycle: {value: 32, source: "assumed: depth of a typical CAN controller receive FIFO serviced once per cycle; a classic CAN bus at 1 Mbit/s carries at most about 8 frames per ms, so 32 only overflows under a flood"}
rx_read_limit_frames_per_cycle: {value: 128, source: "assumed: 4 x the receive budget, read per cycle at most (beyond the budget discarded as overflow, the rest left for the next cycle); bounds the receive against a peer sending at memory speed: 128 frames per poll on loopback, p50 0.67 ms, p99 5 ms at load 4.7 (hil/NOTES.md)"}
max_frame_age_s: {value: 0.02, source: "assumed: a frame that waited more than 20 ms (20 cycles) in a buffer is stale and discarded; above the receiver stalls of this VM (lateness max 1.6-13 ms, hil/NOTES.md), far below the seconds of backlog a stopped peer leaves"}
rig_mode: {value: hils_fc, source: "steering/experiments.py mode hils_fc: emulated rig with Karnopp compensation, the paper's HILS configuration"}
rig_receiver:
  max_delta_counter: {value: 2, source: "assumed: AUTOSAR E2E profile 2 MaxDeltaCounter; one lost frame tolerated without a bad verdict"}
  fault_after_bad_frames: {value: 4, source: "one below timeout_cycles, so that bad frames give an E2E fault a cycle before the timeout would (DESIGN.md section 7 gives 5-10 for production ECUs, whose timeouts are longer); 3 bad frames are tolerated"}
  clear_after_good_frames: {value: 3, source: "DESIGN.md section 7: cleared after a few good frames"}
  valid_after_good_frames_at_start: {value: 1, source: "assumed: AUTOSAR E2E state machine MinOkStateInit = 1; the first intact frame starts the link"}
  timeout_cycles: {value: 5, source: "DESIGN.md section 7 (3-5 cycles), upper end: 4 lost commands in a row are tolerated (at 5 % random loss, 5 in a row happen with probability 3e-7 a cycle, 0.3 % in a 10 s run)"}
host_receiver:
  max_delta_counter: {value: 2, source: "assumed: same as the rig side"}
  fault_after_bad_frames: {value: 5, source: "DESIGN.md section 7 (5-10 bad frames), lower end; one below timeout_cycles"}
  clear_after_good_frames: {value: 3, source: "DESIGN.md section 7 (a few good frames)"}
  valid_after_good_frames_at_start: {value: 1, source: "assumed: MinOkStateInit = 1"}
  timeout_cycles: {value: 6, source: "one more than the rig's, so that the rig reaches its safe state first when both directions stop"}
limits:
  wheel_angle_limit_rad: {value: 0.7, source: "assumed: 40 deg road-wheel lock of a heavy truck front axle; inside the feedback frame's 0.819 rad field"}
  wheel_rate_limit_rad_per_s: {value: 1.0, source: "assumed: 57 deg/s at the road wheel, about 1000 deg/s at the steering wheel for a 18:1 ratio, faster than a driver's emergency steer"}
  range_clear_after_good_frames: {value: 3, source: "assumed: same as clear_after_good_frames"}
feedback_plausibility:
  wheel_angle_limit_rad: {value: 0.75, source: "assumed: the 0.7 rad lock plus 0.05 rad (2.9 deg) for the position loop's overshoot and the linkage compliance at the lock; a measured angle beyond it is a sensor or ECU fault"}
  wheel_rate_limit_rad_per_s: {value: 20.0, source: "assumed: 20 mrad between two 1 ms samples; 8 times the fastest road-wheel motion of any bundled scenario (2.5 rad/s, the ideal actuator; 0.5 rad/s with the steering), 20 times the rig's command rate limit, 6 wheel-encoder counts of the emulated rig, whose measured angle moves at most one count (3.2 mrad) a cycle in the demo (hil/NOTES.md)"}
