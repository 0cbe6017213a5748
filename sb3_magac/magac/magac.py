"""MAGAC: Multi-Agent Graph-based soft Actor-Critic (the paper, section 3), and MAGAC-DD with the dual critic."""

from __future__ import annotations

import warnings
from typing import Any, ClassVar

import numpy as np
import torch as th
import torch.nn.functional as F
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from stable_baselines3.common.utils import polyak_update

from ..common.buffers import MultiAgentReplayBufferSamples
from ..common.noise import ColoredNoise, StateNoise
from ..common.off_policy import MultiAgentOffPolicyAlgorithm
from ..common.sac import EntropyCoefMixin
from .policies import GraphPolicy

GLOBAL_REWARDS = ("team", "reward")
LOCAL_BATCHES = ("joint", "per_agent")
NOISE_STATES = ("off", "agent", "copy", "relative")


def td_loss(q: th.Tensor, y: th.Tensor, expectile: float = 0.5) -> th.Tensor:
    """Eqs. 13 and 15's squared TD error ``mean((y - Q)^2)``, or with ``expectile != 0.5`` its asymmetric form
    ``mean(2 |expectile - 1[y < Q]| (y - Q)^2)`` (expectile regression), which equals it at 0.5."""
    if expectile == 0.5:
        return F.mse_loss(q, y)
    delta = y - q
    weight = th.where(delta > 0, 2.0 * expectile, 2.0 * (1.0 - expectile))
    return (weight * delta.pow(2)).mean()


