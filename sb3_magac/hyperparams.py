"""The zoo: algorithms by name, their YAML hyperparameters, and ``key:value`` overrides from the command line.

``zoo/<algo>.yml`` maps env ids (``cover-3``, ``tag-3v1``, ...) and ``default`` to entries whose keys are
the algorithm's constructor arguments plus the zoo keys below. Files are read with ``yaml.safe_load``
only; values from the command line are parsed the same way (``-params gamma:0.95 policy_kwargs:"{hidden_dim:
64}"``). Every key and value type is checked against the algorithm's signature before anything runs.

A key that takes a schedule (``learning_rate``: SB3's ``float | Schedule``) also takes rl-zoo's string
``lin_<initial value>``: the value falls linearly from there to 0 over the run, ``value(p) = initial * p`` with
SB3's ``progress_remaining`` p (1 at the start, 0 at ``n_timesteps``). The entry and the run's config.yml keep
the string; :func:`split_entry` hands the algorithm SB3's ``LinearSchedule``.

An entry is tuned for a budget (its ``n_timesteps``, the paper's for most here), and what learns fastest in a
fifth of it can end lower at the whole (docs/results.md, sessions 51-52). ``budgets`` maps a bound in
agent-steps to the settings that replace the entry's for runs of at most that many: a run of ``n`` agent-steps
takes those of the smallest bound >= ``n`` (none when every bound is below ``n``), merged as ``-params`` are
(:func:`merge`), and ``-params`` go on top. :func:`for_budget` does it; the run's config.yml records the
result, without ``budgets``.
"""

from __future__ import annotations

import re
import types
import typing
from collections.abc import Callable
from importlib import resources
from typing import Any

import yaml
from stable_baselines3 import SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.utils import LinearSchedule

from .common.inputs import init_parameters, reward_kwargs, unread_reward
from .maac import MAAC
from .maddpg import MADDPG
from .magac import MAGAC
from .masac import MASAC

# name -> (class, default policy); issue 5's baselines register here too
ALGOS: dict[str, tuple[type[BaseAlgorithm], str]] = {
    "magac": (MAGAC, "GraphPolicy"),
    "magac-dd": (MAGAC, "GraphPolicy"),  # MAGAC with dual_critic: true in its zoo file
    "masac": (MASAC, "MlpPolicy"),
    "maac": (MAAC, "MAACPolicy"),
    "maddpg": (MADDPG, "MADDPGPolicy"),
    "sac": (SAC, "MlpPolicy"),
}
# keys of a zoo entry that are not constructor arguments
ZOO_KEYS = {
    "n_timesteps": "the budget in SB3 timesteps = agent-steps (env steps x learning agents)",
    "n_envs": "env copies stepped together (each gives N slots)",
    "policy": "the policy name (default: the algorithm's own)",
    "env_kwargs": "a mapping of keyword arguments for the env id",
    "budgets": "settings for shorter runs: {max n_timesteps: {key: value, ...}}, the smallest bound >= the run's",
}
# constructor arguments the zoo does not set (the CLI does)
NOT_FROM_ZOO = {"self", "env", "policy", "tensorboard_log", "verbose", "seed", "device", "_init_setup_model"}


class ZooError(ValueError):
    """A zoo file, entry, key or value that cannot be used; the message says which and what would do."""


def algo_class(algo: str) -> tuple[type[BaseAlgorithm], str]:
    """``"magac"`` -> (``MAGAC``, ``"GraphPolicy"``); an unknown name lists the known ones."""
    try:
        return ALGOS[algo.lower()]
    except KeyError:
        raise ZooError(f"unknown algo {algo!r}; use one of {', '.join(sorted(ALGOS))}") from None


def _hints(fn: Callable[..., Any]) -> dict[str, Any]:
    from stable_baselines3.common import type_aliases
    from stable_baselines3.common.vec_env import VecEnv

    try:  # SB3's aliases name VecEnv as a forward reference
        return typing.get_type_hints(fn, localns={**vars(type_aliases), "VecEnv": VecEnv})
    except Exception:  # unresolvable annotations: types are then not checked
        return {}


def _all_hints(cls: type) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for klass in reversed(cls.__mro__):
        if "__init__" in vars(klass) and klass is not object:
            out.update(_hints(klass.__init__))
    return out


def valid_keys(algo: str) -> list[str]:
    """Every key a zoo entry of ``algo`` may have."""
    cls, _ = algo_class(algo)
    return sorted((set(init_parameters(cls)) - NOT_FROM_ZOO) | set(ZOO_KEYS))


