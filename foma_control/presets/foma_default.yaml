description: >
  FOMA outer loop for the flagship (8x8_boxer_like at 40 km/h): period, correction authority,
  actuator model and the gains / weights of the PID, LQR and feedforward designs.
period_s: {value: 0.005, source: "assumed: 200 Hz chassis-controller task, five 1 ms steering-loop ticks per FOMA tick"}
limits:
  angle_rad: {value: 0.0698, source: "assumed: +-4 deg road-wheel authority of the overlay, enough for recoil rejection (about 1 deg needed for a 105 mm broadside) and small enough that a fault cannot steer off a lane"}
  rate_rad_s: {value: 0.349, source: "assumed: 20 deg/s of road-wheel rate, about what a hydraulically assisted heavy steering gear delivers"}
actuator_model:
  sil_method: {value: identified, source: "design choice: identify the SIL actuator under the scenario vehicle's aligning stiffness before time zero, so the design model follows the load"}
  sil_time_constant_s: {value: 0.25, source: "used only with sil_method fixed: about the identified value on the flagship"}
  identification_step_rad: {value: 0.01745, source: "assumed: 1 deg step, the size of the corrections a 105 mm broadside needs"}
  identification_window_s: {value: 1.5, source: "assumed: covers rise and overshoot of the loaded response"}
  loaded_model_order: {value: 3, source: "measured on the flagship (foma_control/MODEL_NOTES.md): RMS fit error 0.0727/0.0715/0.0731 deg for orders 2/3/4 over the fitted responses"}
  identification_amplitudes_rad: {value: [0.00873, 0.02618, 0.04363], source: "assumed: 0.5, 1.5 and 2.5 deg, the range of corrections the FOMA commands against a 105 mm broadside"}
pid:
  yaw_rate_gain_s: {value: 0.25, source: "tuned on the flagship (see foma_control/MODEL_NOTES.md): damping of the heading loop"}
  heading_gain: {value: 1.2, source: "tuned on the flagship (see foma_control/MODEL_NOTES.md)"}
  heading_integral_gain_per_s: {value: 0.0, source: "tuned on the flagship: not needed against impulsive disturbances, the lateral integral removes the residual drift"}
  lateral_gain_rad_per_m: {value: 0.02, source: "tuned on the flagship (see foma_control/MODEL_NOTES.md)"}
  lateral_integral_gain_rad_per_m_s: {value: 0.005, source: "tuned on the flagship (see foma_control/MODEL_NOTES.md)"}
  wheel_gain: {value: 0.0, source: "none on the sized steerings: 0.25 on the flagship already limit-cycles its motor (18 V RMS, foma_control/MODEL_NOTES.md); a compliant steering sets its own (broadside_105mm_8x8_paper_steering: 2.5)"}
lqr:
  max_lateral_velocity_m_s: {value: 0.5, source: "Bryson's rule: lateral-velocity error tolerated (the shot itself gives about 0.45 m/s)"}
  max_yaw_rate_rad_s: {value: 0.01, source: "Bryson's rule: 0.6 deg/s of yaw-rate error"}
  max_heading_rad: {value: 0.003, source: "Bryson's rule: 0.17 deg of heading error, the aiming-relevant quantity"}
  max_lateral_m: {value: 0.05, source: "Bryson's rule: 5 cm of path error"}
  max_actuator_rad: {value: 0.05, source: "Bryson's rule: actuator angle error state, loose"}
  max_correction_rad: {value: 0.002, source: "Bryson's rule: 0.11 deg of correction command; tuned on the flagship: with 1 deg the gains outrun the SIL actuator (rate limit hit, peak yaw-rate error above driver-only), 0.11 deg is the best of 0.11/0.17/0.29/1 deg for heading (foma_control/MODEL_NOTES.md)"}
lqr_feedback_only:
  max_lateral_velocity_m_s: {value: 0.5, source: "Bryson's rule: as lqr"}
  max_yaw_rate_rad_s: {value: 0.005, source: "Bryson's rule: 0.3 deg/s; tuned on the flagship and the paper steering with the heading and correction maxima (foma_control/MODEL_NOTES.md)"}
  max_heading_rad: {value: 0.001, source: "Bryson's rule: 0.06 deg; tuned on the flagship and the paper steering (foma_control/MODEL_NOTES.md)"}
  max_lateral_m: {value: 0.05, source: "Bryson's rule: as lqr"}
  max_actuator_rad: {value: 0.05, source: "Bryson's rule: as lqr"}
  max_correction_rad: {value: 0.005, source: "Bryson's rule: 0.29 deg of correction; tuned with the heading maximum (foma_control/MODEL_NOTES.md)"}
  max_correction_step_rad: {value: 0.00175, source: "Bryson's rule: 0.1 deg per 5 ms tick, the 20 deg/s rate limit; the step weight keeps the correction's fast content off the sized motor's voltage limit (foma_control/MODEL_NOTES.md)"}
