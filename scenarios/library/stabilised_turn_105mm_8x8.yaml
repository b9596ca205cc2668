# yaml-language-server: $schema=schema/scenario.schema.json
schema_version: 1
name: stabilised_turn_105mm_8x8
description: >
  Turret stabilised on a fixed world bearing (90 deg, to the left of the start direction) while the
  Boxer-like 8x8 turns right on a 60 m radius at 30 km/h; 105 mm class round at 4 s; 10 s.
vehicle: {preset: 8x8_boxer_like}
speed_km_h: 30
manoeuvre: {kind: constant_radius, entry_length_m: 10.0, radius_m: 60.0, direction: right}
turret:
  mode: stabilised
  geometry: {ring_centre_x_m: 0.5, ring_centre_y_m: 0.0, ring_centre_z_m: 0.9, trunnion_forward_m: 0.0, trunnion_height_m: 0.0}
  bearing_deg: 90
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
duration_s: 10
