"""``MultiAgentOffPolicyAlgorithm``: SB3's ``OffPolicyAlgorithm`` over the slots of a multi-agent VecEnv.

It reads the agent layout from the VecEnv (never from mpe2), wires the joint replay buffer, groups
slots for ``predict`` through the policy's layout, and lets ``set_env`` / ``load(env=...)`` move a
model to another number of agents when the class observation sizes match.
"""

from __future__ import annotations

import io
import json
import os
import re
import warnings
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from pettingzoo.utils.env import AECEnv, ParallelEnv
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.save_util import load_from_zip_file, recursive_getattr
from stable_baselines3.common.type_aliases import GymEnv, RolloutReturn, TrainFrequencyUnit
from stable_baselines3.common.utils import check_for_correct_spaces
from stable_baselines3.common.vec_env import VecEnv, unwrap_vec_normalize

from .buffers import MultiAgentReplayBuffer, MultiAgentReplayBufferSamples
from .inputs import RewardConfigWarning, SlotObservation, check_policy_kwargs, unread_reward

SelfMultiAgentAlgorithm = TypeVar("SelfMultiAgentAlgorithm", bound="MultiAgentOffPolicyAlgorithm")
T = TypeVar("T")

HOW_TO_WRAP = ("pass a scenario id ('cover-3') or a PettingZoo ParallelEnv as it is (one copy), or make more "
               "copies with sb3_magac.wrappers.make_vec_env('cover-3', n_envs) (an mpe2 scenario) or "
               "sb3_magac.wrappers.MultiAgentVecEnv(lambda: my_parallel_env(), n_envs) (any ParallelEnv)")


@dataclass(frozen=True)
class AgentLayout:
    """The agents of one env copy, as the VecEnv reports them (DESIGN.md, "Layout attributes")."""

    num_agents: int
    agent_names: tuple[str, ...]
    agent_classes: tuple[int, ...]
    class_obs_dims: tuple[int, ...]

    @classmethod
    def of(cls, env: Any) -> AgentLayout:
        """Read the layout from a multi-agent VecEnv; a clear ``TypeError`` for anything else."""
        if env is None:
            raise TypeError("no environment given")
        if not isinstance(env, VecEnv):
            kind = type(env).__name__
            if isinstance(env, AECEnv):
                raise TypeError(f"got a PettingZoo AEC env ({kind}); convert it with "
                                f"pettingzoo.utils.conversions.aec_to_parallel, or {HOW_TO_WRAP}")
            if hasattr(env, "possible_agents"):
                raise TypeError(f"got a raw PettingZoo env ({kind}); {HOW_TO_WRAP}")
            raise TypeError(f"got {kind}, not a multi-agent VecEnv; {HOW_TO_WRAP}")
        missing = [a for a in ("num_agents", "agent_names", "agent_classes", "class_obs_dims")
                   if not hasattr(env, a)]
        if missing:
            raise TypeError(f"{type(env).__name__} has no agent layout ({', '.join(missing)} missing): it is "
                            f"a single-agent or supersuit VecEnv; {HOW_TO_WRAP}")
        layout = cls(int(env.num_agents), tuple(env.agent_names), tuple(int(c) for c in env.agent_classes),
                     tuple(int(d) for d in env.class_obs_dims))
        if env.num_envs % layout.num_agents:
            raise ValueError(f"{env.num_envs} slots are not a whole number of copies of {layout.num_agents} agents")
        return layout


