"""MAAC: Actor-Attention-Critic for multi-agent RL (Iqbal & Sha, ICML 2019), with continuous actions."""

from __future__ import annotations

from typing import Any, ClassVar

import torch as th
import torch.nn.functional as F
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from stable_baselines3.common.utils import polyak_update

from ..common.buffers import MultiAgentReplayBufferSamples
from ..common.off_policy import MultiAgentOffPolicyAlgorithm
from ..common.sac import EntropyCoefMixin
from .policies import MAACPolicy


class MAAC(EntropyCoefMixin, MultiAgentOffPolicyAlgorithm):
    """Soft actor-critic with MAAC's attention critic: decentralized actors, centralized critics ``Q_i(o, a)``.

    Per gradient step, on a joint batch of ``batch_size`` (time, env copy) samples of all N agents:

    - critic: ``y_i = r_i + gamma (1 - d) [min_k Qbar_i^k(o', a') - alpha log pi(a'_i | o'_i)]`` with
      ``a' ~ pi(.|o')`` for every agent and ``r_i`` the VecEnv reward of agent i (``data.rewards``); loss
      ``1/2 sum_k mean_i,b (Q_i^k(o, a) - y_i)^2 + attention_reg * mean(scores^2)`` (the authors' code
      penalizes the squared attention scores, 1e-3);
    - actor: the reparameterized SAC loss through the attention critic,
      ``mean_i,b [alpha log pi(a_i | o_i) - min_k Q_i^k(o, (a_i, a_-i))]`` with every ``a ~ pi(.|o)`` and
      ``a_-i`` detached in ``Q_i``: agent i's gradient flows through its own action only. The paper's
      counterfactual baseline ``b(o, a_-i)`` serves the score-function gradient of discrete actions; with
      continuous, reparameterized actions it would not change the gradient (it does not depend on ``a_i``),
      so it is left out;
    - targets: polyak averaging with ``tau`` every ``target_update_interval`` gradient steps.

    The paper uses one critic; here ``policy_kwargs={"n_critics": 2}`` (the default) trains twin attention
    critics and takes their minimum (SAC's clipped double Q); ``n_critics=1`` is the paper's single critic.

    :param n_steps: SB3's n-step returns (``OffPolicyAlgorithm(n_steps=...)``): each target sums up to
        ``n_steps`` rewards, discounted, and bootstraps from the step after them with ``gamma^m``
        (``MultiAgentReplayBuffer``); 1 (default) is the one-step target.
    :param ent_coef: the temperature alpha (0.02 by default), or ``"auto"`` / ``"auto_0.1"`` to learn it
        towards ``target_entropy`` (``"auto"``: minus the action size).
    :param attention_reg: weight of the squared-attention-score penalty in the critic loss (0: off).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MAACPolicy": MAACPolicy, "MlpPolicy": MAACPolicy}
    policy: MAACPolicy

    def __init__(self, policy: str | type[MAACPolicy], env: GymEnv | str | None, learning_rate: float | Schedule = 1e-3,
                 buffer_size: int = 1_000_000, learning_starts: int = 1000, batch_size: int = 128,
                 tau: float = 0.005, gamma: float = 0.99, train_freq: int | tuple[int, str] = 1,
                 gradient_steps: int = 1, n_steps: int = 1,
                 ent_coef: str | float = 0.02, target_entropy: str | float = "auto",
                 attention_reg: float = 1e-3, target_update_interval: int = 1,
                 policy_kwargs: dict[str, Any] | None = None, stats_window_size: int = 100,
                 tensorboard_log: str | None = None, verbose: int = 0, seed: int | None = None,
                 device: th.device | str = "auto", _init_setup_model: bool = True) -> None:
        self.ent_coef, self.target_entropy = ent_coef, target_entropy
        self.attention_reg, self.target_update_interval = attention_reg, target_update_interval
        super().__init__(policy, env, learning_rate, policy_kwargs=policy_kwargs, buffer_size=buffer_size,
                         learning_starts=learning_starts, batch_size=batch_size, tau=tau, gamma=gamma,
                         train_freq=train_freq, gradient_steps=gradient_steps, n_steps=n_steps,
                         stats_window_size=stats_window_size, tensorboard_log=tensorboard_log, verbose=verbose,
                         seed=seed, device=device, sde_support=False, _init_setup_model=_init_setup_model)

    def train(self, gradient_steps: int, batch_size: int = 128) -> None:
        """``gradient_steps`` MAAC updates on joint batches of ``batch_size`` (time, copy) samples."""
        self.policy.set_training_mode(True)
        p = self.policy
        optimizers = [p.actor_optimizer, p.critic_optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)
        logs: dict[str, list[float]] = {k: [] for k in ("actor_loss", "critic_loss", "attention_penalty",
                                                        "ent_coef", "ent_coef_loss")}
        for step in range(gradient_steps):
            data: MultiAgentReplayBufferSamples = self.replay_buffer.sample(batch_size)  # type: ignore[union-attr]
            obs, next_obs, actions = data.observations, data.next_observations, data.actions  # (B, N, .)
            not_done = 1.0 - data.dones  # (B, 1)

            a_pi, log_pi = p.actor.action_log_prob(obs)  # (B, N, A), (B, N)
            alpha, ent_coef_loss = self._alpha(log_pi)
            if (value := self._step_alpha(ent_coef_loss)) is not None:
                logs["ent_coef_loss"].append(value)

            with th.no_grad():
                a_next, log_next = p.actor.action_log_prob(next_obs)  # a' ~ pi(.|o'), every agent
                q_next = p.critic_target(next_obs, a_next).min(dim=0).values  # (B, N)
                y = data.rewards + self._discount(data) * not_done * (q_next - alpha * log_next)

            q, penalty = p.critic.evaluate(obs, actions)  # (K, B, N)
            td_loss = 0.5 * sum(F.mse_loss(q_k, y) for q_k in q)
            critic_loss = td_loss + self.attention_reg * penalty
            p.critic_optimizer.zero_grad()
            critic_loss.backward()
            p.critic_optimizer.step()

            with p.frozen_critic():  # the gradient flows through a_i only: a_-i enter Q_i detached
                q_pi = p.critic(obs, a_pi, detach_others=True).min(dim=0).values  # (B, N)
                actor_loss = (alpha * log_pi - q_pi).mean()
                p.actor_optimizer.zero_grad()
                actor_loss.backward()
            p.actor_optimizer.step()

            if step % self.target_update_interval == 0:
                polyak_update(p.critic.parameters(), p.critic_target.parameters(), self.tau)

            logs["actor_loss"].append(actor_loss.item())
            logs["critic_loss"].append(td_loss.item())
            logs["attention_penalty"].append(penalty.item())
            logs["ent_coef"].append(float(alpha))

        self._record_train(gradient_steps, logs)
