# yaml-language-server: $schema=schema/scenario.schema.json
schema_version: 1
name: double_lane_change_105mm_8x8
description: >
  105 mm class round at 90 deg fired in the middle of a 3.5 m double lane change of the Boxer-like
  8x8 at 40 km/h (shot while holding the offset lane); 12 s.
vehicle: {preset: 8x8_boxer_like}
speed_km_h: 40
manoeuvre: {kind: double_lane_change, start_m: 15.0, change_length_m: 25.0, hold_length_m: 15.0, offset_m: 3.5}
turret:
  mode: fixed
  geometry: {ring_centre_x_m: 0.5, ring_centre_y_m: 0.0, ring_centre_z_m: 0.9, trunnion_forward_m: 0.0, trunnion_height_m: 0.0}
  azimuth_deg: 90
firing:
  gun: 105mm_class
  recoil_model: pulse
  events: [{time_s: 4.0}]
actuator:
  kind: sil
  # the paper's steering sized for this vehicle's steered axles (steering/sizing.py) and its cascade
  plant_preset: 8x8_boxer_like
  control_preset: sized
  aligning_moment: whole_steering
sensors: {yaw_rate_noise_deg_s: 0.01, heading_noise_deg: 0.01, lateral_velocity_noise_m_s: 0.005, position_noise_m: 0.01}
base_step_s: 0.001
seed: 1
duration_s: 12