def atomic_write(path: Path, write: Callable[[Path], Any]) -> Path:
    """``write(tmp)`` to a temporary name beside ``path`` (same suffix), then rename it over ``path``: an
    interrupted write never leaves a truncated file where a good one was."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def maybe_make_env(env: Any, verbose: int = 0) -> Any:
    """SB3's ``maybe_make_env`` (and its wrapping of a bare ``gym.Env``) for multi-agent envs: a scenario
    id such as ``"cover-3"`` becomes one copy (N slots) of ``make_vec_env("cover-3")`` (an unknown id gets
    the list of known ones), a PettingZoo ``ParallelEnv`` becomes ``MultiAgentVecEnv`` of that one env;
    anything else is returned as is, for ``AgentLayout.of`` to accept or refuse with the fix."""
    if isinstance(env, str):
        from ..wrappers import make_vec_env

        if verbose >= 1:
            print(f"Creating environment from the given name {env!r}: make_vec_env({env!r}, n_envs=1)")
        return make_vec_env(env, n_envs=1)
    if isinstance(env, ParallelEnv):
        from ..wrappers import MultiAgentVecEnv

        if verbose >= 1:
            print("Wrapping the PettingZoo ParallelEnv in a MultiAgentVecEnv (one copy)")
        return MultiAgentVecEnv(lambda: env, n_envs=1)
    return env


def refuse_vec_normalize(env: Any, algo: str) -> None:
    """SB3 keeps raw observations in the buffer and scales them as it samples with the ``VecNormalize``; the
    joint buffer cannot (its team and individual rewards come from infos, which ``VecNormalize`` never
    sees), so training would read raw observations and acting scaled ones. Refused instead, with the fix."""
    if unwrap_vec_normalize(env) is not None:
        raise TypeError(f"{algo} does not support VecNormalize: the joint replay buffer would train on raw "
                        "observations while the policy acts on normalized ones; pass the MultiAgentVecEnv "
                        "without it (the particle worlds' observations are already of order 1)")


def check_box_actions(env: Any, algo: str) -> None:
    """Every algorithm here acts in a continuous ``Box``: anything else is a ``TypeError`` with the fix
    (SB3's own check is a bare assertion)."""
    space = getattr(env, "action_space", None)
    if space is not None and not isinstance(space, spaces.Box):
        raise TypeError(f"{algo} needs continuous (Box) actions, the env has {space}; build an mpe2 env with "
                        "continuous_actions=True (sb3_magac.wrappers.make_vec_env does)")


class MultiAgentOffPolicyAlgorithm(OffPolicyAlgorithm):
    """The base of every algorithm here: ``OffPolicyAlgorithm`` plus the agent layout and a joint buffer.

    ``num_timesteps`` counts agent-steps (SB3's ``+= num_envs``); ``buffer_size`` counts agent-transitions;
    one joint replay sample is one (time, env copy) with all N agents.
    """

    layout: AgentLayout
    #: the policy's networks are sized for the env's N: ``__init__`` passes it ``n_agents``
    sized_for_n: ClassVar[bool] = False

    def __init__(self, policy: Any, env: GymEnv | str | None, learning_rate: Any,
                 policy_kwargs: dict[str, Any] | None = None, _init_setup_model: bool = True,
                 **kwargs: Any) -> None:
        self.algo_class = type(self).__name__  # saved in the zip's data, so load() can name a mismatch
        policy_kwargs = dict(policy_kwargs or {})
        env = maybe_make_env(env, int(kwargs.get("verbose", 0)))
        if env is None and _init_setup_model:  # load() builds without env, then sets the saved layout
            raise ValueError(f"{self.algo_class} needs an env to size its networks (the agent layout comes from "
                             "it): pass a MultiAgentVecEnv, a scenario id such as 'cover-3' or a PettingZoo "
                             f"ParallelEnv; to use a saved model without env: {self.algo_class}.load(path)")
        if env is not None:
            refuse_vec_normalize(env, self.algo_class)
            self.layout = AgentLayout.of(env)
            check_box_actions(env, self.algo_class)
            policy_kwargs.setdefault("class_obs_dims", list(self.layout.class_obs_dims))
            if self.sized_for_n:
                policy_kwargs.setdefault("n_agents", self.layout.num_agents)
            if _init_setup_model:  # load() warns once the saved settings are in (a dual critic reads more)
                self._warn_unread_reward(env, stacklevel=4)
        n_steps = kwargs.pop("n_steps", 1)  # SB3's n-step returns, in the joint buffer (SB3 would ignore it)
        if isinstance(n_steps, bool) or not isinstance(n_steps, int | np.integer) or n_steps < 1:
            raise ValueError(f"n_steps must be a whole number of env steps >= 1 (1: one-step targets), got {n_steps!r}")
        batch_size = kwargs.get("batch_size", 256)
        if isinstance(batch_size, bool) or not isinstance(batch_size, int | np.integer) or batch_size < 1:
            raise ValueError(f"batch_size must be a whole number of joint samples >= 1, got {batch_size!r}")
        super().__init__(policy, env, learning_rate, policy_kwargs=policy_kwargs, support_multi_env=True,
                         monitor_wrapper=False, supported_action_spaces=(spaces.Box,),
                         replay_buffer_class=MultiAgentReplayBuffer, **kwargs)
        self.n_steps = int(n_steps)
        if _init_setup_model:
            self._setup_model()

    def _warn_unread_reward(self, env: Any, stacklevel: int) -> None:
        """Warn (``RewardConfigWarning``) when the env's kwargs shape a reward this algorithm never learns
        (``make_vec_env("cover-10", difference_reward=3)`` for MAGAC without the dual critic), as the CLI does
        for a zoo entry: the run would learn what it learns without them."""
        env_kwargs = getattr(env, "env_kwargs", None) or {}
        why = unread_reward(self.algo_class, env_kwargs, getattr(self, "global_reward", None) in (None, "reward"),
                            bool(getattr(self, "dual_critic", False)))
        if why is not None:
            warnings.warn(f"{why} (as it stands {self.algo_class} learns what it would learn without these "
                          "env_kwargs)", RewardConfigWarning, stacklevel=stacklevel)

    @classmethod
    def load(cls: type[SelfMultiAgentAlgorithm], path: str | os.PathLike[str] | io.BufferedIOBase,
             env: GymEnv | str | None = None, device: Any = "auto", custom_objects: dict[str, Any] | None = None,
             print_system_info: bool = False, force_reset: bool = True, **kwargs: Any) -> SelfMultiAgentAlgorithm:
        """SB3's ``load``, with one-line errors that name the problem: a missing file, a file that is not a
        complete model zip (corrupt, truncated, another format), or a zip saved by another algorithm.
        ``env`` may be a scenario id (one copy of it, as in ``__init__``): ``MAGAC.load(path, env="cover-3")``."""
        env = maybe_make_env(env)
        model = load_checked(super().load, cls.__name__, path, multi_agent=True, env=env, device=device,
                             custom_objects=custom_objects, print_system_info=print_system_info,
                             force_reset=force_reset, **kwargs)
        if env is not None:
            model._warn_unread_reward(env, stacklevel=3)
        return model

    def _get_policy_from_name(self, policy_name: str) -> type[BasePolicy]:
        if policy_name not in self.policy_aliases:
            raise ValueError(f"{type(self).__name__} has no policy {policy_name!r}; use one of "
                             f"{', '.join(repr(p) for p in self.policy_aliases)} (or a policy class)")
        return self.policy_aliases[policy_name]

    @property
    def num_agents(self) -> int:
        return self.layout.num_agents

    def predict(self, observation: Any, state: tuple[np.ndarray, ...] | None = None,
                episode_start: np.ndarray | None = None,
                deterministic: bool = False) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """SB3's ``predict`` on the VecEnv's ``(n_envs * N, D)`` slots, or on ``(n_envs, N, D)`` (actions
        ``(n_envs, N, A)``), or on one copy's PettingZoo ``{agent: obs}`` dict (actions ``{agent: action}``, for
        ``parallel_env.step``); float64 or lists are cast to the networks' float32, as SB3's policies do."""
        given = SlotObservation.of(observation, self.layout.agent_names, self.observation_space.shape[-1])
        actions, state = super().predict(given.slots, state, episode_start, deterministic)
        return given.actions(actions), state

    def save(self, path: str | os.PathLike[str] | io.BufferedIOBase, exclude: Any = None,
             include: Any = None) -> None:
        """SB3's ``save``, to a temporary name beside ``path`` and renamed over it: an interrupted save
        never leaves a truncated zip where a good one was (``.zip`` is added when ``path`` has no suffix)."""
        if not isinstance(path, (str, os.PathLike)):
            return super().save(path, exclude, include)
        final = Path(path) if Path(path).suffix else Path(path).with_suffix(".zip")
        save = super().save
        atomic_write(final, lambda tmp: save(tmp, exclude, include))
        return None

    def set_parameters(self, load_path_or_dict: str | os.PathLike[str] | io.BufferedIOBase | dict[str, Any],
                       exact_match: bool = True, device: Any = "auto") -> None:
        """SB3's ``set_parameters``, with a one-line error where SB3 raises ``'NoneType' object has no attribute
        'load_state_dict'``: parameters of an object this model does not have (``ent_coef_optimizer`` of a
        model with ``ent_coef="auto"`` given to one with a fixed coefficient); ``exact_match=False`` skips them."""
        params = load_path_or_dict
        if not isinstance(params, dict):
            _, params, _ = load_from_zip_file(load_path_or_dict, device=device, load_data=False)
        absent = [name for name in params if _is_none(self, name)]
        if absent and exact_match:
            why = (" (the model they come from learns its entropy coefficient, ent_coef='auto'; this one has a "
                   "fixed one)" if "ent_coef_optimizer" in absent else "")
            raise ValueError(f"the parameters hold {', '.join(map(repr, absent))}, which this {self.algo_class} has "
                             f"not{why}: build this model as that one was, or pass exact_match=False to set the rest")
        super().set_parameters({k: v for k, v in params.items() if k not in absent}, exact_match, device)

    def learn(self: SelfMultiAgentAlgorithm, total_timesteps: int, callback: Any = None, log_interval: int = 4,
              tb_log_name: str = "run", reset_num_timesteps: bool = True,
              progress_bar: bool = False) -> SelfMultiAgentAlgorithm:
        """SB3's ``learn``; ``log_interval`` counts env episodes (SB3 counts slots: N per env episode)."""
        self._log_every = log_interval
        return super().learn(total_timesteps, callback, 1, tb_log_name, reset_num_timesteps, progress_bar)

    def dump_logs(self) -> None:
        """SB3's log dump, once every ``log_interval`` env episodes, with ``time/episodes`` in env episodes.
        SB3 calls it as each slot's episode ends (``_episode_num`` counts slots), with ``log_interval=1``."""
        n, slots = self.layout.num_agents, self._episode_num
        every = getattr(self, "_log_every", None) or 1
        if slots % n or (slots // n) % every:
            return
        self._episode_num = slots // n
        try:
            super().dump_logs()
        finally:
            self._episode_num = slots

    def collect_rollouts(self, *args: Any, **kwargs: Any) -> RolloutReturn:
        """SB3's rollout, its counts in joint transitions and env episodes: ``gradient_steps=-1`` makes one
        update per (step, env copy) transition, as SB3 makes one per transition of a single-agent VecEnv."""
        rollout = super().collect_rollouts(*args, **kwargs)
        n = self.layout.num_agents
        return rollout._replace(episode_timesteps=rollout.episode_timesteps // n, n_episodes=rollout.n_episodes // n)

    def _check_layout(self, layout: AgentLayout) -> None:
        ours = list(self.policy_kwargs.get("class_obs_dims", layout.class_obs_dims))
        if list(layout.class_obs_dims) != ours:
            raise ValueError(f"the env's agent classes see observations of sizes {list(layout.class_obs_dims)}, "
                             f"the model was built for {ours}; fix the sizes (e.g. num_agent_neighbors / "
                             "num_landmark_neighbors) so they match")

    def _setup_model(self) -> None:
        if self.env is not None:  # load(env=...) brings another env: its layout wins over the saved one
            self.layout = AgentLayout.of(self.env)
            self._check_layout(self.layout)
        self.replay_buffer_class = MultiAgentReplayBuffer
        self.replay_buffer_kwargs = self._buffer_kwargs(self.layout)
        check_policy_kwargs(self.policy_class, self.policy_kwargs)
        with warnings.catch_warnings():  # SB3 warns that its own n-step buffer is not used: ours sums them
            warnings.filterwarnings("ignore", message=r"`n_steps=\d+` is ignored because a custom `replay_buffer")
            super()._setup_model()
        if self.train_freq.unit == TrainFrequencyUnit.EPISODE and self.n_envs > 1:
            k = self.train_freq.frequency
            raise ValueError(f"train_freq ({k}, 'episode'): SB3 trains every N episodes only on a VecEnv of one "
                             f"slot, and this one has {self.n_envs} (a slot per agent and env copy); give steps "
                             f"instead: train_freq=({25 * k}, 'step') is {k} episode(s) of the particle worlds")
        self.policy.set_agent_layout(self.layout.agent_classes)

    def set_env(self, env: GymEnv | str, force_reset: bool = True) -> None:
        """Accept an env with another N when its class observation sizes match the model's (a scenario id
        or a PettingZoo ``ParallelEnv`` is made or wrapped as in ``__init__``).

        The replay buffer is rebuilt (empty) when its shape no longer fits, with a warning.
        """
        env = maybe_make_env(env, self.verbose)
        refuse_vec_normalize(env, self.algo_class)
        layout = AgentLayout.of(env)
        self._check_layout(layout)
        self._warn_unread_reward(env, stacklevel=3)
        env = self._wrap_env(env, self.verbose)
        check_for_correct_spaces(env, self.observation_space, self.action_space)
        self._vec_normalize_env = unwrap_vec_normalize(env)
        if force_reset:
            self._last_obs = None
        buf = self.replay_buffer
        if buf is not None and (env.num_envs != self.n_envs or layout.num_agents != self.layout.num_agents):
            warnings.warn(f"the replay buffer was built for {self.n_envs} slots of {self.layout.num_agents} "
                          f"agents; starting an empty one for {env.num_envs} slots of {layout.num_agents}",
                          stacklevel=2)
            self.replay_buffer = MultiAgentReplayBuffer(
                self.buffer_size, self.observation_space, self.action_space, device=self.device,
                n_envs=env.num_envs, **self._buffer_kwargs(layout))
        self.n_envs, self.env, self.layout = env.num_envs, env, layout
        self.replay_buffer_kwargs = self._buffer_kwargs(layout)
        self.policy.set_agent_layout(layout.agent_classes)

    def _buffer_kwargs(self, layout: AgentLayout) -> dict[str, Any]:
        """The joint buffer's arguments for ``layout``: its N and the model's n-step setting."""
        return {**self.replay_buffer_kwargs, "n_agents": layout.num_agents,
                "n_steps": self.n_steps, "gamma": self.gamma}

    def _discount(self, data: MultiAgentReplayBufferSamples) -> float | th.Tensor:
        """What multiplies the bootstrapped value in a TD target: ``gamma`` for one-step samples, the
        buffer's per-sample ``gamma^m`` for n-step ones (``n_steps > 1``)."""
        return self.gamma if data.discounts is None else data.discounts

    def load_replay_buffer(self, path: str | os.PathLike[str] | io.BufferedIOBase,
                           truncate_last_traj: bool = True) -> None:
        """SB3's ``load_replay_buffer``, refusing a buffer that does not fit this model's env (another number
        of copies or agents, other observation or action sizes) with the model's own buffer left in place;
        SB3 would take it and fail at the first stored step."""
        before = self.replay_buffer
        super().load_replay_buffer(path, truncate_last_traj)
        buf = self.replay_buffer
        want = (self.n_envs // self.layout.num_agents, self.layout.num_agents, tuple(self.observation_space.shape),
                get_action_dim(self.action_space))
        got = ((buf.n_copies, buf.n_agents, tuple(buf.obs_shape), buf.action_dim)
               if isinstance(buf, MultiAgentReplayBuffer) else None)
        if got != want:
            self.replay_buffer = before
            what = ("a single-agent replay buffer" if got is None else
                    f"a replay buffer of {copies(got[0])} x {got[1]} agents (obs {got[2]}, {got[3]} actions)")
            raise ValueError(f"{path} holds {what}; this model's env has {copies(want[0])} x {want[1]} agents "
                             f"(obs {want[2]}, {want[3]} actions): load it into a model on the env it was saved "
                             "with (the same n_envs and N; sb3-magac train -i: the run's --n-envs), or train on "
                             "without it")
        buf.n_steps, buf.gamma = self.n_steps, self.gamma  # the model's targets, whatever the buffer was saved with

    def _update_info_buffer(self, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
        """Count each episode once (every slot of a copy reports the same ``episode``)."""
        n = self.layout.num_agents
        super()._update_info_buffer(infos[::n], None if dones is None else dones[::n])


def _is_none(obj: Any, name: str) -> bool:
    """``obj.<name>`` (dotted) exists and is ``None``; a name that does not exist is left to SB3 to name."""
    try:
        return recursive_getattr(obj, name) is None
    except AttributeError:
        return False


def copies(n: int) -> str:
    """``1 env copy`` / ``2 env copies``."""
    return f"{n} env cop{'y' if n == 1 else 'ies'}"


def load_checked(load: Callable[..., T], algo: str, path: str | os.PathLike[str] | io.BufferedIOBase,
                 multi_agent: bool = False, **kwargs: Any) -> T:
    """``load(path, **kwargs)`` (an SB3 ``load``) after ``check_model_zip`` (a path) or ``check_model_data``
    (an open file), with what SB3 raises on a zip that passed the check but does not fit (a damaged entry,
    another algorithm's weights) as one ``ValueError``."""
    if isinstance(path, (str, os.PathLike)):
        path = check_model_zip(Path(path), algo, multi_agent)
    elif hasattr(path, "seek") and hasattr(path, "tell"):
        start = path.tell()
        try:
            check_model_data(read_model_data(path, "the file object"), "the file object", algo, multi_agent)
        finally:
            path.seek(start)
    try:
        return load(path, **kwargs)
    except (zipfile.BadZipFile, EOFError, AssertionError, KeyError, RuntimeError) as err:
        raise ValueError(f"cannot load {path} as a {algo} model ({type(err).__name__}: {err}); is it corrupt, or "
                         "saved by another algorithm (--algo)? Load another file or train again") from None
    except ValueError as err:  # SB3's check_for_correct_spaces: the env given to load() does not fit the model
        if "spaces do not match" not in str(err):
            raise
        raise ValueError(f"{err}: the env given to load() is not the one the model was trained on; make it with "
                         "the training env's kwargs (e.g. num_agent_neighbors / num_landmark_neighbors, which fix "
                         "the observation size for another N, and planar_actions, which sets the action form), or "
                         "load without env") from None


_FIX = "load another file or train again"


def check_model_zip(path: Path, algo: str, multi_agent: bool = False) -> Path:
    """The model zip at ``path`` (or ``path`` + ``.zip``, as SB3's ``save`` names it), checked before loading
    (``check_model_data``).

    :raises FileNotFoundError: neither file exists.
    """
    if not path.is_file():
        with_suffix = path.with_name(path.name + ".zip")
        if path.suffix == ".zip" or not with_suffix.is_file():
            raise FileNotFoundError(f"model file {path} not found; check the path (save() writes <name>.zip)")
        path = with_suffix
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path} is not a model zip (corrupt, truncated or another format); {_FIX}")
    check_model_data(read_model_data(path, str(path)), str(path), algo, multi_agent)
    return path


def read_model_data(source: Path | io.BufferedIOBase, name: str) -> Any:
    """The JSON ``data`` entry of an SB3 model zip (a path or an open binary file)."""
    try:
        with zipfile.ZipFile(source) as archive:
            return json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, ValueError, EOFError) as err:
        raise ValueError(f"{name} is not a complete model zip ({type(err).__name__}: {err}); {_FIX}") from None


def check_model_data(data: Any, name: str, algo: str, multi_agent: bool) -> None:
    """Refuse a zip saved by an algorithm other than ``algo`` (its ``algo_class`` entry; zips saved before that
    entry existed skip this), and, for a multi-agent ``algo``, a single-agent SB3 zip (no agent ``layout``).

    :raises ValueError: naming the algorithm that saved it and how to load it.
    """
    data = data if isinstance(data, dict) else {}
    saved = data.get("algo_class")
    if isinstance(saved, str) and saved != algo:
        raise ValueError(f"{name} holds a {saved} model, not a {algo} one: load it with {saved}.load "
                         f"(sb3-magac: --algo {saved.lower()})")
    if multi_agent and "layout" not in data:
        policy = data.get("policy_class")
        module = str(policy.get("__module__", "")) if isinstance(policy, dict) else ""
        sb3 = re.fullmatch(r"stable_baselines3\.(\w+)\.policies", module)
        how = (f"load it with stable_baselines3's {sb3[1].upper()}.load (sb3-magac: --algo {sb3[1]})" if sb3
               else "load it with the class that saved it")
        raise ValueError(f"{name} holds a single-agent model (policy from {module or 'an unknown module'}, no "
                         f"agent layout), not a {algo} one: {how}")
