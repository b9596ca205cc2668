# Written by `python -m steering.sizing`: edit steering/sizing.py, not this file.
description: >
  The paper's Pitman arm steering (plant_paper) sized for the steered axles of 6x6_generic by the
  scaling rule of steering/sizing.py (S1-S6); fields without 'sizing' in their source are the paper preset's.

armature_resistance_ohm: {value: 0.1, source: "paper section 2.2 (R_a)"}
armature_inductance_h: {value: 0.0001, source: "paper section 2.2 (L_a)"}
back_emf_constant_v_s_per_rad: {value: 0.0533, source: "paper section 2.2 (K_b)"}
torque_constant_nm_per_a: {value: 0.0533, source: "assumed: K_t = K_b, which holds for an ideal DC motor in SI units (DESIGN.md section 3)"}
motor_gear_ratio: {value: 5.333333333333333, source: "paper section 2.2 (N1 = 16:3)"}
motor_inertia_kgm2: {value: 0.001, source: "assumed: inside the 4e-4..6e-3 kg m^2 range of published steering-rig motors (DESIGN.md section 3)"}
motor_damping_nm_s_per_rad: {value: 0.0001, source: "assumed: bearing and brush drag of a ~1 kW brushed motor, small against the back-EMF damping K_t*K_b/R_a = 0.028 N m s/rad"}
supply_voltage_v: {value: 24.0, source: "assumed: 24 V vehicle electrical system of military vehicles (NATO STANAG 4074 class); the paper gives no supply voltage"}
mesh_stiffness_nm_per_rad: {value: 20000.0, source: "assumed: torsional stiffness of the motor gear stage seen at the column, same order as K_sc (42 kN m/rad); needed to represent backlash (MODEL_NOTES D5)"}
mesh_damping_nm_s_per_rad: {value: 2.0, source: "assumed: about 5 % of critical damping of the mesh mode (reduced inertia 0.019 kg m^2)"}
backlash_rad: {value: 0.0, source: "model: the paper's simulation model has no backlash; the emulated rig sets it"}
steering_wheel_inertia_kgm2: {value: 0.035, source: "paper Table 1 (J_sw)"}
steering_wheel_damping_nm_s_per_rad: {value: 0.36, source: "paper Table 1 (B_sw)"}
column_stiffness_nm_per_rad: {value: 42000.0, source: "paper Table 1 (K_sc)"}
column_inertia_kgm2: {value: 0.055, source: "paper Table 1 (J_sc)"}
column_damping_nm_s_per_rad: {value: 0.26, source: "paper Table 1 (B_sc)"}
column_coulomb_friction_nm: {value: 0.3, source: "assumed: column bearing and seal friction of a heavy-vehicle column (paper's F_c has no value)"}
column_friction_smoothing_rad_s: {value: 0.1, source: "assumed: tanh regularisation speed of the column Coulomb friction; wide enough that a velocity reversal crosses the band over several 0.1 ms sub-steps, so RK4 keeps its order (MODEL_NOTES N2)"}
universal_joint_angle_rad: {value: 0.3490658503988659, source: "paper section 2.4 and Table 1 (20 deg)"}
torsion_bar_stiffness_nm_per_rad: {value: 35000.0, source: "paper Table 1 (K_tr)"}
torsion_bar_damping_nm_s_per_rad: {value: 1.0, source: "assumed: about 10 % of critical damping of the torsion bar against the linkage mass reflected to the worm (M_L/G^2 = 7.9e-4 kg m^2); without it the 1.06 kHz mode is undamped and the 1 kHz controller excites it"}
worm_gear_ratio: {value: 7.3, source: "assumed: worm reduction chosen so the overall column-to-road-wheel ratio is 22.5:1, the ratio implied by the paper's step steers (90 deg at the steering wheel gives about 4 deg); gearbox ratio worm/sector = 14.6:1, typical of integral heavy-vehicle boxes"}
sector_gear_ratio: {value: 0.5, source: "paper Table 1 (tau_sg), read as Pitman-arm angle per worm-stage output angle"}
forward_efficiency: {value: 0.985, source: "paper Table 1 (eta_f)"}
backward_efficiency: {value: 0.985, source: "paper Table 1 (eta_B)"}
pitman_arm_radius_m: {value: 0.13, source: "assumed: Project Chrono HMMWV Pitman arm radius of about 0.13 m (DESIGN.md section 3)"}
linkage_mass_kg: {value: 10.0, source: "sizing S5: paper value (one linkage) x 1 steered axles"}
linkage_damping_n_s_per_m: {value: 100.0, source: "assumed: ball-joint and bushing damping of the drag link, light against the linkage spring"}
linkage_coulomb_friction_n: {value: 0.5, source: "paper Table 1 (C_SL)"}
linkage_friction_smoothing_m_s: {value: 0.005, source: "assumed: tanh regularisation speed of the linkage Coulomb friction (as column_friction_smoothing_rad_s)"}
linkage_ratio_m_per_rad: {value: 0.2, source: "paper Table 1 steering arm length l_s = 0.2 m, used as N_M (linkage travel per road-wheel radian, eq. 13)"}
linkage_stiffness_nm_per_rad: {value: 296373.3687976781, source: "sizing S1: 1430 N m deflects the wheel 0.25 deg against K_SL + K_al + K_fw (6x6_generic: K_al = 27358 N m/rad at 40 km/h, 2.000 steered wheels, 1 steered axles)"}
wheel_inertia_kgm2: {value: 24.0, source: "sizing S5: paper value (one wheel) x 2.000 steered wheels"}
wheel_damping_nm_s_per_rad: {value: 300.0, source: "sizing S5: paper value (one wheel) x 2.000 steered wheels"}
wheel_coulomb_friction_nm: {value: 16.0, source: "sizing S5: paper value (one wheel) x 2.000 steered wheels"}
wheel_friction_smoothing_rad_s: {value: 0.02, source: "assumed: tanh regularisation speed of the kingpin Coulomb friction (as column_friction_smoothing_rad_s)"}
wheel_stiffness_nm_per_rad: {value: 4000.0, source: "sizing S5: paper value (one wheel) x 2.000 steered wheels"}
return_pressure_pa: {value: 0.0, source: "paper Table 1 (P_o, gauge)"}
pump_flow_m3_s: {value: 0.00042303922021753887, source: "sizing S3: Q_s/A_p = 2 x 25 deg/s at the road wheel (6x6_generic: K_al = 27358 N m/rad at 40 km/h, 2.000 steered wheels, 1 steered axles)"}
piston_area_m2: {value: 0.003924018736371295, source: "sizing S2: holds K_al x 10 deg at 0.667 of the relief pressure, r_p = 0.1235 m/rad (6x6_generic: K_al = 27358 N m/rad at 40 km/h, 2.000 steered wheels, 1 steered axles)"}
cylinder_length_m: {value: 0.15, source: "paper Table 1 (L)"}
piston_lever_m_per_rad: {value: 0.0055, source: "assumed: eq. 8 needs a lever; the cylinder length L = 0.15 m spans +-13.5 rad of worm rotation (road wheel +-0.6 rad at 22.5:1), so L/2/13.5 = 5.5 mm/rad (a 35 mm ball-nut lead)"}
orifice_discharge_coefficient: {value: 0.6, source: "paper Table 1 (C_do)"}
fluid_density_kg_m3: {value: 825.0, source: "paper Table 1 (rho)"}
fluid_volume_m3: {value: 6.435390727648925e-05, source: "sizing S3: paper value x A_p ratio 0.7848"}
bulk_modulus_pa: {value: 750000000.0, source: "paper Table 1 (beta_f)"}
orifice_area_max_m2: {value: 5.287990252719236e-06, source: "sizing S3: paper value x Q_s ratio 2.1152"}
orifice_area_leak_m2: {value: 5.287990252719235e-07, source: "sizing S3: paper value x Q_s ratio 2.1152"}
valve_closing_twist_rad: {value: 0.001, source: "sizing S4: 35 N m of torsion-bar torque on the paper's K_tr half closes an edge"}
orifice_transition_pressure_pa: {value: 100000.0, source: "assumed: laminar-turbulent transition of the regularised orifice law, 1 bar"}
relief_pressure_pa: {value: 15000000.0, source: "sizing: 150 bar, inside the 90-185 bar of commercial-vehicle steering pumps (Hella, brief product information 'hydraulic steering pump')"}
relief_conductance_m3_s_per_pa: {value: 4.230392202175389e-10, source: "sizing S3: paper value x Q_s ratio 2.1152"}
piston_flow_in_chambers: {value: true, source: "sizing S6: the piston's displacement flow is modelled (pump-flow limit)"}
replenishing_conductance_m3_s_per_pa: {value: 2.1151961010876944e-09, source: "sizing S3: paper value x Q_s ratio 2.1152"}
link_static_friction_n: {value: 0.0, source: "model: no extra link friction on the paper's simulation model; the emulated rig sets it"}
link_coulomb_friction_n: {value: 0.0, source: "model: as link_static_friction_n"}
link_viscous_friction_n_s_per_m: {value: 0.0, source: "model: as link_static_friction_n"}
link_stick_velocity_m_s: {value: 0.0001, source: "assumed: Karnopp stick band D_v of the link friction (paper eq. 18)"}
