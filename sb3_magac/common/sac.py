"""What the SAC-style algorithms here share: the temperature alpha (fixed or learned), frozen critics, and
the policies' agent layout.

MAGAC (eqs. 9-16 of the paper) and MAAC both use SAC's entropy term ``alpha log pi(a|s)``; alpha is a
float (the paper's Table 1: 0.02) or learned towards ``target_entropy`` (SAC's automatic adjustment).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator, Sequence

import numpy as np
import torch as th
from torch import nn


class EntropyCoefMixin:
    """``ent_coef``: a float, ``"auto"`` or ``"auto_<init>"``; ``target_entropy``: a float or ``"auto"``
    (minus the action size). ``_setup_model`` sets them up; ``train`` calls ``_alpha(log_prob)``."""

    ent_coef: str | float
    target_entropy: str | float
    log_ent_coef: th.Tensor | None
    ent_coef_optimizer: th.optim.Optimizer | None

    def _setup_model(self) -> None:
        super()._setup_model()  # type: ignore[misc]
        self._setup_entropy()

    def _setup_entropy(self) -> None:
        self.log_ent_coef, self.ent_coef_optimizer = None, None
        if self.target_entropy == "auto":
            self.target_entropy = -float(np.prod(self.action_space.shape))  # type: ignore[attr-defined]
        self.target_entropy = float(self.target_entropy)
        if isinstance(self.ent_coef, str):
            if not self.ent_coef.startswith("auto"):
                raise ValueError(f"ent_coef must be a float, 'auto' or 'auto_<init>', got {self.ent_coef!r}")
            init = float(self.ent_coef.split("_")[1]) if "_" in self.ent_coef else 1.0
            if not init > 0:
                raise ValueError(f"ent_coef {self.ent_coef!r}: the initial temperature must be > 0 (it is learned "
                                 "as its log), e.g. 'auto_0.1'")
            device = self.device  # type: ignore[attr-defined]
            self.log_ent_coef = th.log(th.full((1,), init, device=device)).requires_grad_(True)
            self.ent_coef_optimizer = th.optim.Adam([self.log_ent_coef], lr=self.lr_schedule(1))  # type: ignore
        else:
            self.ent_coef_tensor = th.tensor(float(self.ent_coef), device=self.device)  # type: ignore[attr-defined]

    def _alpha(self, log_prob: th.Tensor) -> tuple[th.Tensor, th.Tensor | None]:
        """The temperature, and its loss when it is learned: ``-log_alpha (log pi + target_entropy)``."""
        if self.log_ent_coef is None:
            return self.ent_coef_tensor, None
        loss = -(self.log_ent_coef * (log_prob.detach() + self.target_entropy)).mean()
        return self.log_ent_coef.detach().exp(), loss

    def _step_alpha(self, loss: th.Tensor | None) -> float | None:
        """One optimizer step on the temperature's loss (when it is learned); the loss value."""
        if loss is None or self.ent_coef_optimizer is None:
            return None
        self.ent_coef_optimizer.zero_grad()
        loss.backward()
        self.ent_coef_optimizer.step()
        return loss.item()

    def _record_train(self, gradient_steps: int, logs: dict[str, list[float]]) -> None:
        """Log the means of one ``train`` call's losses under ``train/``."""
        self._n_updates += gradient_steps  # type: ignore[attr-defined]
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")  # type: ignore[attr-defined]
        for key, values in logs.items():
            if values:
                self.logger.record(f"train/{key}", float(np.mean(values)))  # type: ignore[attr-defined]

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "ent_coef_tensor"]  # type: ignore[misc]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        """The policy with its actor and critic optimizers, and the learned temperature when there is one."""
        state_dicts = ["policy", "policy.actor_optimizer", "policy.critic_optimizer"]
        if self.ent_coef_optimizer is not None:
            return [*state_dicts, "ent_coef_optimizer"], ["log_ent_coef"]
        return state_dicts, []


@contextlib.contextmanager
def frozen(modules: Iterable[nn.Module]) -> Iterator[None]:
    """No weight gradients for ``modules`` inside (an actor loss needs only ``dQ/da`` of its critics)."""
    params = [q for m in modules for q in m.parameters() if q.requires_grad]
    for q in params:
        q.requires_grad_(False)
    try:
        yield
    finally:
        for q in params:
            q.requires_grad_(True)


class AgentLayoutMixin:
    """A policy's agent layout as runtime state (N is not a weight): ``set_agent_layout`` and ``joint``."""

    class_obs_dims: list[int]

    def set_agent_layout(self, agent_classes: Sequence[int]) -> None:
        """Tell the policy the class of each of the N agents it will see."""
        agent_classes = [int(c) for c in agent_classes]
        if max(agent_classes) >= len(self.class_obs_dims):
            raise ValueError(f"agent classes {agent_classes} but the policy has {len(self.class_obs_dims)} "
                             f"class encoder(s) (class_obs_dims={self.class_obs_dims})")
        self.agent_classes = agent_classes
        self.n_agents = len(agent_classes)
        self.class_index = [th.tensor([i for i, k in enumerate(agent_classes) if k == c], dtype=th.long)
                            for c in range(len(self.class_obs_dims))]

    def joint(self, obs: th.Tensor) -> th.Tensor:
        """Group flat slots ``(B * N, D)`` into joint samples ``(B, N, D)``."""
        if obs.dim() == 3:
            return obs
        if obs.shape[0] % self.n_agents:
            raise ValueError(f"{obs.shape[0]} observations are not a whole number of groups of "
                             f"{self.n_agents} agents: the policy acts on every agent's observation at once; "
                             "pass (N, D) for one env copy or (n_envs * N, D), slots env-major; for an env "
                             "of another N, model.set_env(env) first (or load(path, env=env))")
        return obs.reshape(-1, self.n_agents, obs.shape[-1])
