"""``MultiAgentReplayBuffer``: joint transitions, one sample = one (time, env copy) with all N agents."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import BaseBuffer, ReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize


class MultiAgentReplayBufferSamples(NamedTuple):
    """A batch of B joint transitions (DESIGN.md, "Joint replay buffer")."""

    observations: th.Tensor  # (B, N, D)
    actions: th.Tensor  # (B, N, A), scaled to [-1, 1]
    next_observations: th.Tensor  # (B, N, D)
    dones: th.Tensor  # (B, 1): 1 only for a real termination (step-limit ends are masked out)
    rewards: th.Tensor  # (B, N): the VecEnv reward of each agent
    team_rewards: th.Tensor  # (B, N): each agent's team reward (global critic)
    individual_rewards: th.Tensor  # (B, N): each agent's individual reward (local critic)
    #: with ``n_steps > 1``: gamma^m per row (B, 1), or per agent-transition (B, N), m the steps summed into
    #: the rewards (fewer than n where the episode ends); ``None`` with one step, where the targets take gamma
    discounts: th.Tensor | None = None


class MultiAgentReplayBuffer(ReplayBuffer):
    """Joint replay buffer over the slots of a multi-agent VecEnv (``n_envs * N`` slots, env-major).

    ``buffer_size`` counts agent-transitions, like SB3's: it keeps ``max(buffer_size // n_envs, 1)`` rows,
    each holding one joint transition of every copy (``n_envs`` agent-transitions a row).

    Memory, all float32: one agent-transition costs ``4 * (2 * D + A + 3)`` bytes (obs, next obs, action,
    reward, team and individual reward) plus ``8 / N`` bytes for the joint done and timeout flags: about
    179 bytes on cover-3 (D=18, A=5), so the paper's 1e6 buffer takes 179 MB.

    With ``n_steps = n > 1`` a sample is an n-step transition, as SB3's ``NStepReplayBuffer`` makes them:
    its three rewards are ``sum_{k<m} gamma^k r_{t+k}``, its next observation and done those of step
    ``t+m-1`` and its ``discounts`` ``gamma^m``, where ``m <= n`` stops at the copy's first episode end (a
    termination or a step-limit timeout) or at the newest stored step. The targets then read
    ``y = R + discounts * (1 - d) * [...]`` in place of eqs. 14 and 16's ``r + gamma (1 - d) [...]``.

    :param n_agents: agents per copy (N); ``n_envs`` must be a multiple of it.
    :param n_steps: steps per sampled transition (1: the one-step transitions of the paper).
    :param gamma: the discount of the n-step sums (the algorithm's ``gamma``; unused with one step).
    """

    # class defaults: a buffer pickled before n-step returns existed loads as a one-step buffer
    n_steps: int = 1
    gamma: float = 0.99

    def __init__(self, buffer_size: int, observation_space: spaces.Space, action_space: spaces.Space,
                 device: th.device | str = "auto", n_envs: int = 1, optimize_memory_usage: bool = False,
                 handle_timeout_termination: bool = True, n_agents: int = 1, n_steps: int = 1,
                 gamma: float = 0.99) -> None:
        if optimize_memory_usage:
            raise ValueError("MultiAgentReplayBuffer does not support optimize_memory_usage=True")
        if n_envs % n_agents:
            raise ValueError(f"{n_envs} slots are not a whole number of copies of {n_agents} agents")
        # BaseBuffer, not ReplayBuffer.__init__: that would allocate per-slot arrays we do not use
        BaseBuffer.__init__(self, buffer_size, observation_space, action_space, device, n_envs=n_envs)
        self.n_agents, self.n_steps, self.gamma = n_agents, n_steps, gamma
        self.n_copies = n_envs // n_agents
        self.buffer_size = max(buffer_size // n_envs, 1)
        self.optimize_memory_usage = False
        self.handle_timeout_termination = handle_timeout_termination
        rows, c, n, d = self.buffer_size, self.n_copies, n_agents, int(np.prod(self.obs_shape))
        self.observations = np.zeros((rows, c, n, d), dtype=np.float32)
        self.next_observations = np.zeros((rows, c, n, d), dtype=np.float32)
        self.actions = np.zeros((rows, c, n, self.action_dim), dtype=np.float32)
        self.rewards = np.zeros((rows, c, n), dtype=np.float32)
        self.team_rewards = np.zeros((rows, c, n), dtype=np.float32)
        self.individual_rewards = np.zeros((rows, c, n), dtype=np.float32)
        self.dones = np.zeros((rows, c), dtype=np.float32)
        self.timeouts = np.zeros((rows, c), dtype=np.float32)

    ARRAYS = ("observations", "next_observations", "actions", "rewards", "team_rewards", "individual_rewards",
              "dones", "timeouts")

    def nbytes(self) -> int:
        """Bytes held by the arrays."""
        return sum(getattr(self, k).nbytes for k in self.ARRAYS)

    def __getstate__(self) -> dict[str, Any]:
        """Pickle only the filled rows (``save_replay_buffer`` of a 1e6 buffer after 10k steps stays small)."""
        state = self.__dict__.copy()
        if not self.full:
            for k in self.ARRAYS:
                state[k] = state[k][:self.pos]
            state["_allocated_rows"] = self.buffer_size
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        rows = state.pop("_allocated_rows", None)
        self.__dict__.update(state)
        if rows is not None:  # re-allocate the whole buffer, the stored rows first
            for k in self.ARRAYS:
                filled = getattr(self, k)
                whole = np.zeros((rows, *filled.shape[1:]), dtype=filled.dtype)
                whole[:len(filled)] = filled
                setattr(self, k, whole)

    def _joint(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, dtype=np.float32).reshape(self.n_copies, self.n_agents, -1)

    def add(self, obs: np.ndarray, next_obs: np.ndarray, action: np.ndarray, reward: np.ndarray,
            done: np.ndarray, infos: list[dict[str, Any]]) -> None:
        """Store one VecEnv step: per-slot arrays ``(n_envs, ...)`` become ``(n_copies, N, ...)``."""
        p, shape = self.pos, (self.n_copies, self.n_agents)
        self.observations[p] = self._joint(obs)
        self.next_observations[p] = self._joint(next_obs)
        self.actions[p] = self._joint(action)
        self.rewards[p] = np.asarray(reward, dtype=np.float32).reshape(shape)
        self.team_rewards[p] = np.array([i.get("team_reward", 0.0) for i in infos], np.float32).reshape(shape)
        self.individual_rewards[p] = np.array([i.get("individual_reward", 0.0) for i in infos],
                                              np.float32).reshape(shape)
        # a copy's joint transition ends when its episode ends (every slot done); a step-limit end
        # (TimeLimit.truncated) is stored as a timeout so the critics bootstrap through it
        done_slots = np.asarray(done, dtype=bool).reshape(shape)
        self.dones[p] = done_slots.all(axis=1)
        if self.handle_timeout_termination:
            timeout = np.array([i.get("TimeLimit.truncated", False) for i in infos], bool).reshape(shape)
            self.timeouts[p] = timeout.all(axis=1)
        self.pos += 1
        if self.pos == self.buffer_size:
            self.full, self.pos = True, 0

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> MultiAgentReplayBufferSamples:
        upper = self.buffer_size if self.full else self.pos
        return self._get_samples(np.random.randint(0, upper, size=batch_size), env=env)

    def sample_per_agent(self, batch_size: int) -> MultiAgentReplayBufferSamples:
        """``batch_size`` rows whose agent j comes from a (time, copy) of its own, drawn for each j.

        Agent j's slot keeps agent j's transition (its class, its reward), but the N agents of a row are
        not from one step: the batch holds ``batch_size * N`` independent agent-transitions, as SB3's SAC
        samples slots, instead of ``batch_size`` steps of N correlated agents. Only what reads one agent at
        a time may train on it (a local critic, an actor without graph layers); ``dones`` is ``(B, N)``.
        """
        upper = self.buffer_size if self.full else self.pos
        shape = (batch_size, self.n_agents)
        return self._get_samples(np.random.randint(0, upper, size=shape),
                                 copies=np.random.randint(0, self.n_copies, size=shape))

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None,
                     copies: np.ndarray | None = None) -> MultiAgentReplayBufferSamples:
        """Rows ``batch_inds`` (B,) of random copies, or with ``(B, N)`` indices and copies, agent j of row
        b from step ``batch_inds[b, j]`` of copy ``copies[b, j]``."""
        if env is not None:
            raise ValueError("VecNormalize is not supported with the joint replay buffer")
        if copies is None:
            copies = np.random.randint(0, self.n_copies, size=len(batch_inds))
        if self.n_steps > 1:
            return self._n_step_samples(batch_inds, copies)
        done = self.dones[batch_inds, copies] * (1.0 - self.timeouts[batch_inds, copies])
        if batch_inds.ndim == 1:
            idx: tuple[np.ndarray, ...] = (batch_inds, copies)
            done = done[:, None]
        else:  # per agent: index the agent axis too
            idx = (batch_inds, copies, np.arange(self.n_agents)[None, :])
        data = (self.observations[idx], self.actions[idx], self.next_observations[idx], done,
                self.rewards[idx], self.team_rewards[idx], self.individual_rewards[idx])
        return MultiAgentReplayBufferSamples(*(th.as_tensor(x, device=self.device) for x in data))

    def _n_step_samples(self, batch_inds: np.ndarray, copies: np.ndarray) -> MultiAgentReplayBufferSamples:
        """``_get_samples`` with ``n_steps > 1``: the class docstring's n-step transitions, computed at sampling
        time from the one-step rows (no extra memory), for joint ``(B,)`` or per-agent ``(B, N)`` indices."""
        steps = np.arange(self.n_steps)
        seq = (batch_inds[..., None] + steps) % self.buffer_size  # (..., n): the rows each sample sums over
        seq_copies = copies[..., None]
        # a sequence stops at its copy's first episode end, and at the newest row (the next row is older data)
        newest = (self.pos - 1) % self.buffer_size
        ends = (self.dones[seq, seq_copies] + self.timeouts[seq, seq_copies] > 0) | (seq == newest)
        last = np.where(ends.any(axis=-1), ends.argmax(axis=-1), self.n_steps - 1)  # (...,): m - 1
        weights = (steps <= last[..., None]) * self.gamma ** steps.astype(np.float32)  # gamma^k, 0 from step m on
        end_rows = (batch_inds + last) % self.buffer_size
        done = self.dones[end_rows, copies] * (1.0 - self.timeouts[end_rows, copies])
        discounts = (self.gamma ** (last + 1.0)).astype(np.float32)
        if batch_inds.ndim == 1:  # joint rows: rewards (B, n, N), weighted over the n steps
            idx: tuple[np.ndarray, ...] = (batch_inds, copies)
            end_idx: tuple[np.ndarray, ...] = (end_rows, copies)
            returns = [np.einsum("bkn,bk->bn", arr[seq, seq_copies], weights) for arr in self._reward_arrays()]
            done, discounts = done[:, None], discounts[:, None]
        else:  # per agent: agent j of row b sums its own steps, (B, N, n)
            agents = np.arange(self.n_agents)[None, :]
            idx, end_idx = (batch_inds, copies, agents), (end_rows, copies, agents)
            returns = [(arr[seq, seq_copies, agents[..., None]] * weights).sum(axis=-1)
                       for arr in self._reward_arrays()]
        data = (self.observations[idx], self.actions[idx], self.next_observations[end_idx], done, *returns, discounts)
        return MultiAgentReplayBufferSamples(*(th.as_tensor(np.asarray(x, np.float32), device=self.device)
                                               for x in data))

    def _reward_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.rewards, self.team_rewards, self.individual_rewards