feedforward:
  feedback: {value: lqr, source: "design choice: the feedforward rides on the LQR"}
  lead_s: {value: 1.0, source: "assumed: the fire-control computer announces the shot 1 s ahead (about four SIL actuator time constants); on the flagship 1 s beats 0.5 s (peak heading error 0.26 against 0.27 deg)"}
  horizon_s: {value: 3.0, source: "assumed: the vehicle's yaw and path response to a shot has settled within 3 s"}
  yaw_rate_scale_rad_s: {value: 0.005, source: "design weight: 0.3 deg/s"}
  heading_scale_rad: {value: 0.002, source: "design weight: 0.11 deg"}
  lateral_scale_m: {value: 0.05, source: "design weight: 5 cm"}
  correction_scale_rad: {value: 0.05, source: "design weight: a loose penalty on the correction itself (the limit bounds it)"}
  confirm_window_s: {value: 0.1, source: "assumed: a round that leaves within 100 ms of the announced time is the announced shot (hang-fire); the fired signal (recoil or breech sensor) reaches the FOMA within one 5 ms tick"}
  misfire_weight: {value: 0.0, source: "design weight: 0, the plan as without fire confirmation. Flagship, peak heading reduction on time / a misfire's heading as a share of the shot's: weight 0: 85 % / 76 %; 1: 77 % / 17 % (foma_control/MODEL_NOTES.md)"}
  correction_step_scale_rad: {value: 0.002, source: "design weight: 0.11 deg per 5 ms tick, i.e. about 23 deg/s, at the rate limit"}
preview:
  yaw_rate_scale_rad_s: {value: 0.005, source: "design weight: 0.3 deg/s, as the feedforward plan"}
  heading_scale_rad: {value: 0.001, source: "design weight: 0.06 deg; tuned on the flagship (foma_control/MODEL_NOTES.md): peak heading reduction 90.2 % against 85.4 % with 0.002"}
  lateral_scale_m: {value: 0.05, source: "design weight: 5 cm, as the feedforward plan"}
  correction_scale_rad: {value: 0.05, source: "design weight: a loose penalty on the correction itself (the limit bounds it)"}
  correction_step_scale_rad: {value: 0.003, source: "design weight: 0.17 deg per 5 ms tick, above the 20 deg/s rate limit (the limiter bounds it); tuned on the flagship with the heading scale (foma_control/MODEL_NOTES.md)"}
  observer_force_n: {value: 2000.0, source: "assumed: unmodelled lateral force per tick (tyre nonlinearity, load transfer), a few % of a 105 mm broadside's peak"}
  observer_moment_nm: {value: 2000.0, source: "assumed: unmodelled yaw moment per tick, the same share"}
  observer_correction_rad: {value: 0.002, source: "assumed: actuator model error per tick, about the identified model's RMS error (0.07 deg) for a 1 deg correction"}
  wheel_encoder_std_rad: {value: 0.0002, source: "assumed: road-wheel angle encoder noise, 0.01 deg"}
  waiting: {value: withdrawn, source: "design choice (foma_control/MODEL_NOTES.md): an overdue round leaves the preview until it fires; at misfire weight 0 imminent measures the same on the flagship, with a misfire weight withdrawn costs less on a misfire"}
  misfire_weight: {value: 0.0, source: "design weight: 0, the on-time shot only (heading -90 %, yaw rate -62 % on the flagship); 1 trades on-time reduction for misfire cost (foma_control/MODEL_NOTES.md)"}
  late_share: {value: 0.0, source: "design weight: 0, the prior at the announced tick; 0.03 / 0.05 gain the robustness sweep's worst run 0.5 / 0.9 points for 0.8 / 1.4 points of the flagship's yaw-rate reduction (foma_control/MODEL_NOTES.md)"}
  moment_bias_time_constant_s: {value: 5.0, source: "design choice: the unmodelled yaw moment persists over the shot's seconds; tuned on the robustness sweep with the noise (foma_control/MODEL_NOTES.md)"}
  moment_bias_noise_nm: {value: 2000.0, source: "design weight: 2 kN m per tick (the same number as observer_moment_nm, here a step of a persistent state per tick); robustness sweep: worst-case heading reduction 69.4 -> 71.2 % on its worst run, the flagship 90.2 / 61.9 -> 90.3 / 61.8 %; 3 kN m: 71.4 % and 90.3 / 61.7 %, but the 6x6 yaw rate 51.2 -> 49.2 % (2 kN m: 50.0 %) (foma_control/MODEL_NOTES.md)"}
