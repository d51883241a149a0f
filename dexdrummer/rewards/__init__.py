"""Contact-targeted rewards as composable TorchRL transforms (the paper's Table I)."""

from dexdrummer.rewards.compose import make_reward
from dexdrummer.rewards.curriculum import ContactCurriculum
from dexdrummer.rewards.randomization import ObservationNoise, apply_randomization
from dexdrummer.rewards.terms import (TERMS, ArmEnergyPenalty, DrumHitReward, FingertipContactReward,
                                      FulcrumReward, RewardTerm, TrajectoryReward, tolerance)

__all__ = ["TERMS", "ContactCurriculum", "ObservationNoise", "ArmEnergyPenalty", "DrumHitReward", "FingertipContactReward", "FulcrumReward", "RewardTerm",
           "TrajectoryReward", "apply_randomization", "make_reward", "tolerance"]
