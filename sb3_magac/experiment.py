"""The run manager behind the command line: training one run into rl-zoo's logs layout (:mod:`sb3_magac.runs`)
with evaluation and checkpoints (:mod:`sb3_magac.callbacks`), and scoring a model on whole episodes."""

from __future__ import annotations

import json
import shlex
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList

from .callbacks import CheckpointCallback, EvalScoreCallback
from .common.evaluation import ScoreLogCallback, confidence_interval, episode_scores
from .common.inputs import RewardConfigWarning, unknown_policy_option
from .common.off_policy import AgentLayout, MultiAgentOffPolicyAlgorithm
from .hyperparams import (
    ZooError,
    algo_class,
    check_entry,
    for_budget,
    hyperparams_for,
    merge,
    schedules,
    split_entry,
    unread_reward_kwargs,
)
from .provenance import source_commit, source_diff
from .runs import (
    EVAL_SEED,
    atomic_save,
    atomic_save_replay_buffer,
    atomic_write,
    checkpoint_wall_time,
    env_steps_of,
    load_model,
    new_run_dir,
    replay_buffer_beside,
)
from .stopping import held
from .wrappers import make_vec_env


class RandomAgent:
    """Uniform random actions with ``predict``'s signature: the floor every score is compared with."""

    def __init__(self, action_space: Any, seed: int = 0) -> None:
        self.action_space = action_space
        self.action_space.seed(seed)

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = False) -> tuple[np.ndarray, None]:
        return np.stack([self.action_space.sample() for _ in range(len(obs))]), None


def fit_to_env(model: Any, env: Any) -> None:
    """Let ``model`` act on ``env``: a multi-agent model takes the env's agent layout (another N works when
    the observation sizes match: transfer); any model gets a clear error for a size or action-form mismatch."""
    acts = getattr(model, "action_space", None)
    if acts is not None and acts.shape != env.action_space.shape:
        raise ValueError(f"the model acts with actions of shape {acts.shape}, {getattr(env, 'env_id', 'the env')} "
                         f"takes {env.action_space.shape}; run it with the training run's env kwargs "
                         "(planar_actions: true gives the 2-D force, mpe2's own form is 5-D)")
    if isinstance(model, MultiAgentOffPolicyAlgorithm):
        layout = AgentLayout.of(env)
        model._check_layout(layout)
        model.policy.set_agent_layout(layout.agent_classes)
    elif isinstance(model, BaseAlgorithm) and model.observation_space.shape != env.observation_space.shape:
        raise ValueError(f"the model sees observations of shape {model.observation_space.shape}, "
                         f"{getattr(env, 'env_id', 'the env')} gives {env.observation_space.shape}; "
                         f"train and run with the same observation sizes (num_agent_neighbors, ...)")


def score(model: Any, env_id: str, n_episodes: int, deterministic: bool = True, **env_kwargs: Any) -> np.ndarray:
    """Episode scores of ``model`` on fixed evaluation seeds (10 copies at a time)."""
    env = make_vec_env(env_id, n_envs=min(10, n_episodes), seed=EVAL_SEED, **env_kwargs)
    try:
        fit_to_env(model, env)
        return episode_scores(model, env, n_episodes, deterministic=deterministic)
    finally:
        env.close()


@dataclass
class TrainSpec:
    """Everything ``train_run`` needs; the CLI's ``train`` fills it from its flags."""

    algo: str = "magac"
    env_id: str = "cover-3"
    log_folder: Path = Path("logs")
    seed: int = 0
    params: dict[str, Any] = field(default_factory=dict)  # overrides of the zoo entry (-params, -n, --n-envs)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    eval_freq: int = 10_000  # agent-steps; <= 0: no periodic evaluation
    eval_episodes: int = 20
    final_episodes: int = 200  # whole episodes scored at the end; 0: none
    save_freq: int = -1
    save_replay_buffer: bool = False
    keep_checkpoints: int | None = None  # keep only the last K checkpoints (None: all)
    tensorboard_log: str | None = ""  # "": the run folder when tensorboard is installed; None: off
    device: str = "auto"
    progress_bar: bool = False
    trained_agent: Path | None = None  # -i: continue this zip
    total_timesteps: int | None = None  # a resumed segment of a longer run: config.yml records this budget
    verbose: int = 1
    argv: list[str] | None = None
    args: dict[str, Any] | None = None


