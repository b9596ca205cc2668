"""Outer yaw-rejection (FOMA) controllers and the driver model."""
