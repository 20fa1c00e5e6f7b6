"""Sensors as Drake systems: noisy, seeded measurements the controllers fly on."""

from .measurement import MeasuredState, add_sensors
from .params import SensorParams

__all__ = ["MeasuredState", "SensorParams", "add_sensors"]
