"""``MultiAgentVecEnv``: copies of a PettingZoo ``ParallelEnv`` as one Stable-Baselines3 ``VecEnv``.

Slots are env-major (DESIGN.md, "Slots"): slot ``e * N + i`` is agent ``i`` of copy ``e``, so
``obs.reshape(n_envs, N, -1)`` is a view and SB3's ``predict``, ``evaluate_policy``, ``EvalCallback``
and ``VecVideoRecorder`` run unchanged. Every slot info carries ``agent``, ``team_reward``,
``individual_reward`` and, on the step that ends an episode, ``terminal_observation``,
``TimeLimit.truncated`` and ``episode`` (``r`` = the episode score, ``l`` = its length).

supersuit's ``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1`` is not reused here: it has no
``seed``, reports step-limit ends as terminals and exposes no agent layout (see issue 2).
"""

from __future__ import annotations

import multiprocessing as mp
import re
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from pettingzoo.utils.env import ParallelEnv
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper

EnvFactory = Callable[[], ParallelEnv]


def agent_class_name(agent: str) -> str:
    """The class of an agent is its name without the trailing index: ``adversary_2`` -> ``adversary``."""
    return re.sub(r"[_ ]?\d+$", "", agent) or agent


def wrapper_chain(env: Any) -> list[Any]:
    """The objects of a wrapper chain, outermost first: ``.env`` / ``.aec_env`` links, then ``unwrapped``."""
    chain, current = [], env
    while current is not None and all(current is not c for c in chain):
        chain.append(current)
        links = vars(current)
        current = links.get("env", links.get("aec_env"))
    base = getattr(env, "unwrapped", None)
    if base is not None and all(base is not c for c in chain):
        chain.append(base)
    return chain


def _owner(env: Any, name: str) -> Any:
    """The first object along the chain that holds ``name`` itself (not through forwarding)."""
    for obj in wrapper_chain(env):
        if name in vars(obj) or hasattr(type(obj), name):
            return obj
    raise AttributeError(f"no attribute {name!r} on {type(env).__name__} or the envs it wraps")


def find_attr(env: Any, name: str) -> Any:
    """Look ``name`` up along a wrapper chain; ``AttributeError`` if no link has it."""
    return getattr(_owner(env, name), name)


class _Copy:
    """One ParallelEnv copy mapped onto N fixed slots; resets itself when its episode ends."""

    def __init__(self, env: ParallelEnv, agent_names: Sequence[str], obs_dim: int) -> None:
        self.env = env
        self.agent_names = list(agent_names)
        self.zero_obs = np.zeros(obs_dim, dtype=np.float32)
        self.last_obs = np.zeros((len(agent_names), obs_dim), dtype=np.float32)
        self.ep_return = 0.0
        self.ep_len = 0

    def _stack(self, obs: dict[str, Any]) -> np.ndarray:
        return np.stack([np.asarray(obs.get(a, self.zero_obs), dtype=np.float32) for a in self.agent_names])

    def reset(self, seed: int | None, options: dict | None) -> tuple[np.ndarray, list[dict]]:
        obs, infos = self.env.reset(seed=seed, options=options)
        self.ep_return, self.ep_len = 0.0, 0
        self.last_obs = self._stack(obs)
        return self.last_obs, [dict(infos.get(a, {})) for a in self.agent_names]

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        live = set(self.env.agents)
        obs, rewards, terms, truncs, env_infos = self.env.step(
            {a: actions[i] for i, a in enumerate(self.agent_names) if a in live}
        )
        n = len(self.agent_names)
        rew = np.array([float(rewards.get(a, 0.0)) for a in self.agent_names], dtype=np.float32)
        term = np.array([bool(terms.get(a, a not in live)) for a in self.agent_names])
        trunc = np.array([bool(truncs.get(a, False)) for a in self.agent_names])
        infos: list[dict] = []
        for i, a in enumerate(self.agent_names):
            info = dict(env_infos.get(a, {}))
            info.setdefault("team_reward", float(rew[i]))
            info.setdefault("individual_reward", 0.0)
            info["agent"] = a
            if a not in live:  # left earlier: the slot stays, zero obs, done set
                info["active"] = False
            self.ep_return += float(info.get("score", rew[i]))
            infos.append(info)
        self.ep_len += 1
        # a slot is done when its agent terminated/truncated now or is gone
        done = term | trunc | np.array([a not in self.env.agents for a in self.agent_names])
        next_obs = self._stack(obs)
        if not self.env.agents or done.all():  # the episode of this copy ends
            done[:] = True
            episode = {"r": self.ep_return, "l": self.ep_len}
            for i in range(n):
                infos[i]["terminal_observation"] = next_obs[i]
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                infos[i]["episode"] = dict(episode)
            next_obs, _ = self.reset(None, None)
        else:
            for i in np.flatnonzero(done):
                infos[i]["terminal_observation"] = next_obs[i]
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
        self.last_obs = next_obs
        return next_obs, rew, done, infos