def _accepts(tp: Any, value: Any) -> bool:
    """Whether a YAML value fits the annotation ``tp`` (ints pass for floats; callables are not checked)."""
    if tp is Any or tp is None:
        return True
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return any(_accepts(t, value) for t in typing.get_args(tp))
    if tp is type(None):
        return value is None
    if origin is not None:
        tp = origin
    if tp is Callable:
        return callable(value)
    if not isinstance(tp, type):
        return True
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if tp is tuple:
        return isinstance(value, (tuple, list))
    if issubclass(tp, dict):
        return isinstance(value, dict)
    try:
        return isinstance(value, tp)
    except TypeError:
        return True


SCHEDULE_PREFIX = "lin_"  # rl-zoo's linear schedule: lin_0.001


def _takes_schedule(tp: Any) -> bool:
    """Whether the annotation ``tp`` accepts a callable (SB3's ``Schedule``)."""
    return tp is not None and tp is not Any and _accepts(tp, abs)


def parse_schedule(key: str, value: str, where: str) -> LinearSchedule:
    """``"lin_0.001"`` -> SB3's ``LinearSchedule(0.001, 0, 1)`` (``0.001 * progress_remaining``); anything else
    raises ``ZooError`` saying how a schedule is written."""
    if _is_number(value):
        raise _yaml_text(key, value, where)
    text = value.removeprefix(SCHEDULE_PREFIX) if value.startswith(SCHEDULE_PREFIX) else "nan"
    start = float(text) if _is_number(text) else float("nan")
    if not 0 < start < float("inf"):
        raise ZooError(f"{where}: {key}={value!r} is neither a number nor a schedule; write a number (0.001) or "
                       f"{SCHEDULE_PREFIX}<initial value> (e.g. {key}: {SCHEDULE_PREFIX}0.001, which falls linearly "
                       f"to 0 by the end of the run)")
    return LinearSchedule(start, 0.0, 1.0)


def check_entry(algo: str, entry: dict[str, Any], where: str) -> dict[str, Any]:
    """Raise ``ZooError`` naming the first unknown key or mistyped value of ``entry``; return it."""
    if not isinstance(entry, dict):
        raise ZooError(f"{where}: an entry must be a mapping of key: value, got {type(entry).__name__}")
    cls, _ = algo_class(algo)
    allowed = valid_keys(algo)
    hints, params = _all_hints(cls), init_parameters(cls)
    for key, value in entry.items():
        if key not in allowed:
            raise ZooError(f"{where}: unknown key {key!r} for {algo}; valid keys: {', '.join(allowed)}")
        if key in ("env_kwargs", "policy_kwargs") and not isinstance(value, dict):
            raise ZooError(f"{where}: {key} must be a mapping (e.g. {key}: {{hidden_dim: 64}}), got {value!r}")
        if key == "budgets":
            _check_budgets(algo, value, where)
            continue
        if key in ("n_timesteps", "n_envs") and (not isinstance(value, int) or isinstance(value, bool) or value < 1):
            raise ZooError(f"{where}: {key} must be a positive integer, got {value!r}")
        if key == "policy" and not isinstance(value, str):
            raise ZooError(f"{where}: policy must be a policy name, got {value!r}")
        if key == "train_freq":
            _check_train_freq(value, where)
            continue
        if key == "ent_coef" and isinstance(value, str) and not re.fullmatch(r"auto(_\d*\.?\d+(e-?\d+)?)?", value):
            raise ZooError(f"{where}: ent_coef={value!r}: give a number, 'auto' or 'auto_<initial value>' "
                           "(e.g. auto_0.1), as SB3 reads it")
        _check_range(key, value, where)
        if key in params and key in hints and isinstance(value, str) and _takes_schedule(hints[key]):
            parse_schedule(key, value, where)
        elif key in params and key in hints and not _accepts(hints[key], value):
            if isinstance(value, str) and _accepts(hints[key], 0.5) and _is_number(value):
                raise _yaml_text(key, value, where)
            if isinstance(value, str) and value.startswith(SCHEDULE_PREFIX):
                raise ZooError(f"{where}: {key} takes a number, not a schedule ({value!r}); only keys that "
                               f"{algo} types as a Schedule (learning_rate) take {SCHEDULE_PREFIX}<initial value>")
            raise ZooError(f"{where}: {key}={value!r} has the wrong type ({type(value).__name__}); "
                           f"{algo} expects {_type_name(hints[key])} (default {params[key].default!r})")
    return entry


