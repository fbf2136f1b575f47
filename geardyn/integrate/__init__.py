"""Time integration: exact event-driven solver and adaptive RK with events."""

from .result import SaveAt, SimulationError, Status, Trajectory
from .simulate import forcing_period, simulate

__all__ = ["SaveAt", "SimulationError", "Status", "Trajectory", "forcing_period", "simulate"]