class MAGAC(EntropyCoefMixin, MultiAgentOffPolicyAlgorithm):
    """Graph-based multi-agent SAC with an optional dual critic (MAGAC-DD).

    The actor is trained on ``w1 * (global term) + w2 * (local term)`` (eqs. 9-11), ``w2`` starts at 1 and
    decays by ``decay`` per gradient step (eq. 12). With ``dual_critic=False`` (plain MAGAC) only the global
    critic is trained and used (``w1 = 1, w2 = 0``).

    :param env: a multi-agent VecEnv (``sb3_magac.wrappers.make_vec_env``), or a scenario id such as
        ``"cover-3"``, which makes one copy of it (SB3 makes one Gym env from an id).
    :param n_steps: SB3's n-step returns (``OffPolicyAlgorithm(n_steps=...)``): each target sums up to
        ``n_steps`` rewards, discounted, and bootstraps from the step after them with ``gamma^m``
        (``MultiAgentReplayBuffer``); 1 (default) is the one-step target of eqs. 14 and 16.
    :param ent_coef: the temperature alpha (the paper: 0.02), or ``"auto"`` / ``"auto_0.1"`` to learn it
        towards ``target_entropy`` (``"auto"``: minus the action size).
    :param dual_critic: MAGAC-DD: also train the local critic on individual rewards and mix it in.
    :param decay: eq. 12's factor, ``w2 <- w2 * decay`` per gradient step, in ``(0, 1]``. The paper's Table 1
        says "decay 0.001"; read here as ``1 - decay`` (w2 *= 0.999), see REFERENCE.md. ``decay=1`` keeps
        ``w2 = 1``: the actor follows the local critic (individual rewards) alone, while the global critic is
        still trained on the team reward and, through the shared critic encoder, shapes the features the
        local critic reads (zoo/magac-dd.yml's tag entries; docs/results.md, session 16).
    :param detach_others: the actor loss's ``Q_g(s_i, a)`` reads the other agents' actions detached, so agent
        i's policy gradient comes from its own ``Q_g(s_i, a)`` only (MAAC's rule). Default ``False``: eq. 9's
        gradient through every ``Q_g(s_j, a)`` that ``a_i`` enters. With ``global_reward="reward"`` and
        ``decay < 1`` (the actor moving over to a global critic of individual rewards) set it ``True``: on
        tag-3v1 eq. 9's gradient through the others' actions scored 60.94 +- 53.96, through ``a_i`` alone
        208.03 +- 11.55 (3 seeds each; docs/results.md, session 25). Likewise for plain MAGAC with
        ``global_reward="reward"`` and a critic graph: on cover-10 -625.05 / -646.30 without, -560.72 /
        -540.03 with (seeds 0 / 1; docs/results.md, session 70).
    :param global_reward: what the global critic learns: ``"team"`` (the VecEnv's ``team_reward`` info,
        DESIGN.md's table) or ``"reward"`` (the VecEnv reward: on cover, team + the agent's collisions).
    :param local_batch: what the local critic (eq. 13) and the actor's local term (eq. 10) train on:
        ``"joint"`` (default), the global critic's batch of ``batch_size`` steps of N agents each; or
        ``"per_agent"``, a second batch whose agent j of each row comes from a step of its own
        (``MultiAgentReplayBuffer.sample_per_agent``): ``batch_size * N`` independent agent-transitions, as
        SB3's SAC samples its slots. The global critic (eq. 15) and the actor's global term (eq. 9) keep the
        joint batch, each term of eq. 11 then weighting its own batch's entropy (``w1`` and ``w2``).
        ``"per_agent"`` needs the dual critic and a policy whose features read one agent at a time
        (``GraphPolicy`` with ``n_graph_layers=0``).
    :param train_global_critic: ``False`` skips eqs. 15-16 (the global critic, its target and its update)
        where nothing reads them: MAGAC-DD with ``decay=1`` (``w1 = 0`` for good, so eq. 11 drops ``Q_g``)
        and a global critic that shares no weights with the local one (``critic_encoder=False`` or
        ``encoder_mode="actor"``, and no ``share_critic_layer``). The actor and the local critic then train
        bit for bit as with ``True`` (no random number is drawn for the global critic) in less time; the
        saved global critic stays at its initialisation. Default ``True``: the model stays a full MAGAC-DD,
        whose global critic a later run with ``decay < 1`` can follow.
    :param critic_expectile: not the paper's, an option: the tau of an expectile regression in place of eqs. 13
        and 15's squared TD error, for every critic trained: a TD error ``delta = y - Q`` is weighted
        ``2 * tau`` where ``delta > 0`` and ``2 * (1 - tau)`` where not, so ``tau > 0.5`` learns a critic that
        leans towards the better outcomes of the same (s, a), an optimistic (hysteretic, Matignon et al. 2007)
        critic for cooperative agents whose teammates' exploration makes a coordinated move look worse on
        average than it is; in ``(0, 1)``, default 0.5: the squared error itself, bit for bit.
    :param noise_beta: not the paper's, an option: the exploration noise of the rollouts (after
        ``learning_starts``), ``a = tanh(mean + std * eps)``, takes ``eps`` from colored noise with a
        ``1 / f^beta`` spectrum over each episode of each agent (Eberhard et al. 2023: 1 pink, 2 red, slow
        drifts that carry an agent on a detour for several steps) instead of independent steps. Default 0:
        SB3's sampling, bit for bit. The update (eqs. 9-16) is unchanged; the noise is not saved.
    :param noise_steps: the length of each colored noise sequence, the env's episode length (25, mpe2's
        ``max_cycles``); a slot draws a new sequence at each of its episode starts. With ``noise_state``, how
        long a noise matrix is held (also redrawn at each episode start).
    :param noise_state: not the paper's, an option: ``"agent"`` or ``"copy"`` drives the rollouts'
        ``tanh(mean + std * eps)`` with state-dependent noise (gSDE, Raffin et al. 2022;
        ``common.noise.StateNoise``), ``eps = W^T phi(s_i) / ||phi(s_i)||`` from the actor's last hidden layer
        ``phi`` less its running mean, ``W`` a Gaussian matrix held for an episode: each agent follows a
        randomly perturbed policy. ``"agent"`` draws a ``W`` per agent; ``"copy"`` one per env copy, shared by
        its N agents, so that they deviate together, as one perturbed shared policy (a joint move that
        independent noise rarely makes); ``"relative"`` shares ``W`` too but reads each agent's ``phi`` less
        the mean ``phi`` of its copy's agents, so that their deviations are complementary (they sum to zero
        before ``W``: one agent's move one way goes with another's the other way). Default ``"off"``: SB3's
        sampling; not with ``noise_beta``. The update (eqs. 9-16) is unchanged; the noise is not saved.
    :param decay_start: not the paper's, an option: gradient steps for which eq. 12's decay waits, ``w2``
        held at 1 (the actor on the local critic alone, the global critic trained beside it); from then on
        ``w2 <- w2 * decay`` as in the paper. Default 0: the paper's schedule from the first step.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"GraphPolicy": GraphPolicy}
    policy: GraphPolicy

    def __init__(self, policy: str | type[GraphPolicy], env: GymEnv | str | None,
                 learning_rate: float | Schedule = 1e-3, buffer_size: int = 1_000_000, learning_starts: int = 1000,
                 batch_size: int = 128, tau: float = 0.005, gamma: float = 0.99,
                 train_freq: int | tuple[int, str] = 1,
                 gradient_steps: int = 1, n_steps: int = 1,
                 ent_coef: str | float = 0.02, target_entropy: str | float = "auto",
                 dual_critic: bool = False, decay: float = 0.999, global_reward: str = "team",
                 detach_others: bool = False, local_batch: str = "joint", train_global_critic: bool = True,
                 critic_expectile: float = 0.5, noise_beta: float = 0.0, noise_steps: int = 25,
                 noise_state: str = "off", decay_start: int = 0, target_update_interval: int = 1,
                 policy_kwargs: dict[str, Any] | None = None,
                 stats_window_size: int = 100, tensorboard_log: str | None = None, verbose: int = 0,
                 seed: int | None = None, device: th.device | str = "auto", _init_setup_model: bool = True) -> None:
        if global_reward not in GLOBAL_REWARDS:
            raise ValueError(f"unknown global_reward {global_reward!r}; use one of {GLOBAL_REWARDS}")
        if local_batch not in LOCAL_BATCHES:
            raise ValueError(f"unknown local_batch {local_batch!r}; use one of {LOCAL_BATCHES}")
        if local_batch == "per_agent" and not dual_critic:
            raise ValueError("local_batch='per_agent' trains the local critic on its own batch: it needs "
                             "dual_critic=True (MAGAC-DD)")
        if not 0.0 < decay <= 1.0:
            raise ValueError(f"decay must be in (0, 1] (eq. 12: w2 <- w2 * decay per gradient step), got {decay}; "
                             "1 keeps w2 = 1, 0.999 is the paper's")
        if not 0.0 < critic_expectile < 1.0:
            raise ValueError(f"critic_expectile must be in (0, 1) (the expectile of the TD targets each critic "
                             f"learns), got {critic_expectile}; 0.5 is the paper's squared error, above it optimistic")
        self.critic_expectile = critic_expectile
        if decay_start < 0:
            raise ValueError(f"decay_start must be >= 0 (gradient steps before eq. 12's decay starts), got "
                             f"{decay_start}")
        self.decay_start = decay_start
        if noise_beta < 0.0 or noise_steps < 1:
            raise ValueError(f"noise_beta must be >= 0 (0 white, 1 pink, 2 red) and noise_steps >= 1 (the episode "
                             f"length), got noise_beta={noise_beta}, noise_steps={noise_steps}")
        if noise_state not in NOISE_STATES:
            raise ValueError(f"unknown noise_state {noise_state!r}; use one of {NOISE_STATES}")
        if noise_state != "off" and noise_beta != 0.0:
            raise ValueError(f"noise_state={noise_state!r} and noise_beta={noise_beta} are two kinds of exploration "
                             "noise; set one of them (noise_beta=0 or noise_state='off')")
        self.noise_beta, self.noise_steps, self.noise_state = noise_beta, noise_steps, noise_state
        self._noise: ColoredNoise | StateNoise | None = None
        self.ent_coef, self.target_entropy = ent_coef, target_entropy
        self.dual_critic, self.decay, self.global_reward = dual_critic, decay, global_reward
        self.detach_others, self.local_batch = detach_others, local_batch
        self.train_global_critic = train_global_critic
        self.target_update_interval = target_update_interval
        self.local_weight = 1.0 if dual_critic else 0.0  # w2 (eq. 12); w1 = 1 - w2
        super().__init__(policy, env, learning_rate, policy_kwargs=policy_kwargs, buffer_size=buffer_size,
                         learning_starts=learning_starts, batch_size=batch_size, tau=tau, gamma=gamma,
                         train_freq=train_freq, gradient_steps=gradient_steps, n_steps=n_steps,
                         stats_window_size=stats_window_size, tensorboard_log=tensorboard_log, verbose=verbose,
                         seed=seed, device=device, sde_support=False, _init_setup_model=_init_setup_model)

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.local_batch == "per_agent" and not self.policy.per_agent_features:
            raise ValueError(f"local_batch='per_agent' mixes steps across agents, so agent j's features must read "
                             f"agent j's observation alone; those of {type(self.policy).__name__} read the others' "
                             f"too (n_graph_layers={self.policy.n_graph_layers}; MASAC's concatenation always): "
                             "use GraphPolicy with n_graph_layers=0 (the global critic's graph, critic_graph_layers, "
                             "stays) or local_batch='joint'")
        self._check_global_critic_unread(hint=True)
        if self.noise_state == "relative" and self.policy.n_agents < 2:
            raise ValueError("noise_state='relative' centres each agent's features on its env copy's mean, which "
                             f"needs at least two agents a copy (this env has {self.policy.n_agents}): use "
                             "noise_state='agent' or 'copy'")

    def _global_critic_readers(self) -> list[str]:
        """What reads ``Q_g`` or is trained through eq. 15: empty where the global critic is dead weight."""
        readers = []
        if not self.dual_critic:
            readers.append("plain MAGAC learns through the global critic alone (dual_critic=False)")
        elif self.decay != 1.0 or self.local_weight != 1.0:
            readers.append(f"decay={self.decay} (w2={self.local_weight:g}) moves the actor over to the global "
                           "critic (eq. 12)")
        if self.policy.global_critic_shares_weights:
            readers.append("the global critic's loss trains weights the local critic reads (the critics' shared "
                           "encoder, critic_encoder=True with encoder_mode 'critic' or 'separate', or "
                           "share_critic_layer=True)")
        return readers

    def _check_global_critic_unread(self, hint: bool = False) -> None:
        """``train_global_critic=False`` only where eq. 11 never reads ``Q_g`` and its loss trains no weight that
        the actor or the local critic reads; otherwise skipping eqs. 15-16 would change the algorithm. With
        ``hint``, a global critic trained where nothing reads it gets a warning that says how to skip it."""
        if self.train_global_critic and not hint:  # train()'s check, once per call: nothing to look at
            return
        readers = self._global_critic_readers()
        if not self.train_global_critic:
            if readers:
                raise ValueError("train_global_critic=False skips a global critic that something reads: "
                                 + "; ".join(readers) + ". Set train_global_critic=True (on the command line "
                                 "-params train_global_critic:true), or use dual_critic=True, decay=1.0 and "
                                 "policy_kwargs critic_encoder=False")
        elif hint and not readers:
            warnings.warn("MAGAC-DD trains a global critic that nothing reads (decay=1.0 keeps w1 = 0 and the "
                          "critics share no weights): train_global_critic=False skips it, with the same actor "
                          "and local critic bit for bit, in about half the update time on tag-6v2 "
                          "(benchmarks/update_speed.py). Keep it if a later run with decay < 1 is to follow it.",
                          UserWarning, stacklevel=3)

    def _sample_action(self, learning_starts: int, action_noise: Any = None,
                       n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """SB3's exploration, or with ``noise_beta > 0`` / ``noise_state`` the policy's squashed Gaussian driven
        by the option's noise: ``tanh(mean + std * eps)``, ``eps`` the slot's next colored noise step or its
        state-dependent noise."""
        if (self.noise_beta == 0.0 and self.noise_state == "off") or self.num_timesteps < learning_starts:
            return super()._sample_action(learning_starts, action_noise, n_envs)
        with th.no_grad():
            z, mean, log_std = self.policy.action_latent(self.policy.obs_to_tensor(self._last_obs)[0])
            eps = th.as_tensor(self._exploration_noise(z, n_envs), dtype=mean.dtype, device=mean.device)
            scaled = th.tanh(mean + log_std.exp() * eps).cpu().numpy()
        if action_noise is not None:
            scaled = np.clip(scaled + action_noise(), -1, 1)
        return self.policy.unscale_action(scaled), scaled

    def _exploration_noise(self, z: th.Tensor, n_envs: int) -> np.ndarray:
        """The option's ``eps``, ``(n_envs, A)``, for the slots' actor features ``z`` (read by the state noise
        only, so colored noise copies nothing off the device)."""
        action_dim = self.action_space.shape[0]
        if self.noise_state == "off":
            if not isinstance(self._noise, ColoredNoise) or self._noise.buffer.shape[:2] != (n_envs, action_dim):
                self._noise = ColoredNoise(self.noise_beta, self.noise_steps, n_envs, action_dim, seed=self.seed)
            return self._noise.sample()
        group = 1 if self.noise_state == "agent" else self.policy.n_agents
        if not isinstance(self._noise, StateNoise) or self._noise.weights.shape != (n_envs // group, z.shape[1],
                                                                                      action_dim):
            centre = "group" if self.noise_state == "relative" else "running"
            self._noise = StateNoise(n_envs, group, z.shape[1], action_dim, self.noise_steps, seed=self.seed,
                                     centre=centre)
        return self._noise.sample(z.cpu().numpy())

    def _store_transition(self, replay_buffer: Any, buffer_action: np.ndarray, new_obs: Any, reward: np.ndarray,
                          dones: np.ndarray, infos: list[dict[str, Any]]) -> None:
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)
        if self._noise is not None:  # a slot whose episode ended starts a fresh noise sequence
            self._noise.reset(dones)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_noise"]

    @property
    def global_weight(self) -> float:
        """w1 = 1 - w2 (eq. 12)."""
        return 1.0 - self.local_weight

    def train(self, gradient_steps: int, batch_size: int = 128) -> None:
        """``gradient_steps`` updates of eqs. 9-16 on joint batches of ``batch_size`` (time, copy) samples
        (and, with ``local_batch="per_agent"``, per-agent batches for the local terms)."""
        self._check_global_critic_unread()  # decay or dual_critic may have been changed since the constructor
        self.policy.set_training_mode(True)
        p = self.policy
        train_g = self.train_global_critic
        optimizers = [p.actor_optimizer, p.critic_optimizer] + ([self.ent_coef_optimizer] if self.ent_coef_optimizer
                                                                 else [])
        self._update_learning_rate(optimizers)
        logs: dict[str, list[float]] = {k: [] for k in ("actor_loss", "local_critic_loss", "global_critic_loss",
                                                        "ent_coef", "ent_coef_loss")}
        for step in range(gradient_steps):
            data: MultiAgentReplayBufferSamples = self.replay_buffer.sample(batch_size)  # type: ignore[union-attr]
            local = data
            if self.local_batch == "per_agent":
                local = self.replay_buffer.sample_per_agent(batch_size)  # type: ignore[union-attr]
            obs, next_obs, actions = data.observations, data.next_observations, data.actions  # (B, N, .)
            r_g = data.team_rewards if self.global_reward == "team" else data.rewards  # (B, N)

            s = p.critic_features(obs)  # (B, N, H), (k, B, N, H) one per critic: serves actor and critics
            s_l = s if local is data else p.critic_features(local.observations)
            # the actor's samples: the joint batch (eq. 9's term needs it), and with a per-agent local batch
            # that one for eq. 10's term; w1 = 0 (decay 1) leaves the per-agent batch alone
            a_pi = log_pi = a_l = log_l = None
            if local is data or self.global_weight > 0.0:
                a_pi, log_pi = p.actor.action_log_prob(p.actor_features(obs, s))  # (B, N, A), (B, N)
            if local is not data:
                a_l, log_l = p.actor.action_log_prob(p.actor_features(local.observations, s_l))
            used = [x for x in (log_pi, log_l) if x is not None]
            alpha, ent_coef_loss = self._alpha(used[0] if len(used) == 1 else th.cat(used))
            if (value := self._step_alpha(ent_coef_loss)) is not None:
                logs["ent_coef_loss"].append(value)

            with th.no_grad():
                a_next, log_next = p.actor.action_log_prob(p.actor_features(next_obs))  # a' ~ pi(.|s'_i)
                s_next = p.target_features(next_obs)
                if train_g:  # eq. 16: y_g = r_g + gamma [min_k Qbar_g^k(s'_i, a') - alpha log pi(a'_i|s'_i)]
                    q_g_next = p.global_critic_target(s_next, a_next, neighbors=p.critic_neighbors(next_obs))
                    q_g_next = q_g_next.min(dim=0).values  # (B, N)
                    y_g = r_g + self._discount(data) * (1.0 - data.dones) * (q_g_next - alpha * log_next)
                if self.dual_critic:
                    if local is not data:
                        a_next, log_next = p.actor.action_log_prob(p.actor_features(local.next_observations))
                        s_next = p.target_features(local.next_observations)
                    # eq. 14: y_i = r_i + gamma [min_k Qbar_i^k(s'_i, a'_i) - alpha log pi(a'_i|s'_i)]
                    q_i_next = p.local_critic_target(s_next, a_next).min(dim=0).values
                    y_i = local.individual_rewards + self._discount(local) * (1.0 - local.dones) * (
                        q_i_next - alpha * log_next)

            # eq. 15 (global) and eq. 13 (local): squared TD errors (or expectile ones), one per twin critic
            critic_loss, tau_e = 0.0, self.critic_expectile
            graph = p.critic_neighbors(obs)  # the global critic's graph (None: every other agent)
            if train_g:
                q_g = p.global_critic(s, actions, neighbors=graph)
                critic_loss = global_loss = 0.5 * sum(td_loss(q, y_g, tau_e) for q in q_g)
                logs["global_critic_loss"].append(global_loss.item())
            if self.dual_critic:  # plain MAGAC: the local critic is neither trained nor used
                local_loss = 0.5 * sum(td_loss(q, y_i, tau_e) for q in p.local_critic(s_l, local.actions))
                critic_loss = critic_loss + local_loss
                logs["local_critic_loss"].append(local_loss.item())
            p.critic_optimizer.zero_grad()
            critic_loss.backward()
            p.critic_optimizer.step()

            # eqs. 9-11: actor loss = alpha log pi(a_i|s_i) - (w1 Q_g(s_i, a) + w2 Q_i(s_i, a_i)), a ~ pi; with a
            # per-agent local batch, w1 (alpha log pi - Q_g) on the joint batch + w2 (alpha log pi - Q_i) on it
            with p.frozen_critics():  # the gradient flows through the actions only
                terms = []  # (entropy weight, log pi, the Q terms) per batch the actor trains on
                if a_pi is not None:
                    s_c, q_pi = s.detach(), th.zeros_like(log_pi)  # (B, N)
                    if self.global_weight > 0.0:  # w1 = 0 (w2 = 1: decay 1, or the first step) drops Q_g
                        q_g = p.global_critic(s_c, a_pi, detach_others=self.detach_others, neighbors=graph)
                        q_pi = self.global_weight * q_g.min(dim=0).values
                    if self.dual_critic and local is data:
                        q_pi = q_pi + self.local_weight * p.local_critic(s_c, a_pi).min(dim=0).values
                    terms.append((1.0 if local is data else self.global_weight, log_pi, q_pi))
                if a_l is not None:
                    q_l = self.local_weight * p.local_critic(s_l.detach(), a_l).min(dim=0).values
                    terms.append((self.local_weight, log_l, q_l))
                actor_loss = sum((w * alpha * lp - q).mean() for w, lp, q in terms)
                p.actor_optimizer.zero_grad()
                actor_loss.backward()
            p.actor_optimizer.step()

            if self.dual_critic and self._n_updates + step >= self.decay_start:  # eq. 12: w2 <- w2 * decay
                self.local_weight *= self.decay
            if step % self.target_update_interval == 0:
                polyak_update(p.encoder.parameters(), p.encoder_target.parameters(), self.tau)
                if train_g:
                    polyak_update(p.global_critic.parameters(), p.global_critic_target.parameters(), self.tau)
                if self.dual_critic:
                    polyak_update(p.local_critic.parameters(), p.local_critic_target.parameters(), self.tau)

            logs["actor_loss"].append(actor_loss.item())
            logs["ent_coef"].append(float(alpha))

        self.logger.record("train/local_weight", self.local_weight)
        self._record_train(gradient_steps, logs)
