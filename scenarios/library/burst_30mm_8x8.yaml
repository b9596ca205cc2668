# yaml-language-server: $schema=schema/scenario.schema.json
schema_version: 1
name: burst_30mm_8x8
description: >
  10-round 30 mm class burst at 200 rounds/min, 60 deg to the left, from the Boxer-like 8x8 driving
  straight at 40 km/h; 8 s.
vehicle: {preset: 8x8_boxer_like}
speed_km_h: 40
manoeuvre: {kind: straight}
turret:
  mode: fixed
  geometry: {ring_centre_x_m: 0.5, ring_centre_y_m: 0.0, ring_centre_z_m: 0.9, trunnion_forward_m: 0.0, trunnion_height_m: 0.0}
  azimuth_deg: 60
firing:
  gun: 30mm_class
  recoil_model: pulse
  events: [{time_s: 2.0, rounds: 10}]
actuator:
  kind: sil
  # the paper's steering sized for this vehicle's steered axles (steering/sizing.py) and its cascade
  plant_preset: 8x8_boxer_like
  control_preset: sized
  aligning_moment: whole_steering
sensors: {yaw_rate_noise_deg_s: 0.01, heading_noise_deg: 0.01, lateral_velocity_noise_m_s: 0.005, position_noise_m: 0.01}
base_step_s: 0.001
seed: 1
duration_s: 8
