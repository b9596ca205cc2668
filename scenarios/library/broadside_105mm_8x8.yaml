# yaml-language-server: $schema=schema/scenario.schema.json
# Flagship: one 105 mm class round fired broadside from the Boxer-like 8x8 at 40 km/h, straight road.
schema_version: 1
name: broadside_105mm_8x8
description: >
  Flagship: 8x8_boxer_like at 40 km/h straight, one 105 mm class round at 90 deg azimuth (gun to the
  left) at t = 2 s, 10 s; compares driver only, FOMA PID, LQR, LQR + fire-control feedforward, the
  receding-horizon FOMA and the
  ideal-actuator bound.
vehicle:
  preset: 8x8_boxer_like
speed_km_h: 40
manoeuvre:
  kind: straight
turret:
  mode: fixed
  # trunnion 0.5 m ahead of the CG (DESIGN.md section 5) and 0.9 m above it (turret roof of a 2.4 m
  # hull over a 1.5 m CG), as in studies/broadside_check.py
  geometry: {ring_centre_x_m: 0.5, ring_centre_y_m: 0.0, ring_centre_z_m: 0.9, trunnion_forward_m: 0.0, trunnion_height_m: 0.0}
  azimuth_deg: 90
  elevation_deg: 0
firing:
  gun: 105mm_class
  recoil_model: pulse
  events:
    - {time_s: 2.0}
actuator:
  kind: sil
  # the paper's steering sized for this vehicle's steered axles (steering/sizing.py) and its cascade
  plant_preset: 8x8_boxer_like
  control_preset: sized
  aligning_moment: whole_steering
driver:
  preset: default
controllers:
  preset: default
sensors:
  yaw_rate_noise_deg_s: 0.01     # tactical-grade gyro at the 200 Hz FOMA rate
  heading_noise_deg: 0.01        # INS heading
  lateral_velocity_noise_m_s: 0.005
  position_noise_m: 0.01         # INS/GNSS position relative to the path
variants: [driver_only, foma_pid, foma_lqr, foma_ff, foma_mpc, ideal_actuator]
duration_s: 10
base_step_s: 0.001
seed: 1