DEFAULT_TIMESTEPS = 100_000  # a run's budget when neither the entry nor -n gives one


def resolve_config(algo: str, env_id: str, params: dict[str, Any], env_kwargs: dict[str, Any],
                   budget: int | None = None, verbose: bool = False) -> dict[str, Any]:
    """The zoo entry for (algo, env_id) at the run's budget, plus overrides, checked: what ``config.yml``
    records. Warns when an env kwarg that shapes the learning reward cannot reach the update
    (``hyperparams.unread_reward_kwargs``).

    The budget that picks the entry's ``budgets`` settings (``hyperparams.for_budget``) is ``budget`` (a
    resumed benchmark run's whole budget, whose ``params`` hold only the rest), else ``params``'
    ``n_timesteps``, else the entry's; ``verbose`` prints which settings it took."""
    if "budgets" in params:
        raise ZooError("-params budgets: budgets belongs in a zoo entry; give the settings for this run "
                       "themselves (e.g. -params n_steps:3)")
    entry, key = hyperparams_for(algo, env_id)
    n = budget or params.get("n_timesteps") or entry.get("n_timesteps", DEFAULT_TIMESTEPS)
    if isinstance(n, int) and not isinstance(n, bool) and "budgets" in entry:  # else check_config names it
        entry, bound = for_budget(entry, n)
        if verbose and bound is not None:
            print(f"zoo/{algo}.yml[{key}]: a run of {n} agent-steps takes the settings of its budgets[{bound}] "
                  f"(runs of at most {bound})", flush=True)
    entry.pop("budgets", None)
    config = merge(entry, params)
    if env_kwargs:
        config = merge(config, {"env_kwargs": env_kwargs})
    config = check_config(algo, config, f"zoo/{algo}.yml[{key}] with overrides")
    if (why := unread_reward_kwargs(algo, config)) is not None:
        warnings.warn(f"{algo} on {env_id}: {why} (as it stands the run learns what it would learn without "
                      "these env_kwargs)", UserWarning, stacklevel=2)
    return config


def check_config(algo: str, config: dict[str, Any], where: str) -> dict[str, Any]:
    """``check_entry`` and then the policy_kwargs keys against the policy class, so a bad key fails before
    a run, a trial or a queue exists; the config."""
    config = check_entry(algo, config, where)
    zoo, kwargs = split_entry(algo, config)
    _check_policy_kwargs(algo_class(algo)[0], zoo["policy"], kwargs.get("policy_kwargs") or {})
    return config


def _check_policy_kwargs(model_cls: type[BaseAlgorithm], policy: str, policy_kwargs: dict[str, Any]) -> None:
    policy_cls = model_cls.policy_aliases.get(policy) if isinstance(policy, str) else policy
    if policy_cls is None:
        raise ZooError(f"unknown policy {policy!r} for {model_cls.__name__}; use one of "
                       f"{', '.join(model_cls.policy_aliases)}")
    if (unknown := unknown_policy_option(policy_cls, policy_kwargs)) is not None:
        raise ZooError(unknown)


def _tensorboard(spec: TrainSpec, run_dir: Path) -> str | None:
    if spec.tensorboard_log is None:
        return None
    if spec.tensorboard_log:
        return str(Path(spec.tensorboard_log) / spec.env_id)
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return None
    return str(run_dir)


ACTIVATIONS = {"relu": "ReLU", "tanh": "Tanh", "elu": "ELU", "leaky_relu": "LeakyReLU", "gelu": "GELU",
               "silu": "SiLU"}


