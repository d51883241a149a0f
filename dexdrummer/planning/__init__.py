"""The high level: hand assignment, stick motion plans, arm trajectories. No composer imports."""

from dexdrummer.planning.types import ArmPlan, StickPlan

__all__ = ["ArmPlan", "StickPlan"]
