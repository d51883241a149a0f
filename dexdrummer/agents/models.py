"""The policy and value networks: MLPs (the paper's 3 x 512), a bounded Gaussian policy."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator


def _policy_mlp(obs_dim: int, action_dim: int, cells: Sequence[int], init_log_std) -> MLP:
    """An MLP to ``2 * action_dim`` (mean, log-std), the mean near 0 and the log-std at
    ``init_log_std`` at the start."""
    net = MLP(in_features=obs_dim, out_features=2 * action_dim, num_cells=list(cells), activation_class=nn.Tanh)
    with torch.no_grad():
        last = net[-1]
        last.weight.mul_(0.01)
        last.bias.zero_()
        # The log-std half of the output starts at init_log_std (scale_mapping="exp" below).
        last.bias[action_dim:] = torch.as_tensor(init_log_std, dtype=last.bias.dtype)
    return net


class GroupedPolicyNet(nn.Module):
    """One MLP per group of action dimensions (the arm residual's, the fingers'), on the same
    observation, their means and log-stds put back in the action's order.

    Why: with the reactive grasp the fingers explore with a std 20x below the arm's (a wider one
    drops the stick), so a shared network's step that moves the fingers' mean a little is a large
    KL, and the KL-steered learning rate, set by the fingers, starved the arm: on the full kit the
    policy's rate sat at 1e-7-9e-6 with the fingers against 7e-7-2e-4 without them (docs/training.md).
    Apart, each group has its own parameters, and ``PPOLearner`` its own learning rate.
    The paper's controller is two policies too: a residual on the arm, a dexterous one on the fingers.
    """

    def __init__(self, obs_dim: int, groups: Sequence[str], cells: Sequence[int], init_log_std: Sequence[float]):
        super().__init__()
        groups, stds = list(groups), torch.as_tensor(init_log_std, dtype=torch.float32).expand(len(groups))
        self.names = sorted(set(groups), key=groups.index)
        index = {g: [i for i, x in enumerate(groups) if x == g] for g in self.names}
        self.nets = nn.ModuleDict({g: _policy_mlp(obs_dim, len(index[g]), cells, stds[index[g]]) for g in self.names})
        # Group outputs, concatenated in self.names order, back to the action's order.
        order = torch.tensor([i for g in self.names for i in index[g]])
        self.register_buffer("to_action", torch.argsort(order), persistent=False)
        self.index = {g: torch.tensor(ix) for g, ix in index.items()}

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        outs = [self.nets[g](observation) for g in self.names]
        loc = torch.cat([o[..., : o.shape[-1] // 2] for o in outs], -1)[..., self.to_action]
        log_std = torch.cat([o[..., o.shape[-1] // 2:] for o in outs], -1)[..., self.to_action]
        return torch.cat([loc, log_std], -1)


def make_actor(obs_dim: int, action_dim: int, cells: Sequence[int] = (512, 512, 512),
               init_log_std: float | Sequence[float] = -1.0, groups: Sequence[str] | None = None) -> ProbabilisticActor:
    """A ``TanhNormal`` policy on ``"observation"``, its mean near 0 at the start (a zero action
    plays the planner and holds the grasp, see ``residual.py``). ``init_log_std``: the initial
    log-std before the tanh, one for all dimensions or one per dimension (``AgentConfig.init_log_stds``).
    ``groups``: a name per action dimension (``AgentConfig.action_groups``) for one network per
    group (``GroupedPolicyNet``); None or a single name: one network for all."""
    if groups is not None and len(groups) != action_dim:
        raise ValueError(f"{len(groups)} action groups for {action_dim} action dimensions")
    if groups is None or len(set(groups)) == 1:
        net = _policy_mlp(obs_dim, action_dim, cells, init_log_std)
    else:
        net = GroupedPolicyNet(obs_dim, groups, cells, init_log_std)
    module = TensorDictModule(nn.Sequential(net, NormalParamExtractor(scale_mapping="exp")),
                              in_keys=["observation"], out_keys=["loc", "scale"])
    spec = Bounded(-1.0, 1.0, shape=(action_dim,), dtype=torch.float32)
    return ProbabilisticActor(module, in_keys=["loc", "scale"], spec=spec, distribution_class=TanhNormal,
                              distribution_kwargs={"low": -1.0, "high": 1.0}, return_log_prob=True)


def policy_groups(actor) -> dict[str, tuple[list, torch.Tensor | None]]:
    """The actor's parameter groups: name -> (parameters, the action dimensions they drive; None:
    all). One ``"policy"`` group for a single network."""
    for net in actor.modules():
        if isinstance(net, GroupedPolicyNet):
            return {g: (list(net.nets[g].parameters()), net.index[g]) for g in net.names}
    return {"policy": (list(actor.parameters()), None)}


def make_critic(obs_dim: int, cells: Sequence[int] = (512, 512, 512)) -> ValueOperator:
    net = MLP(in_features=obs_dim, out_features=1, num_cells=list(cells), activation_class=nn.Tanh)
    return ValueOperator(net, in_keys=["observation"])