def _policy_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """YAML can only name an activation: ``activation_fn: tanh`` -> ``torch.nn.Tanh`` (no ``eval``)."""
    pk = dict(kwargs.get("policy_kwargs") or {})
    act = pk.get("activation_fn")
    if isinstance(act, str):
        import torch.nn as nn

        name = ACTIVATIONS.get(act.lower().removeprefix("nn."))
        if name is None:
            raise ZooError(f"unknown activation_fn {act!r}; use one of {', '.join(ACTIVATIONS)}")
        pk["activation_fn"] = getattr(nn, name)
    return {**kwargs, "policy_kwargs": pk} if pk else kwargs


def build(spec: TrainSpec, config: dict[str, Any]) -> tuple[BaseAlgorithm, Any]:
    """The env (``n_envs`` copies, seeded) and the model for a checked config; ``-i`` loads instead."""
    cls, _ = algo_class(spec.algo)
    zoo, kwargs = split_entry(spec.algo, config)
    kwargs = _policy_kwargs(kwargs)
    env = make_vec_env(spec.env_id, n_envs=zoo.get("n_envs", 1), seed=spec.seed, **zoo.get("env_kwargs", {}))
    try:
        with warnings.catch_warnings():  # resolve_config has warned about the entry's reward kwargs
            warnings.simplefilter("ignore", RewardConfigWarning)
            if spec.trained_agent is not None:
                loaded = schedules(spec.algo, {k: v for k, v in spec.params.items()
                                               if k not in ("policy_kwargs", *zoo)})
                model = load_model(spec.algo, spec.trained_agent, env=env, device=spec.device, **loaded)
                replay = replay_buffer_beside(spec.trained_agent)
                if replay.is_file():
                    model.load_replay_buffer(replay)
                    if spec.verbose:
                        print(f"continuing with the replay buffer saved beside it: {replay} "
                              f"({model.replay_buffer.size() * model.n_envs} agent-transitions)", flush=True)
            else:
                model = cls(zoo["policy"], env, seed=spec.seed, device=spec.device, verbose=0, **kwargs)
    except BaseException:
        env.close()
        raise
    return model, env


def _write_yaml(path: Path, data: Any) -> None:
    atomic_write(path, lambda p: p.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None)))


