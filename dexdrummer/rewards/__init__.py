"""Contact-targeted rewards as composable TorchRL transforms (the paper's Table I)."""

from dexdrummer.rewards.compose import make_reward
from dexdrummer.rewards.terms import (TERMS, ArmEnergyPenalty, DrumHitReward, FingertipContactReward,
                                      FulcrumReward, RewardTerm, TrajectoryReward, tolerance)

__all__ = ["TERMS", "ArmEnergyPenalty", "DrumHitReward", "FingertipContactReward", "FulcrumReward", "RewardTerm",
           "TrajectoryReward", "make_reward", "tolerance"]