class _CopyGroup:
    """A block of copies living in one process; every method returns stacked per-slot results."""

    def __init__(self, env_fn: EnvFactory, n_copies: int, agent_names: Sequence[str], obs_dim: int,
                 first_env: ParallelEnv | None = None) -> None:
        envs = [first_env] if first_env is not None else []
        envs += [env_fn() for _ in range(n_copies - len(envs))]
        if len({id(env) for env in envs}) < len(envs):  # one env stepped as several copies: each step N times
            raise ValueError(f"env_fn returned the same env object for {len(envs)} copies; give a function "
                             "that builds a new env at each call, e.g. lambda: simple_spread_v4.parallel_env("
                             "N=3, continuous_actions=True)")
        self.copies = [_Copy(env, agent_names, obs_dim) for env in envs]
        self.n_agents = len(agent_names)
        self._actions: np.ndarray | None = None

    def reset(self, seeds: Sequence[int | None], options: Sequence[dict | None]) -> tuple[np.ndarray, list]:
        results = [c.reset(s, o) for c, s, o in zip(self.copies, seeds, options)]
        return np.concatenate([r[0] for r in results]), [i for r in results for i in r[1]]

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
        assert self._actions is not None, "step_async must come before step_wait"
        n = self.n_agents
        results = [c.step(self._actions[k * n:(k + 1) * n]) for k, c in enumerate(self.copies)]
        self._actions = None
        return (np.concatenate([r[0] for r in results]), np.concatenate([r[1] for r in results]),
                np.concatenate([r[2] for r in results]), [i for r in results for i in r[3]])

    def render(self) -> list:
        return [c.env.render() for c in self.copies]

    def get_attr(self, name: str, local: Sequence[int]) -> list:
        return [find_attr(self.copies[k].env, name) for k in local]

    def set_attr(self, name: str, value: Any, local: Sequence[int]) -> None:
        for k in local:
            env = self.copies[k].env
            try:
                setattr(_owner(env, name), name, value)
            except AttributeError:
                setattr(env, name, value)

    def env_method(self, name: str, args: tuple, kwargs: dict, local: Sequence[int]) -> list:
        return [find_attr(self.copies[k].env, name)(*args, **kwargs) for k in local]

    def is_wrapped(self, wrapper_class: type, local: Sequence[int]) -> list[bool]:
        return [any(isinstance(e, wrapper_class) for e in wrapper_chain(self.copies[k].env)) for k in local]

    def close(self) -> None:
        for c in self.copies:
            c.env.close()


def _worker(remote: Any, parent: Any, payload: CloudpickleWrapper) -> None:
    """Serve one ``_CopyGroup``; an exception is sent back and re-raised in the parent (the worker lives on)."""
    parent.close()
    group = _CopyGroup(*payload.var)
    try:
        while True:
            cmd, args = remote.recv()
            if cmd == "close":
                group.close()
                remote.send(None)
                break
            try:
                if cmd == "step":
                    group.step_async(args)
                    remote.send(group.step_wait())
                else:
                    remote.send(getattr(group, cmd)(*args))
            except Exception as err:  # noqa: BLE001 - forwarded to the caller as is
                remote.send(_RemoteError(err))
    except (KeyboardInterrupt, EOFError):
        pass
    finally:
        remote.close()


class _RemoteError:
    """An exception raised in a worker, carried back through the pipe."""

    def __init__(self, err: Exception) -> None:
        self.err = err


