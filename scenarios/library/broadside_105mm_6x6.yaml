# yaml-language-server: $schema=schema/scenario.schema.json
schema_version: 1
name: broadside_105mm_6x6
description: >
  105 mm class round at 90 deg from the generic 20 t 6x6 (a light 105 mm fire-support vehicle) at
  40 km/h straight; 10 s.
vehicle: {preset: 6x6_generic}
speed_km_h: 40
manoeuvre: {kind: straight}
turret:
  mode: fixed
  # turret ring 0.3 m ahead of and trunnion 0.8 m above the CG (assumed for a 20 t hull)
  geometry: {ring_centre_x_m: 0.3, ring_centre_y_m: 0.0, ring_centre_z_m: 0.8, trunnion_forward_m: 0.0, trunnion_height_m: 0.0}
  azimuth_deg: 90
firing:
  gun: 105mm_class
  recoil_model: pulse
  events: [{time_s: 2.0}]
actuator:
  kind: sil
  # the paper's steering sized for this vehicle's steered axles (steering/sizing.py) and its cascade
  plant_preset: 6x6_generic
  control_preset: sized
  aligning_moment: whole_steering
sensors: {yaw_rate_noise_deg_s: 0.01, heading_noise_deg: 0.01, lateral_velocity_noise_m_s: 0.005, position_noise_m: 0.01}
base_step_s: 0.001
seed: 1
duration_s: 10