def train_run(spec: TrainSpec, on_eval: Callable[[int, float], bool] | None = None,
              run_dir: Path | None = None) -> dict[str, Any]:
    """Train one run into rl-zoo's layout (:mod:`sb3_magac.runs`) and return its results.

    Ctrl-C (or, under the command line, ``kill``: :mod:`sb3_magac.stopping`) saves the model (atomically),
    with checkpoints on also a checkpoint of the stop (a resume goes on from there), and re-raises
    ``KeyboardInterrupt`` after writing ``results.json`` with ``"interrupted": true``.
    """
    commit, diff = source_commit(), source_diff()  # before training: the code this process runs
    config = resolve_config(spec.algo, spec.env_id, spec.params, spec.env_kwargs, budget=spec.total_timesteps,
                            verbose=bool(spec.verbose))
    if spec.trained_agent is not None:  # continue: the run's own config (when beside the zip) plus overrides
        previous = Path(spec.trained_agent).with_name("config.yml")
        if previous.is_file():
            config = check_config(spec.algo, merge(yaml.safe_load(previous.read_text()), spec.params), str(previous))
    model, env = build(spec, config)  # bad input fails here, before a run folder exists
    run_dir = run_dir or new_run_dir(spec.log_folder, spec.algo, spec.env_id)
    model.tensorboard_log = _tensorboard(spec, run_dir)
    n_agents = int(env.num_agents)
    # a resumed benchmark run records its whole budget, not the rest it trains now (that is in params)
    _write_yaml(run_dir / "config.yml", config if spec.total_timesteps is None
                else {**config, "n_timesteps": spec.total_timesteps})
    if spec.args is not None:
        _write_yaml(run_dir / "args.yml", spec.args)
    (run_dir / "command.txt").write_text(shlex.join(spec.argv if spec.argv is not None else sys.argv) + "\n")
    if diff is not None and "+dirty" in (commit or ""):  # the uncommitted code this run trains with
        atomic_write(run_dir / "source.diff", lambda p: p.write_text(diff))
    callbacks: list[BaseCallback] = [ScoreLogCallback(run_dir / "monitor.csv")]
    eval_env = None
    if spec.eval_freq > 0 and spec.eval_episodes > 0:
        eval_env = make_vec_env(spec.env_id, n_envs=min(10, spec.eval_episodes), seed=EVAL_SEED,
                                **config.get("env_kwargs", {}))
        callbacks.append(EvalScoreCallback(eval_env, spec.eval_freq, spec.eval_episodes, run_dir, on_eval,
                                           verbose=spec.verbose))
    wall_before = checkpoint_wall_time(spec.trained_agent)  # resumed: the seconds its earlier segments took
    checkpoint = None
    if spec.save_freq > 0:
        checkpoint = CheckpointCallback(spec.save_freq, run_dir, spec.save_replay_buffer, spec.keep_checkpoints,
                                        wall_before)
        callbacks.append(checkpoint)
    final = run_dir / f"{spec.env_id}.zip"
    n_timesteps = int(config.get("n_timesteps", DEFAULT_TIMESTEPS))
    copies = int(config.get("n_envs", 1))
    starts = model.learning_starts
    if spec.trained_agent is None and n_timesteps <= starts:
        warnings.warn(f"{spec.algo} on {spec.env_id}: the budget, {n_timesteps} agent-steps, is not past "
                      f"learning_starts ({starts}): no gradient step will be taken (lower it, e.g. -params "
                      f"learning_starts:{n_timesteps // 4})", UserWarning, stacklevel=2)
    if spec.verbose:
        print(f"training {spec.algo} on {spec.env_id}: {n_timesteps} agent-steps = "
              f"{env_steps_of(n_timesteps, n_agents)} env steps ({n_agents} learning agents, "
              f"{copies} env cop{'y' if copies == 1 else 'ies'}), seed {spec.seed} -> {run_dir}", flush=True)
    t0, stop = time.time(), None
    try:
        model.learn(n_timesteps, callback=CallbackList(callbacks), progress_bar=spec.progress_bar,
                    reset_num_timesteps=spec.trained_agent is None,
                    tb_log_name=spec.algo if spec.tensorboard_log else "tensorboard")  # -tb DIR: DIR/<env>/<algo>_<i>
    except KeyboardInterrupt as err:  # Ctrl-C, or kill under the CLI (a ``Stopped``, which keeps its signal)
        stop = err
    finally:  # Ctrl-C, kill or an error: the model trained so far is saved, never a half-written zip
        with held():
            atomic_save(model, final)
            if spec.save_replay_buffer:
                atomic_save_replay_buffer(model, run_dir / "replay_buffer.pkl")
            if stop is not None and checkpoint is not None and getattr(checkpoint, "model", None) is not None:
                # a resume goes on from the stop, not from the checkpoint before it
                checkpoint.save()
        if eval_env is not None:
            eval_env.close()
    wall = wall_before + time.time() - t0
    result: dict[str, Any] = {"algo": spec.algo, "env_id": spec.env_id, "seed": spec.seed, "model": str(final),
                              "timesteps": int(model.num_timesteps),
                              "env_steps": int(env_steps_of(model.num_timesteps, n_agents)),
                              "n_agents": n_agents, "wall_time_s": round(wall, 1), "interrupted": stop is not None,
                              "commit": commit}
    if spec.trained_agent is not None:  # train -i: this run goes on from that zip (plot joins the two)
        result["continued_from"] = str(Path(spec.trained_agent).resolve())
    if stop is None and spec.final_episodes > 0:
        scores = score(model, spec.env_id, spec.final_episodes, **config.get("env_kwargs", {}))
        result.update(score=float(scores.mean()), score_ci=confidence_interval(scores), score_std=float(scores.std()),
                      n_episodes=len(scores))
    env.close()
    atomic_write(run_dir / "results.json", lambda p: p.write_text(json.dumps(result, indent=1) + "\n"))
    result["run_dir"] = run_dir
    if stop is not None:
        print(f"interrupted: model saved to {final}", file=sys.stderr, flush=True)
        raise stop
    return result