class _RemoteGroup:
    """The same interface as ``_CopyGroup``, served by a subprocess."""

    def __init__(self, ctx: Any, payload: tuple) -> None:
        self.remote, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker, args=(child, self.remote, CloudpickleWrapper(payload)),
                                   daemon=True)
        self.process.start()
        child.close()

    def _recv(self) -> Any:
        answer = self.remote.recv()
        if isinstance(answer, _RemoteError):
            raise answer.err
        return answer

    def _call(self, cmd: str, *args: Any) -> Any:
        self.remote.send((cmd, args))
        return self._recv()

    def step_async(self, actions: np.ndarray) -> None:
        self.remote.send(("step", actions))

    def step_wait(self) -> Any:
        return self._recv()

    def __getattr__(self, cmd: str) -> Callable[..., Any]:
        if cmd.startswith("_"):
            raise AttributeError(cmd)
        return lambda *args: self._call(cmd, *args)

    def close(self) -> None:
        if self.process.is_alive():
            self._call("close")
        self.process.join(timeout=5)


class MultiAgentVecEnv(VecEnv):
    """``n_envs`` copies of a ParallelEnv as ``n_envs * N`` SB3 slots, with the agent layout attached.

    :param env_fn: builds one ParallelEnv copy (all copies must share agents and spaces).
    :param n_envs: number of copies.
    :param n_procs: 0 steps every copy in this process (best for small worlds); ``k > 0`` spreads the
        copies over ``k`` subprocesses, which pays off when one env step costs more than the pipe
        round trip (large ``N`` or many copies).
    :param start_method: multiprocessing start method for ``n_procs > 0`` (default: forkserver/spawn).

    Layout attributes: ``num_agents``, ``agent_names``, ``agent_classes`` (class id per agent),
    ``class_names`` and ``class_obs_dims`` (unpadded observation size per class, read from the env's
    ``agent_obs_dims`` attribute when it pads observations, else from its observation spaces).
    """

    def __init__(self, env_fn: EnvFactory, n_envs: int = 1, n_procs: int = 0,
                 start_method: str | None = None) -> None:
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        probe = env_fn()
        if not isinstance(probe, ParallelEnv):
            raise TypeError(f"env_fn must build a pettingzoo ParallelEnv, got {type(probe).__name__}; "
                            "convert an AEC env with pettingzoo.utils.conversions.aec_to_parallel")
        self.agent_names: list[str] = list(probe.possible_agents)
        self.num_agents = len(self.agent_names)
        obs_space, act_space = self._common_spaces(probe)
        try:
            obs_dims = dict(find_attr(probe, "agent_obs_dims"))
        except AttributeError:
            obs_dims = {a: int(np.prod(probe.observation_space(a).shape)) for a in self.agent_names}
        self.class_names: list[str] = []
        for a in self.agent_names:
            if agent_class_name(a) not in self.class_names:
                self.class_names.append(agent_class_name(a))
        self.agent_classes = [self.class_names.index(agent_class_name(a)) for a in self.agent_names]
        self.class_obs_dims = [obs_dims[self.agent_names[self.agent_classes.index(c)]]
                               for c in range(len(self.class_names))]
        self.n_envs = n_envs
        obs_dim = int(obs_space.shape[0])
        self._groups: list[Any] = []
        if n_procs <= 0:
            self._group_sizes = [n_envs]
            self._groups.append(_CopyGroup(env_fn, n_envs, self.agent_names, obs_dim, first_env=probe))
        else:
            probe.close()
            ctx = mp.get_context(start_method or ("forkserver" if "forkserver" in mp.get_all_start_methods()
                                                  else "spawn"))
            self._group_sizes = [len(b) for b in np.array_split(np.arange(n_envs), min(n_procs, n_envs))]
            self._groups = [_RemoteGroup(ctx, (env_fn, s, self.agent_names, obs_dim)) for s in self._group_sizes]
        self._copy_seeds: list[int | None] = [None] * n_envs
        self._copy_options: list[dict | None] = [None] * n_envs
        super().__init__(n_envs * self.num_agents, obs_space, act_space)

    def _common_spaces(self, env: ParallelEnv) -> tuple[spaces.Box, spaces.Space]:
        obs_spaces = [env.observation_space(a) for a in self.agent_names]
        act_spaces = [env.action_space(a) for a in self.agent_names]
        if any(not isinstance(s, spaces.Box) or len(s.shape) != 1 for s in obs_spaces):
            raise TypeError("MultiAgentVecEnv needs flat Box observations; flatten them first "
                            "(supersuit.flatten_v0)")
        if any(s.shape != obs_spaces[0].shape for s in obs_spaces):
            sizes = {a: s.shape[0] for a, s in zip(self.agent_names, obs_spaces)}
            raise ValueError(f"agents have different observation sizes {sizes}; pad them with "
                             "supersuit.pad_observations_v0 (make_vec_env does this for you)")
        if any(s != act_spaces[0] for s in act_spaces):
            raise ValueError("agents have different action spaces; pad them with supersuit.pad_action_space_v0")
        return obs_spaces[0], act_spaces[0]

    # ----- VecEnv API -------------------------------------------------------------------------------
    def seed(self, seed: int | None = None) -> list[int | None]:
        """Copy ``e`` resets with ``seed + e`` at the next ``reset()``; returns one seed per slot."""
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        self._copy_seeds = [seed + e for e in range(self.n_envs)]
        return [s for s in self._copy_seeds for _ in range(self.num_agents)]

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        """Options for the next reset, one dict for all copies or one per copy."""
        if options is None or isinstance(options, dict):
            options = [options] * self.n_envs
        self._copy_options = list(options)

    def _split(self, per_copy: Sequence[Any]) -> list[list[Any]]:
        bounds = np.cumsum([0, *self._group_sizes])
        return [list(per_copy[bounds[g]:bounds[g + 1]]) for g in range(len(self._groups))]

    def reset(self, seed: int | None = None, options: dict | None = None) -> np.ndarray:
        """Reset every copy; ``seed`` (or a pending ``seed()``) makes the episodes reproducible."""
        if seed is not None:
            self.seed(seed)
        if options is not None:
            self.set_options(options)
        results = [g.reset(s, o) for g, s, o in zip(self._groups, self._split(self._copy_seeds),
                                                      self._split(self._copy_options))]
        self.reset_infos = [i for r in results for i in r[1]]
        self._copy_seeds = [None] * self.n_envs
        self._copy_options = [None] * self.n_envs
        return np.concatenate([r[0] for r in results])

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions)
        if actions.shape[0] != self.num_envs:
            raise ValueError(f"expected {self.num_envs} actions (n_envs={self.n_envs} x {self.num_agents} "
                             f"agents), got an array of shape {actions.shape}")
        bounds = np.cumsum([0, *self._group_sizes]) * self.num_agents
        for g, group in enumerate(self._groups):
            group.step_async(actions[bounds[g]:bounds[g + 1]])

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        results = [g.step_wait() for g in self._groups]
        return (np.concatenate([r[0] for r in results]), np.concatenate([r[1] for r in results]),
                np.concatenate([r[2] for r in results]), [i for r in results for i in r[3]])

    def close(self) -> None:
        for g in self._groups:
            g.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One frame per env copy (not per slot): the copies' ``render()`` in ``rgb_array`` mode."""
        return [img for g in self._groups for img in g.render()]

    def _by_group(self, indices: Any) -> list[tuple[int, list[int]]]:
        """Slot indices -> (group, the local ids of the copies those slots belong to)."""
        copies = {s // self.num_agents for s in self._get_indices(indices)}
        bounds = np.cumsum([0, *self._group_sizes])
        return [(g, [c - int(bounds[g]) for c in sorted(copies) if bounds[g] <= c < bounds[g + 1]])
                for g in range(len(self._groups)) if any(bounds[g] <= c < bounds[g + 1] for c in copies)]

    def _gather(self, indices: Any, call: Callable[[Any, list[int]], list]) -> list[Any]:
        """Ask each copy once, answer once per requested slot, in the order asked."""
        answers: dict[int, Any] = {}
        bounds = np.cumsum([0, *self._group_sizes])
        for g, local in self._by_group(indices):
            for k, value in zip(local, call(self._groups[g], local)):
                answers[int(bounds[g]) + k] = value
        return [answers[s // self.num_agents] for s in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return self._gather(indices, lambda g, local: g.get_attr(attr_name, local))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        for g, local in self._by_group(indices):
            self._groups[g].set_attr(attr_name, value, local)

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any) -> list:
        return self._gather(indices, lambda g, local: g.env_method(method_name, method_args, method_kwargs, local))

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: Any = None) -> list[bool]:
        """``Monitor`` is reported as present: this VecEnv writes the ``episode`` info a Monitor would, with
        ``r`` = the episode score, so ``evaluate_policy`` reports scores. Other classes are looked up along
        each copy's wrapper chain."""
        if wrapper_class is Monitor:
            return [True] * len(list(self._get_indices(indices)))
        return self._gather(indices, lambda g, local: g.is_wrapped(wrapper_class, local))
