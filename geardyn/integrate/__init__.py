"""Time integration: exact event-driven solver and adaptive RK with events."""

from .map import Chunk, StroboscopicMap
from .result import SaveAt, SimulationError, Status, Trajectory
from .simulate import forcing_period, simulate

__all__ = ["Chunk", "SaveAt", "SimulationError", "Status", "StroboscopicMap", "Trajectory",
           "forcing_period", "simulate"]
