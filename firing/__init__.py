"""Gun recoil loads, turret kinematics and the load path to the vehicle CG."""
