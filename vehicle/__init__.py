"""Multi-axle yaw-plane vehicle model."""