def _check_budgets(algo: str, budgets: Any, where: str) -> None:
    """``budgets``: a mapping of positive integer bounds (agent-steps) to entries without ``n_timesteps`` or
    ``budgets`` of their own, each checked as an entry."""
    example = "budgets: {150000: {n_steps: 3}}"
    if not isinstance(budgets, dict) or not budgets:
        raise ZooError(f"{where}: budgets must be a non-empty mapping of agent-steps to settings "
                       f"(e.g. {example}), got {budgets!r}")
    for bound, settings in budgets.items():
        if not isinstance(bound, int) or isinstance(bound, bool) or bound < 1:
            raise ZooError(f"{where}: budgets key {bound!r} must be a positive integer of agent-steps (the most "
                           f"n_timesteps its settings are for), e.g. {example}")
        if not isinstance(settings, dict):
            raise ZooError(f"{where}: budgets[{bound}] must be a mapping of key: value, got {settings!r}")
        if nested := [k for k in ("n_timesteps", "budgets") if k in settings]:
            raise ZooError(f"{where}: budgets[{bound}] cannot set {nested[0]}: the bound is the budget it is for")
        check_entry(algo, settings, f"{where}.budgets[{bound}]")


def for_budget(entry: dict[str, Any], n_timesteps: int) -> tuple[dict[str, Any], int | None]:
    """The entry for a run of ``n_timesteps`` agent-steps, without ``budgets``: its ``budgets`` settings of the
    smallest bound >= ``n_timesteps`` merged in (:func:`merge`); and that bound, or None when none applies."""
    budgets = entry.get("budgets") or {}
    base = {k: v for k, v in entry.items() if k != "budgets"}
    bound = min((b for b in budgets if b >= n_timesteps), default=None)
    return (base, None) if bound is None else (merge(base, budgets[bound]), bound)


def _yaml_text(key: str, value: str, where: str) -> ZooError:
    return ZooError(f"{where}: {key}={value!r} is a string: YAML reads an exponent without a dot as text; write "
                    f"{float(value)!r} (or 1.0e-3 for 1e-3)")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def unread_reward_kwargs(algo: str, config: dict[str, Any]) -> str | None:
    """Why the ``env_kwargs`` of ``config`` that shape the learning reward cannot reach ``algo``'s update, or
    ``None`` when they do (or there are none).

    The VecEnv gives a learner three rewards (DESIGN.md's table): its reward (the ``reward`` kwarg's choice;
    shaping terms such as ``difference_reward`` enter it only through the individual reward, so with
    ``reward: individual`` or ``score+individual``), the ``team_reward`` info (no kwarg changes it) and the
    ``individual_reward`` info (shaping terms included). An algorithm with ``global_reward: team`` (MAGAC's,
    MASAC's default) learns the team reward alone, plus, with ``dual_critic: true``, the individual reward in
    its local critic (eq. 13); the others learn the VecEnv reward.
    """
    env_kwargs = config.get("env_kwargs") or {}
    if not reward_kwargs(env_kwargs):
        return None
    params = init_parameters(algo_class(algo)[0])

    def value(key: str) -> Any:
        return config[key] if key in config else params[key].default if key in params else None

    return unread_reward(algo, env_kwargs, value("global_reward") in (None, "reward"), bool(value("dual_critic")))


def _type_name(tp: Any) -> str:
    return str(tp).replace("typing.", "") if not isinstance(tp, type) else tp.__name__


def zoo_file(algo: str) -> str:
    """The text of ``zoo/<algo>.yml`` shipped with the package."""
    algo_class(algo)
    path = resources.files("sb3_magac.zoo") / f"{algo.lower()}.yml"
    if not path.is_file():
        raise ZooError(f"no zoo file for {algo!r} (looked for {path}); algorithms with one: "
                       f"{', '.join(zoo_algos())}")
    return path.read_text()


def zoo_algos() -> list[str]:
    """Algorithms that ship a ``zoo/<algo>.yml``."""
    return sorted(a for a in ALGOS if (resources.files("sb3_magac.zoo") / f"{a}.yml").is_file())


def load_zoo(algo: str) -> dict[str, dict[str, Any]]:
    """All entries of ``zoo/<algo>.yml`` (``yaml.safe_load``), each checked."""
    try:
        data = yaml.safe_load(zoo_file(algo))
    except yaml.YAMLError as err:
        raise ZooError(f"zoo/{algo}.yml is not valid YAML: {err}") from None
    if not isinstance(data, dict):
        raise ZooError(f"zoo/{algo}.yml must map env ids to entries")
    return {env: check_entry(algo, entry or {}, f"zoo/{algo}.yml[{env}]") for env, entry in data.items()}


def hyperparams_for(algo: str, env_id: str) -> tuple[dict[str, Any], str]:
    """The zoo entry for ``env_id`` (else ``default``) and which key it came from."""
    zoo = load_zoo(algo)
    key = env_id if env_id in zoo else "default"
    if key not in zoo:
        raise ZooError(f"zoo/{algo}.yml has no entry for {env_id!r} and no 'default'; entries: {', '.join(zoo)}")
    return dict(zoo[key]), key


