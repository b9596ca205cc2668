# yaml-language-server: $schema=schema/scenario.schema.json
schema_version: 1
name: low_friction_105mm_8x8
description: >
  105 mm class round at 90 deg from the Boxer-like 8x8 at 40 km/h after driving from dry asphalt
  onto a wet, muddy track (friction scale 1.0 to 0.35 at 1.0 s); physical recoil mechanism; 10 s.
vehicle: {preset: 8x8_boxer_like}
speed_km_h: 40
road:
  changes: [{time_s: 1.0, friction_scale: 0.35}]
manoeuvre: {kind: straight}
turret:
  mode: fixed
  geometry: {ring_centre_x_m: 0.5, ring_centre_y_m: 0.0, ring_centre_z_m: 0.9, trunnion_forward_m: 0.0, trunnion_height_m: 0.0}
  azimuth_deg: 90
firing:
  gun: 105mm_class
  recoil_model: mechanism
  events: [{time_s: 2.0}]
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
