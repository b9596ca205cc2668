description: >
  Electronically actuated Pitman arm steering of Aparow et al. (2016), Int. J. Vehicular
  Technology 2175204. Values from the paper's Table 1 and section 2.2 where given; every other
  value is assumed with its reason (see steering/MODEL_NOTES.md for the model deviations).

armature_resistance_ohm: {value: 0.1, source: "paper section 2.2 (R_a)"}
armature_inductance_h: {value: 1.0e-4, source: "paper section 2.2 (L_a)"}
back_emf_constant_v_s_per_rad: {value: 0.0533, source: "paper section 2.2 (K_b)"}
torque_constant_nm_per_a: {value: 0.0533, source: "assumed: K_t = K_b, which holds for an ideal DC motor in SI units (DESIGN.md section 3)"}
motor_gear_ratio: {value: 5.333333333333333, source: "paper section 2.2 (N1 = 16:3)"}
motor_inertia_kgm2: {value: 1.0e-3, source: "assumed: inside the 4e-4..6e-3 kg m^2 range of published steering-rig motors (DESIGN.md section 3)"}
motor_damping_nm_s_per_rad: {value: 1.0e-4, source: "assumed: bearing and brush drag of a ~1 kW brushed motor, small against the back-EMF damping K_t*K_b/R_a = 0.028 N m s/rad"}
supply_voltage_v: {value: 24.0, source: "assumed: 24 V vehicle electrical system of military vehicles (NATO STANAG 4074 class); the paper gives no supply voltage"}
mesh_stiffness_nm_per_rad: {value: 2.0e4, source: "assumed: torsional stiffness of the motor gear stage seen at the column, same order as K_sc (42 kN m/rad); needed to represent backlash (MODEL_NOTES D5)"}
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

linkage_mass_kg: {value: 10.0, source: "assumed: Project Chrono HMMWV steering link 3.7-9.1 kg plus Pitman arm 1.6-2.3 kg (DESIGN.md section 3)"}
linkage_damping_n_s_per_m: {value: 100.0, source: "assumed: ball-joint and bushing damping of the drag link, light against the linkage spring"}
linkage_coulomb_friction_n: {value: 0.5, source: "paper Table 1 (C_SL)"}
linkage_friction_smoothing_m_s: {value: 5.0e-3, source: "assumed: tanh regularisation speed of the linkage Coulomb friction (as column_friction_smoothing_rad_s)"}
linkage_ratio_m_per_rad: {value: 0.2, source: "paper Table 1 steering arm length l_s = 0.2 m, used as N_M (linkage travel per road-wheel radian, eq. 13)"}
linkage_stiffness_nm_per_rad: {value: 15500.0, source: "paper Table 1 (K_SL)"}

wheel_inertia_kgm2: {value: 12.0, source: "assumed: one heavy road wheel (220 kg wheel and tyre, Project Chrono MROLE) with a 0.23 m radius of gyration about the steering axis"}
wheel_damping_nm_s_per_rad: {value: 150.0, source: "assumed: kingpin bearing and tyre scrub damping, about 17 % of critical for the K_SL/J_fw mode"}
wheel_coulomb_friction_nm: {value: 8.0, source: "assumed: kingpin bearing friction under a 4.5 t wheel load (paper's C_fw has no value)"}
wheel_friction_smoothing_rad_s: {value: 0.02, source: "assumed: tanh regularisation speed of the kingpin Coulomb friction (as column_friction_smoothing_rad_s)"}
wheel_stiffness_nm_per_rad: {value: 2000.0, source: "assumed: self-centring stiffness from kingpin inclination (wheel load times a few cm of lift per radian)"}

return_pressure_pa: {value: 0.0, source: "paper Table 1 (P_o, gauge)"}
pump_flow_m3_s: {value: 2.0e-4, source: "paper Table 1 (Q_s)"}
piston_area_m2: {value: 0.005, source: "paper Table 1 (A_p)"}
cylinder_length_m: {value: 0.15, source: "paper Table 1 (L)"}
piston_lever_m_per_rad: {value: 5.5e-3, source: "assumed: eq. 8 needs a lever; the cylinder length L = 0.15 m spans +-13.5 rad of worm rotation (road wheel +-0.6 rad at 22.5:1), so L/2/13.5 = 5.5 mm/rad (a 35 mm ball-nut lead)"}
orifice_discharge_coefficient: {value: 0.6, source: "paper Table 1 (C_do)"}
fluid_density_kg_m3: {value: 825.0, source: "paper Table 1 (rho)"}
fluid_volume_m3: {value: 8.2e-5, source: "paper Table 1 (V_s), used as the dead volume of each hydraulic node (pump line, each chamber)"}
bulk_modulus_pa: {value: 7.5e8, source: "paper Table 1 (beta_f)"}
orifice_area_max_m2: {value: 2.5e-6, source: "paper Table 1 (A_1, A_2 metering orifice at full opening)"}
orifice_area_leak_m2: {value: 2.5e-7, source: "assumed: closed-valve leakage of 10 % of the full metering area (bounds the pressure rise)"}
valve_closing_twist_rad: {value: 2.0e-3, source: "assumed: twist at which a metering edge is half closed; with the paper's stiff torsion bar (35 kN m/rad) this is 70 N m of torsion-bar torque, the motor's stall torque at the column"}
orifice_transition_pressure_pa: {value: 1.0e5, source: "assumed: laminar-turbulent transition of the regularised orifice law, 1 bar"}
relief_pressure_pa: {value: 1.2e7, source: "assumed: 120 bar relief valve, typical of heavy-vehicle power steering pumps"}
relief_conductance_m3_s_per_pa: {value: 2.0e-10, source: "assumed: the relief valve passes the whole pump flow at 10 bar above its setting"}
piston_flow_in_chambers: {value: false, source: "paper eq. 8: the chamber pressures follow the valve flows alone, no piston displacement flow (MODEL_NOTES D7); so this preset has no pump-flow speed limit"}
replenishing_conductance_m3_s_per_pa: {value: 1.0e-9, source: "assumed: anti-cavitation check valve from the return line into each chamber, passing 6 L/min at 1 bar of suction; used only with piston_flow_in_chambers"}

link_static_friction_n: {value: 0.0, source: "model: no extra link friction on the paper's simulation model; the emulated rig sets it"}
link_coulomb_friction_n: {value: 0.0, source: "model: as link_static_friction_n"}
link_viscous_friction_n_s_per_m: {value: 0.0, source: "model: as link_static_friction_n"}
link_stick_velocity_m_s: {value: 1.0e-4, source: "assumed: Karnopp stick band D_v of the link friction (paper eq. 18)"}
