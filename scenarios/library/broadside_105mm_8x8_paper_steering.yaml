# yaml-language-server: $schema=schema/scenario.schema.json
# The flagship with the paper's rig steering instead of the steering sized for the 8x8 (steering/sizing.py):
# the differences between the two files are the actuator section and the PID's wheel gain for it.
schema_version: 1
name: broadside_105mm_8x8_paper_steering
description: >
  The flagship (8x8_boxer_like at 40 km/h straight, one 105 mm class round at 90 deg azimuth at
  t = 2 s) on the paper's rig steering (plant paper, cascade sils, a steering damper against its
  shimmy) instead of the steering sized for the 8x8.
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
  plant_preset: paper
  control_preset: sils
  aligning_moment: whole_steering
  # Steering damper at the road wheel. Without it the paper's wheel on K_SL = 15.5 kN m/rad shimmies
  # under the 8x8's relaxed aligning stiffness (52.8 kN m/rad): linear mode 7.3 Hz growing at
  # +6.4 1/s at 40 km/h, a +-22 deg limit cycle once the cascade saturates. 800 N m s/rad gives
  # damping ratio 0.23 (see scenarios/NOTES.md).
  plant_overrides: {wheel_damping_nm_s_per_rad: 800.0}
driver:
  preset: default
controllers:
  preset: default
  # The PID's P term on the road-wheel angle error (foma_control/MODEL_NOTES.md): this steering yields
  # to the aligning moment (the shot deflects its wheel 1.2 deg, then the moment swings it to +0.95 deg);
  # every cell is at least equal to driver_only from 1.5 to 3.5, 2.5 is the middle.
  overrides: {pid.wheel_gain: 2.5}
sensors:
  yaw_rate_noise_deg_s: 0.01     # tactical-grade gyro at the 200 Hz FOMA rate
  heading_noise_deg: 0.01        # INS heading
  lateral_velocity_noise_m_s: 0.005
  position_noise_m: 0.01         # INS/GNSS position relative to the path
variants: [driver_only, foma_pid, foma_lqr, foma_ff, foma_mpc, ideal_actuator]
duration_s: 10
base_step_s: 0.001
seed: 1
