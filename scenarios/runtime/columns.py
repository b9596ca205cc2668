"""Trace columns of a run (SI, unit in every name): one definition for the loop and the run-folder reader.

Kept free of compiled code so that reading a run folder does not load the loop.
"""

#: columns of ``traces/<variant>.csv``
TRACE_COLUMNS = (
    "time_s", "x_m", "y_m", "heading_rad", "lateral_velocity_m_s", "yaw_rate_rad_s", "yaw_rate_ref_rad_s",
    "sideslip_rad", "lateral_accel_m_s2", "driver_wheel_angle_rad", "foma_correction_rad",
    "wheel_angle_cmd_rad", "wheel_angle_rad", "column_angle_rad", "motor_voltage_v", "motor_current_a",
    "recoil_force_n", "dist_fx_n", "dist_fy_n", "dist_mz_nm",
)
#: further columns kept in memory for the metrics (not written to the CSV)
EXTRA_COLUMNS = (
    "heading_ref_rad", "heading_dev_rad", "lateral_dev_m", "x_ref_m", "y_ref_m", "lateral_velocity_ref_m_s",
    "aligning_moment_nm", "foma_correction_raw_rad",
)
ALL_COLUMNS = TRACE_COLUMNS + EXTRA_COLUMNS
COL = {name: i for i, name in enumerate(ALL_COLUMNS)}
N_COLUMNS = len(ALL_COLUMNS)
