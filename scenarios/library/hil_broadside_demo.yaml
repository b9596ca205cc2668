# yaml-language-server: $schema=schema/scenario.schema.json
# HIL demonstration: the flagship shot over the rig link (foma hil; foma run gives its SIL twin).
schema_version: 1
name: hil_broadside_demo
description: >
  Flagship shot over the emulated rig: 8x8_boxer_like at 40 km/h straight, one 105 mm class round at
  90 deg azimuth at t = 2 s, 6 s; driver only and FOMA LQR + fire-control feedforward. Run with
  foma hil scenarios/library/hil_broadside_demo.yaml --bus virtual:rig (by default the emulated rig
  with backlash, link friction, encoder quantisation and dead time; --rig emulated-ideal for the
  exact bench; hil/NOTES.md).
vehicle:
  preset: 8x8_boxer_like
speed_km_h: 40
manoeuvre:
  kind: straight
turret:
  mode: fixed
  # as in broadside_105mm_8x8.yaml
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
  plant_preset: paper
  control_preset: sils
  aligning_moment: whole_steering
  # steering damper against the road-wheel shimmy (scenarios/NOTES.md); on the emulated rig too
  plant_overrides: {wheel_damping_nm_s_per_rad: 800.0}
driver:
  preset: default
controllers:
  preset: default
sensors:
  yaw_rate_noise_deg_s: 0.01
  heading_noise_deg: 0.01
  lateral_velocity_noise_m_s: 0.005
  position_noise_m: 0.01
variants: [driver_only, foma_ff]
duration_s: 6
base_step_s: 0.001
seed: 1
