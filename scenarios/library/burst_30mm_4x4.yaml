# yaml-language-server: $schema=schema/scenario.schema.json
schema_version: 1
name: burst_30mm_4x4
description: >
  5-round 30 mm class burst at 90 deg from the generic 12 t 4x4 at 50 km/h in a 3.5 m lane change;
  8 s.
vehicle: {preset: 4x4_generic}
speed_km_h: 50
manoeuvre: {kind: lane_change, start_m: 20.0, length_m: 40.0, offset_m: 3.5}
turret:
  mode: fixed
  # turret ring 0.2 m ahead of and trunnion 0.7 m above the CG (assumed for a 12 t hull)
  geometry: {ring_centre_x_m: 0.2, ring_centre_y_m: 0.0, ring_centre_z_m: 0.7, trunnion_forward_m: 0.0, trunnion_height_m: 0.0}
  azimuth_deg: 90
firing:
  gun: 30mm_class
  recoil_model: pulse
  events: [{time_s: 3.0, rounds: 5}]
actuator:
  kind: sil
  # the paper's steering sized for this vehicle's steered axles (steering/sizing.py) and its cascade
  plant_preset: 4x4_generic
  control_preset: sized
  aligning_moment: whole_steering
sensors: {yaw_rate_noise_deg_s: 0.01, heading_noise_deg: 0.01, lateral_velocity_noise_m_s: 0.005, position_noise_m: 0.01}
base_step_s: 0.001
seed: 1
duration_s: 8
