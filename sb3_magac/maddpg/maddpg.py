"""MADDPG (Lowe et al. 2017): deterministic actors, one centralized critic per agent on all agents'
observations and actions; the paper's baseline."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from stable_baselines3.common.utils import polyak_update

from ..common.buffers import MultiAgentReplayBufferSamples
from ..common.off_policy import AgentLayout, MultiAgentOffPolicyAlgorithm
from .policies import MADDPGPolicy, clip_grad_norm_per_net


class MADDPG(MultiAgentOffPolicyAlgorithm):
    """Multi-Agent DDPG: agent i's actor ``mu_i(o_i)`` follows ``dQ_i/da_i`` of its centralized critic
    ``Q_i(o_1..o_N, a_1..a_N)``, which is trained on one-step TD targets from the target actors and critics.

    The critic input has ``N * (obs_dim + action_dim)`` entries, so a model is tied to its N: with
    separate networks it refuses an env with another N (``ValueError`` in ``set_env`` / ``load``); with
    shared ones the actor can act at another N (when observation sizes match) but ``train`` refuses.

    ``share_parameters`` defaults to ``False``: the original MADDPG trains separate actor and critic
    networks per agent, and the paper compares against MADDPG as published (its Table 1 changes only the
    common settings: lr 1e-3 for actor and critic, batch 128, buffer 1e6, gamma 0.99, 128-unit layers).

    Settings from the original MADDPG where the paper gives none: ``tau=0.01``, gradient norms clipped at
    0.5 per agent (``max_grad_norm``). Exploration: Gaussian noise of std ``action_noise_std`` added to the
    actor's action in the [-1, 1] space the policy outputs (SB3 TD3's convention), clipped to [-1, 1];
    SB3 rescales to the env's bounds (mpe2: [0, 1], so 0.1 there is 0.05 in env units).

    :param n_steps: SB3's n-step returns (``OffPolicyAlgorithm(n_steps=...)``): each target sums up to
        ``n_steps`` rewards, discounted, and bootstraps from the step after them with ``gamma^m``
        (``MultiAgentReplayBuffer``); 1 (default) is the one-step target.
    :param action_noise_std: std of the Gaussian exploration noise, in the policy's [-1, 1] action space.
    :param share_parameters: one actor and one critic for all (homogeneous) agents instead of one per agent;
        stored in ``policy_kwargs`` (it defines the weights), so it can also be given there.
    :param max_grad_norm: clip each agent's actor and critic gradient norms to this (``None``: no clipping).
    :param global_reward: what critic i learns: ``"reward"`` (agent i's VecEnv reward, default; on cover,
        team + the agent's collisions) or ``"team"`` (the ``team_reward`` info).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MADDPGPolicy": MADDPGPolicy, "MlpPolicy": MADDPGPolicy}
    policy: MADDPGPolicy
    sized_for_n = True

    def __init__(self, policy: str | type[MADDPGPolicy], env: GymEnv | str | None,
                 learning_rate: float | Schedule = 1e-3, buffer_size: int = 1_000_000, learning_starts: int = 1000,
                 batch_size: int = 128, tau: float = 0.01, gamma: float = 0.99, train_freq: int | tuple[int, str] = 1,
                 gradient_steps: int = 1, n_steps: int = 1,
                 action_noise_std: float = 0.1, share_parameters: bool = False,
                 max_grad_norm: float | None = 0.5, global_reward: str = "reward",
                 policy_kwargs: dict[str, Any] | None = None, stats_window_size: int = 100,
                 tensorboard_log: str | None = None, verbose: int = 0, seed: int | None = None,
                 device: th.device | str = "auto", _init_setup_model: bool = True) -> None:
        if global_reward not in ("reward", "team"):
            raise ValueError(f"unknown global_reward {global_reward!r}; use 'reward' or 'team'")
        policy_kwargs = dict(policy_kwargs or {})
        if share_parameters:
            if policy_kwargs.get("share_parameters", True) is False:
                raise ValueError("share_parameters=True, but policy_kwargs says share_parameters=False")
            policy_kwargs["share_parameters"] = True
        policy_kwargs.setdefault("share_parameters", False)
        self.share_parameters = bool(policy_kwargs["share_parameters"])
        self.action_noise_std, self.max_grad_norm, self.global_reward = action_noise_std, max_grad_norm, global_reward
        super().__init__(policy, env, learning_rate, policy_kwargs=policy_kwargs, buffer_size=buffer_size,
                         learning_starts=learning_starts, batch_size=batch_size, tau=tau, gamma=gamma,
                         train_freq=train_freq, gradient_steps=gradient_steps, n_steps=n_steps,
                         stats_window_size=stats_window_size, tensorboard_log=tensorboard_log, verbose=verbose,
                         seed=seed, device=device, sde_support=False, _init_setup_model=_init_setup_model)

    def _check_layout(self, layout: AgentLayout) -> None:
        super()._check_layout(layout)
        n = int(self.policy_kwargs.get("n_agents", layout.num_agents))
        if not self.policy_kwargs.get("share_parameters", False) and layout.num_agents != n:
            raise ValueError(f"this MADDPG model has separate networks for {n} agents and the env has "
                             f"{layout.num_agents}: train a model for {layout.num_agents} agents "
                             "(its critics' input grows with N)")

    def _sample_action(self, learning_starts: int, action_noise: Any = None,
                       n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """SB3's warm-up / policy action, plus Gaussian exploration noise in [-1, 1] after the warm-up."""
        action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
        if self.action_noise_std > 0 and self.num_timesteps >= learning_starts:
            noise = self.action_noise_std * np.random.randn(*buffer_action.shape)
            buffer_action = np.clip(buffer_action + noise, -1.0, 1.0).astype(np.float32)
            action = self.policy.unscale_action(buffer_action)
        return action, buffer_action

    def _clip(self, params: Any) -> None:
        if self.max_grad_norm is not None:
            clip_grad_norm_per_net(params, self.max_grad_norm)

    def train(self, gradient_steps: int, batch_size: int = 128) -> None:
        """``gradient_steps`` MADDPG updates (Lowe et al., eqs. 5-6) on joint batches of ``batch_size`` samples.

        Losses are summed over agents: with separate networks that is exactly N independent updates (Adam
        works per parameter); the logged losses are per-agent means.
        """
        p = self.policy
        if self.layout.num_agents != p.n_agents:
            raise ValueError(f"the centralized critics were built for {p.n_agents} agents; this env has "
                             f"{self.layout.num_agents}: MADDPG trains only at the N it was built for")
        p.set_training_mode(True)
        self._update_learning_rate([p.actor_optimizer, p.critic_optimizer])
        n = p.n_agents
        actor_losses, critic_losses = [], []
        for _ in range(gradient_steps):
            data: MultiAgentReplayBufferSamples = self.replay_buffer.sample(batch_size)  # type: ignore[union-attr]
            obs, actions, next_obs = data.observations, data.actions, data.next_observations  # (B, N, D / A)
            rewards = data.team_rewards if self.global_reward == "team" else data.rewards  # (B, N)

            with th.no_grad():
                # y_i = r_i + gamma Q'_i(x', mu'_1(o'_1), ..., mu'_N(o'_N))
                next_actions = p.actor_target(next_obs)  # (B, N, A)
                y = rewards + self._discount(data) * (1.0 - data.dones) * p.critic_target(next_obs, next_actions)

            # critic i: min (Q_i(x, a_1..a_N) - y_i)^2, the actions as stored
            critic_loss = ((p.critic(obs, actions) - y) ** 2).mean(dim=0).sum()
            p.critic_optimizer.zero_grad()
            critic_loss.backward()
            self._clip(p.critic.parameters())
            p.critic_optimizer.step()

            # actor i: max Q_i(x, a_1, ..., mu_i(o_i), ..., a_N), the other agents' actions as stored
            with p.frozen_critic():
                actor_loss = -p.critic(obs, actions, own_actions=p.actor(obs)).mean(dim=0).sum()
                p.actor_optimizer.zero_grad()
                actor_loss.backward()
            self._clip(p.actor.parameters())
            p.actor_optimizer.step()

            polyak_update(p.critic.parameters(), p.critic_target.parameters(), self.tau)
            polyak_update(p.actor.parameters(), p.actor_target.parameters(), self.tau)
            actor_losses.append(actor_loss.item() / n)
            critic_losses.append(critic_loss.item() / n)

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/actor_loss", float(np.mean(actor_losses)))
        self.logger.record("train/critic_loss", float(np.mean(critic_losses)))

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "policy.actor_optimizer", "policy.critic_optimizer"], []
