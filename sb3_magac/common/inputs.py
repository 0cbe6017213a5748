"""What the Python API is given, checked before it reaches the networks.

``check_policy_kwargs`` turns what PyTorch or a policy's ``__init__`` would raise deep inside (``'int' object
is not iterable`` for ``net_arch=16``, ``'str' object is not callable`` for ``activation_fn="tanh"``, an
unexpected keyword) into one line that names the option and the fix. ``SlotObservation`` lets ``predict``
take, besides SB3's ``(slots, D)`` array, one ``(n_envs, N, D)`` array or a PettingZoo ``{agent: obs}`` dict.
"""

from __future__ import annotations

import difflib
import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch.nn as nn

from ..wrappers.scenarios import SHAPING, shaping_is_set

#: whole-number policy options and their least value (the ones a policy here has; absent keys are skipped)
WHOLE_OPTIONS = {"hidden_dim": 1, "n_graph_layers": 0, "critic_graph_layers": 0, "attention_heads": 1,
                 "n_heads": 1, "n_critics": 1, "n_agents": 1}
ACTIVATION_EXAMPLES = "torch.nn.ReLU, torch.nn.Tanh, torch.nn.LeakyReLU"


def init_parameters(cls: type) -> dict[str, inspect.Parameter]:
    """Constructor parameters of ``cls``, following ``**kwargs`` up the MRO (a subclass that forwards them:
    ``MASACPolicy`` -> ``GraphPolicy``)."""
    out: dict[str, inspect.Parameter] = {}
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        params = inspect.signature(klass.__init__).parameters
        out.update({k: p for k, p in params.items() if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
                    and k not in out})
        if not any(p.kind == p.VAR_KEYWORD for p in params.values()):
            break
    return out


def policy_options(policy_class: type) -> list[str]:
    """The options ``policy_kwargs`` may give ``policy_class`` (its constructor's, less the spaces and the
    schedule the algorithm passes)."""
    return [k for k in init_parameters(policy_class) if k not in ("self", "observation_space", "action_space",
                                                                   "lr_schedule")]


def _whole(value: Any) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool)


def unknown_policy_option(policy_class: type, policy_kwargs: Mapping[str, Any]) -> str | None:
    """The error for the first ``policy_kwargs`` key ``policy_class`` does not take (with the closest names),
    or ``None``."""
    known = policy_options(policy_class)
    for key in policy_kwargs:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=2)
            hint = f"did you mean {' or '.join(map(repr, close))}? " if close else ""
            return (f"unknown policy_kwargs key {key!r} for {policy_class.__name__}; {hint}"
                    f"valid: {', '.join(known)}")
    return None


def check_policy_kwargs(policy_class: type, policy_kwargs: Mapping[str, Any]) -> None:
    """Refuse, with the fix, a ``policy_kwargs`` key ``policy_class`` does not take (the closest names
    offered), a ``net_arch`` that is not a list of layer widths, a whole-number option that is not one
    (``n_graph_layers``, K of Algorithm 1, and the widths of eqs. 8-11) and an ``activation_fn`` that is not a
    ``torch.nn.Module`` class.

    :raises TypeError: an unknown key or a value of the wrong kind.
    :raises ValueError: a whole number below its least value (``n_graph_layers=-1``, ``hidden_dim=0``).
    """
    if (unknown := unknown_policy_option(policy_class, policy_kwargs)) is not None:
        raise TypeError(unknown)
    name = policy_class.__name__
    arch = policy_kwargs.get("net_arch")
    if arch is not None:
        if isinstance(arch, Mapping):
            raise TypeError(f"{name} takes one net_arch for the actor's and the critics' heads, a list such as "
                            f"[128, 128], not SB3's dict(pi=..., qf=...): got {dict(arch)!r}")
        if not isinstance(arch, Sequence) or isinstance(arch, str) or not all(_whole(w) and w > 0 for w in arch):
            raise TypeError(f"net_arch is a list of hidden-layer widths, such as [128, 128] (one layer: [128], "
                            f"none: []), got {arch!r}")
    for key, least in WHOLE_OPTIONS.items():
        if key in policy_kwargs:
            value = policy_kwargs[key]
            if not _whole(value):
                raise TypeError(f"{key} must be a whole number, got {value!r} ({type(value).__name__})")
            if value < least:
                raise ValueError(f"{key} must be >= {least}, got {value}")
    act = policy_kwargs.get("activation_fn")
    if act is not None and not (isinstance(act, type) and issubclass(act, nn.Module)):
        what = f"an instance; pass its class, {type(act).__name__}" if isinstance(act, nn.Module) else repr(act)
        raise TypeError(f"activation_fn is a torch.nn.Module class ({ACTIVATION_EXAMPLES}), got {what} "
                        "(a zoo YAML names one: activation_fn: tanh)")