def parse_overrides(pairs: list[str] | None, what: str = "-params") -> dict[str, Any]:
    """``["gamma:0.95", "policy_kwargs:{hidden_dim: 64}"]`` -> a dict; values are YAML (``yaml.safe_load``)."""
    out: dict[str, Any] = {}
    for pair in pairs or []:
        key, sep, text = pair.partition(":")
        if not sep or not key:
            raise ZooError(f"{what}: expected key:value, got {pair!r} (e.g. {what} gamma:0.95)")
        try:
            out[key.strip()] = value = yaml.safe_load(text) if text.strip() else None
        except yaml.YAMLError as err:
            raise ZooError(f"{what}: the value of {key!r} is not valid YAML ({text!r}): {err}") from None
        if isinstance(value, dict) and (glued := [k for k, v in value.items() if v is None and ":" in str(k)]):
            raise ZooError(f"{what}: {key}:{text} reads {glued[0]!r} as a key; YAML needs a space after the "
                           f"colon: {key}:{{{str(glued[0]).replace(':', ': ', 1)}, ...}}")
    return out


def merge(entry: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """The entry with ``overrides`` applied; mappings (``policy_kwargs``, ``env_kwargs``) merge key by key."""
    out = dict(entry)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = {**out[key], **value}
        else:
            out[key] = value
    return out


# the ranges of numeric keys that SB3 or the update would otherwise take and fail on (or learn nothing with)
RANGES: dict[str, tuple[float, float | None]] = {
    "gamma": (0.0, 1.0), "tau": (0.0, 1.0), "decay": (0.0, 1.0), "batch_size": (1, None), "buffer_size": (1, None),
    "learning_starts": (0, None), "target_update_interval": (1, None), "policy_delay": (1, None),
}


def _check_range(key: str, value: Any, where: str) -> None:
    low, high = RANGES.get(key, (None, None))
    if low is None or not isinstance(value, int | float) or isinstance(value, bool):
        return
    if value < low or (high is not None and value > high):
        span = f"between {low} and {high}" if high is not None else f">= {low}"
        raise ZooError(f"{where}: {key}={value!r} is out of range: it must be {span}")


def _check_train_freq(value: Any, where: str) -> None:
    """``train_freq``: env steps between updates, ``N`` or ``[N, step]`` as rl-zoo writes it. Episodes are
    refused: SB3 trains per episode only with one env slot, and a multi-agent VecEnv has one per agent."""
    steps = value[0] if isinstance(value, list | tuple) and len(value) == 2 else value
    unit = value[1] if isinstance(value, list | tuple) and len(value) == 2 else "step"
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1 or unit not in ("step", "episode"):
        raise ZooError(f"{where}: train_freq must be a number of steps >= 1 or [N, step], got {value!r}")
    if unit == "episode":
        raise ZooError(f"{where}: train_freq {value!r}: training every N episodes needs a VecEnv of one slot in "
                       "SB3, and a multi-agent one has a slot per agent; give steps (train_freq: 25 is once an "
                       "episode of the particle worlds)")


def split_entry(algo: str, config: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(zoo keys, constructor kwargs) of a checked entry; ``policy`` is filled with the algorithm's default and
    ``lin_<v>`` strings become schedules (:func:`schedules`)."""
    _, policy = algo_class(algo)
    if "budgets" in config:
        raise ZooError("budgets reached split_entry: resolve the entry for the run's budget first "
                       "(hyperparams.for_budget)")
    zoo = {k: config[k] for k in ZOO_KEYS if k in config}
    zoo.setdefault("policy", policy)
    return zoo, schedules(algo, {k: v for k, v in config.items() if k not in ZOO_KEYS})


def schedules(algo: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` with each ``lin_<v>`` string of a key that takes a schedule replaced by SB3's
    ``LinearSchedule`` (what the algorithm's constructor or ``load`` is given)."""
    hints = _all_hints(algo_class(algo)[0])
    out = {k: parse_schedule(k, v, "-params") if isinstance(v, str) and _takes_schedule(hints.get(k)) else v
           for k, v in kwargs.items()}
    if isinstance(out.get("train_freq"), list):  # YAML has no tuples: [4, step] -> SB3's (4, "step")
        out["train_freq"] = tuple(out["train_freq"])
    return out


def dump_entry(config: dict[str, Any]) -> str:
    """A zoo entry as YAML, keys in the file's order."""
    return yaml.safe_dump(config, sort_keys=False, default_flow_style=None)
