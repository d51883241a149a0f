"""The policy and value networks: MLPs (the paper's 3 x 512), a bounded Gaussian policy."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator


def make_actor(obs_dim: int, action_dim: int, cells: Sequence[int] = (512, 512, 512),
               init_log_std: float | Sequence[float] = -1.0) -> ProbabilisticActor:
    """A ``TanhNormal`` policy on ``"observation"``, its mean near 0 at the start (a zero action
    plays the planner and holds the grasp, see ``residual.py``). ``init_log_std``: the initial
    log-std before the tanh, one for all dimensions or one per dimension (``AgentConfig.init_log_stds``)."""
    net = MLP(in_features=obs_dim, out_features=2 * action_dim, num_cells=list(cells), activation_class=nn.Tanh)
    with torch.no_grad():
        last = net[-1]
        last.weight.mul_(0.01)
        last.bias.zero_()
        # The log-std half of the output starts at init_log_std (scale_mapping="exp" below).
        last.bias[action_dim:] = torch.as_tensor(init_log_std, dtype=last.bias.dtype)
    module = TensorDictModule(nn.Sequential(net, NormalParamExtractor(scale_mapping="exp")),
                              in_keys=["observation"], out_keys=["loc", "scale"])
    spec = Bounded(-1.0, 1.0, shape=(action_dim,), dtype=torch.float32)
    return ProbabilisticActor(module, in_keys=["loc", "scale"], spec=spec, distribution_class=TanhNormal,
                              distribution_kwargs={"low": -1.0, "high": 1.0}, return_log_prob=True)


def make_critic(obs_dim: int, cells: Sequence[int] = (512, 512, 512)) -> ValueOperator:
    net = MLP(in_features=obs_dim, out_features=1, num_cells=list(cells), activation_class=nn.Tanh)
    return ValueOperator(net, in_keys=["observation"])