@dataclass(frozen=True)
class SlotObservation:
    """An observation given to ``predict`` in one of three forms, as SB3's ``(slots, D)`` array.

    ``array``: SB3's ``(n_envs * N, D)`` (or ``(D,)``), as the VecEnv returns it; ``stacked``: ``(n_envs, N,
    D)``, actions come back ``(n_envs, N, A)``; ``dict``: a PettingZoo ``{agent: obs}`` of one copy, actions
    come back ``{agent: action}`` for the agents given (an agent that is gone reads zeros, as the VecEnv's
    slot does).
    """

    slots: np.ndarray
    form: str
    shape: tuple[int, ...] = ()
    agents: tuple[tuple[str, int], ...] = ()  # "dict": each agent given and its slot

    @classmethod
    def of(cls, observation: Any, agent_names: Sequence[str], obs_dim: int) -> SlotObservation:
        if isinstance(observation, np.ndarray) and observation.ndim < 3:  # the VecEnv's, every rollout step
            return cls(observation.astype(np.float32, copy=False), "array")
        if isinstance(observation, Mapping):
            unknown = [a for a in observation if a not in agent_names]
            if unknown:
                raise ValueError(f"observation dict has agents {unknown} the model does not know; its agents: "
                                 f"{list(agent_names)}")
            rows = []
            for agent in agent_names:
                obs = np.asarray(observation.get(agent, np.zeros(obs_dim)), dtype=np.float32).reshape(-1)
                if obs.size != obs_dim:
                    raise ValueError(f"{agent}'s observation has {obs.size} values, the model reads {obs_dim}; "
                                     "pad them as the VecEnv does (make_parallel_env pads with supersuit's "
                                     "pad_observations_v0)")
                rows.append(obs)
            return cls(np.stack(rows), "dict", agents=tuple((a, list(agent_names).index(a)) for a in observation))
        slots = np.asarray(observation, dtype=np.float32)
        if slots.ndim == 3 and slots.shape[1:] == (len(agent_names), obs_dim):
            return cls(slots.reshape(-1, obs_dim), "stacked", shape=slots.shape[:2])
        return cls(slots, "array")

    def actions(self, actions: np.ndarray) -> Any:
        """``predict``'s actions in the form the observation came in."""
        if self.form == "stacked":
            return actions.reshape(*self.shape, *actions.shape[1:])
        if self.form == "dict":
            return {agent: actions[slot] for agent, slot in self.agents}
        return actions


class RewardConfigWarning(UserWarning):
    """An env kwarg that shapes the learning reward cannot reach the algorithm's update (``unread_reward``)."""


def reward_kwargs(env_kwargs: Mapping[str, Any]) -> list[str]:
    """The env kwargs that change a learning reward: ``reward`` (when not "score") and the shaping terms set
    to other than their no-op value (``shaping_is_set``)."""
    shaping = sorted({k for keys in SHAPING.values() for k in keys if k in env_kwargs
                      and shaping_is_set(k, env_kwargs[k])})
    return (["reward"] if env_kwargs.get("reward", "score") != "score" else []) + shaping


def unread_reward(algo: str, env_kwargs: Mapping[str, Any], reads_reward: bool, reads_individual: bool) -> str | None:
    """Why ``env_kwargs`` that shape the learning reward cannot reach ``algo``'s update, or ``None``.

    ``reads_reward``: the algorithm learns the VecEnv reward (``global_reward: reward``, or any baseline);
    ``reads_individual``: its local critic learns the ``individual_reward`` info (``dual_critic``, eq. 13).
    """
    reward = env_kwargs.get("reward", "score")
    shaping = [k for k in reward_kwargs(env_kwargs) if k != "reward"]
    if reward != "score" and not reads_reward:
        return (f"env_kwargs reward: {reward} sets the VecEnv reward, but {algo} with global_reward: team learns "
                f"the team_reward info{' (and its local critic the individual reward)' if reads_individual else ''}"
                f": set global_reward: reward for it to learn it, or drop the kwarg")
    if shaping and not reads_individual and not (reads_reward and reward in ("individual", "score+individual")):
        fix = ("set reward: score+individual (the score plus the shaping) or reward: individual" if reads_reward
               else "set global_reward: reward and reward: score+individual")
        return (f"env_kwargs {', '.join(shaping)} shape{'s' if len(shaping) == 1 else ''} the individual reward, "
                f"which {algo} never learns here "
                f"(reward: {reward}{'' if reads_reward else ', global_reward: team'}): {fix}")
    return None
