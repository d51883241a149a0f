"""Contact-targeted rewards as composable TorchRL transforms (the paper's Table I)."""

from dexdrummer.rewards.compose import make_reward
from dexdrummer.rewards.curriculum import ContactCurriculum
from dexdrummer.rewards.randomization import ObservationNoise
from dexdrummer.rewards.terms import (TERMS, ArmEnergyPenalty, DrumHitReward, FingertipContactReward,
                                      FulcrumReward, RewardTerm, TrajectoryReward, tolerance)

__all__ = ["TERMS", "ContactCurriculum", "ObservationNoise", "ArmEnergyPenalty", "DrumHitReward", "FingertipContactReward", "FulcrumReward", "RewardTerm",
           "TrajectoryReward", "make_reward", "tolerance"]
