"""The scenario registry: env ids -> wrapped mpe2 ParallelEnvs -> ``MultiAgentVecEnv``.

| id            | mpe2 env              | team reward (global critic)      | individual reward (local) | score     |
|---------------|-----------------------|----------------------------------|---------------------------|-----------|
| ``cover-N``   | simple_spread(N)      | ``scenario.global_reward``       | ``scenario.reward(agent)`` | team+ind. |
| ``formation-N``| simple_formation(N)  | the shared reward               | 0                          | team      |
| ``tag-PvQ``   | simple_tag(Q, P)      | the predator's mpe2 reward       | +10 per contact of its own | team      |

(tag's ``overlap_penalty=c`` subtracts ``c`` from a predator's individual reward for each other predator
it overlaps, ``pincer_bonus=b`` adds ``b`` for each other predator touching the same prey from the
opposite side, ``spread_shaping=c`` adds the potential-based term ``Phi_i(s') - Phi_i(s)`` of
``spread_potential`` (a predator near the prey with no other near predator on its side); cover's
``difference_reward=w`` adds w times each agent's difference reward D_i to its individual reward and
``collision_weight=c`` scales the collisions there:
shaping terms for the learners, never part of the score; on any id ``agent_id=True`` appends a one-hot
of each learning agent's index to its observation, ``with_agent_ids``, and ``planar_actions=True`` makes
each learning agent's action the 2-D force itself, ``PlanarActions``.)

(DESIGN.md, "The scenarios and the score".) Each family resolves to the newest version mpe2 installs
(``simple_spread_v3`` / ``simple_formation_v1`` / ``simple_tag_v3`` in mpe2 1.1, ``_v4`` / ``_v2`` /
``_v4`` in 1.2, renamed for a change that only ``terminate_on_success=True`` turns on, which these ids
leave off; tests/test_wrappers.py pins each id's trajectories to those of mpe2 1.1.1, which every
result in docs/results.md was measured on). Any other mpe2 module name (``"simple_line_v2"``), or a family name
(``"simple_line"``), takes the generic path: team = the agent's own mpe2 reward, individual = 0,
score = the sum of rewards. Defaults: continuous actions, 25-step episodes.
"""

from __future__ import annotations

import difflib
import functools
import importlib
import importlib.metadata
import inspect
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import supersuit as ss
from gymnasium import spaces
from pettingzoo.utils.env import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper

from .scripted import PREY_POLICIES, ScriptedAgents, planar_action
from .vec_env import MultiAgentVecEnv


class Split(NamedTuple):
    """Per learning agent, after one step: the rewards the critics learn and what the agent scores."""

    team: dict[str, float]  # the global critic's reward
    individual: dict[str, float]  # the local critic's reward
    score: dict[str, float]  # this agent-step's share of the episode score
    reward: dict[str, float]  # the reward the VecEnv returns (what a single-agent learner maximizes)


SplitFn = Callable[[ParallelEnv, list[str], dict[str, float]], Split]
LEARNING_REWARDS = ("score", "individual", "team", "score+individual")


def _agent(world: Any, name: str) -> Any:
    return next(a for a in world.agents if a.name == name)


def split_cover(env: ParallelEnv, agents: list[str], rewards: dict[str, float],
                difference_reward: float = 0.0, collision_weight: float = 1.0) -> Split:
    """simple_spread: team = ``global_reward`` (minus the summed nearest-agent distances), individual =
    ``reward(agent)`` (minus its collisions); each agent-step scores team + collisions.

    ``difference_reward=w`` adds w times the agent's difference reward (Wolpert & Tumer's D_i = G(z) -
    G(z_-i), ``coverage_difference``) to its individual reward: a shaping term for the learners, never
    part of the score. Learned beside the score (``reward="score+individual"``, w = 3: zoo's cover-10
    entries); alone it does not learn (docs/results.md, session 36). ``collision_weight=c`` scales the
    collisions in the individual reward (never in the score): beside the score, c = 0 learns
    ``score + w D_i``, the agent's collisions counted once, as the score counts them, where the default
    c = 1 counts them twice."""
    base = env.unwrapped
    team = float(base.scenario.global_reward(base.world))
    collisions = {a: float(base.scenario.reward(_agent(base.world, a), base.world)) for a in agents}
    score = {a: team + collisions[a] for a in agents}
    ind = {a: collision_weight * collisions[a] for a in agents} if collision_weight != 1.0 else collisions
    if difference_reward:
        diff = coverage_difference(base.world)
        ind = {a: ind[a] + difference_reward * diff[a] for a in agents}
    return Split({a: team for a in agents}, ind, score, score)


def coverage_difference(world: Any) -> dict[str, float]:
    """Each agent's difference reward on simple_spread's team reward G = -sum_l min_j |p_j - l|: G less
    G recomputed without the agent, i.e. for every landmark it is the nearest agent to, the second-nearest
    agent's distance minus its own (>= 0; 0 for an agent nearest to no landmark). It moves exactly as G
    does with the agent's own position, without the other agents' noise (N = 10: one term in ten)."""
    agents = np.array([a.state.p_pos for a in world.agents])  # (N, 2)
    marks = np.array([m.state.p_pos for m in world.landmarks])  # (L, 2)
    dist = np.linalg.norm(agents[:, None, :] - marks[None, :, :], axis=-1)  # (N, L)
    diff = np.zeros(len(agents))
    if len(agents) > 1:
        two = np.partition(dist, 1, axis=0)[:2]  # (2, L): the nearest and second-nearest distances
        np.add.at(diff, dist.argmin(axis=0), two[1] - two[0])
    return {a.name: float(d) for a, d in zip(world.agents, diff, strict=True)}


def split_shared(env: ParallelEnv, agents: list[str], rewards: dict[str, float]) -> Split:
    """Team = the agent's own mpe2 reward, no individual reward, score = reward.

    simple_formation (``formation-N``) is built by mpe2 with ``local_ratio=0``, so each agent's reward
    *is* the shared ``global_reward`` (not recomputed: it runs a Hungarian matching). Any other mpe2 env
    (the generic path) is split this way too."""
    team = {a: float(rewards[a]) for a in agents}
    return Split(team, {a: 0.0 for a in agents}, team, team)


def split_tag(env: ParallelEnv, agents: list[str], rewards: dict[str, float],
              overlap_penalty: float = 0.0, pincer_bonus: float = 0.0) -> Split:
    """simple_tag: a predator's mpe2 reward (+10 for every predator-prey contact) is the team reward;
    its individual reward is +10 for each of its own contacts, less ``overlap_penalty`` for each other
    predator it overlaps (mpe2's ``is_collision``), plus ``pincer_bonus`` for each other predator that
    touches the same prey from the opposite side (the two predators' offsets from the prey at more than
    90 degrees: a pincer, what scripted ``surround`` predators do and the learners do not). Both are
    shaping terms, 0 by default, that the score never sees; only predators score. A learning prey gets
    its own mpe2 reward as both team and individual reward."""
    base = env.unwrapped
    world, scenario = base.world, base.scenario
    prey, hunters = scenario.good_agents(world), scenario.adversaries(world)
    team, ind, score = {}, {}, {}
    for a in agents:
        agent = _agent(world, a)
        team[a] = float(rewards[a])
        if agent.adversary:
            ind[a] = 10.0 * sum(scenario.is_collision(p, agent) for p in prey)
            if overlap_penalty or pincer_bonus:  # (shaping only: the default split does no extra work)
                others = [h for h in hunters if h is not agent]
                ind[a] -= overlap_penalty * sum(scenario.is_collision(h, agent) for h in others)
                ind[a] += pincer_bonus * sum(pincer_count(scenario, agent, p, others) for p in prey)
            score[a] = team[a]
        else:
            ind[a], score[a] = team[a], 0.0
    return Split(team, ind, score, team)


def pincer_count(scenario: Any, hunter: Any, prey: Any, others: list[Any]) -> int:
    """How many of ``others`` touch ``prey`` from the side opposite ``hunter`` (0 unless ``hunter``
    touches it too): their offsets from the prey have a negative dot product."""
    if not scenario.is_collision(prey, hunter):
        return 0
    mine = hunter.state.p_pos - prey.state.p_pos
    return sum(bool(scenario.is_collision(prey, h)) and float(np.dot(mine, h.state.p_pos - prey.state.p_pos)) < 0
               for h in others)


SPREAD_RADIUS = 0.5  # spread_potential: a predator counts from this distance to the prey in (contact: 0.125)


def spread_potential(env: ParallelEnv, weight: float) -> dict[str, float]:
    """A tag predator's potential for ``spread_shaping``: ``Phi_i = weight * w_i * (1 - max_j w_j (1 + cos
    theta_ij) / 2)``, where ``w_k = max(0, 1 - d_k / SPREAD_RADIUS)`` is predator k's closeness to the prey
    nearest predator i (``d_k`` its distance to it) and ``theta_ij`` the angle between i's and j's offsets
    from that prey. High when i is near the prey and no other near predator is on its side, as scripted
    ``surround`` predators are (benchmarks/tag_scripted.py); in ``[0, weight]``. Paid as ``Phi_i(s') -
    Phi_i(s)`` (Ng et al. 1999's shaping with gamma 1: over an episode it sums to ``Phi(s_T) - Phi(s_0)``),
    so it pays for moving to a free side, not for staying there."""
    world = env.unwrapped.world
    hunters = [a for a in world.agents if a.adversary]
    prey = np.array([a.state.p_pos for a in world.agents if not a.adversary])  # (Q, 2)
    if len(hunters) == 0 or len(prey) == 0:
        return {}
    pos = np.array([h.state.p_pos for h in hunters])  # (P, 2)
    offsets = pos[:, None, :] - prey[None, :, :]  # (P, Q, 2)
    dist = np.linalg.norm(offsets, axis=-1)  # (P, Q)
    close = np.clip(1.0 - dist / SPREAD_RADIUS, 0.0, None)  # (P, Q)
    unit = offsets / np.maximum(dist, 1e-8)[..., None]
    phi = {}
    for i, hunter in enumerate(hunters):
        q = int(dist[i].argmin())
        same_side = (1.0 + unit[:, q] @ unit[i, q]) / 2.0  # (P,): 1 on i's side of the prey, 0 opposite
        crowd = np.delete(close[:, q] * same_side, i)
        phi[hunter.name] = weight * float(close[i, q]) * (1.0 - float(crowd.max(initial=0.0)))
    return phi


Potential = Callable[[ParallelEnv], dict[str, float]]


class RewardSplit(BaseParallelWrapper):
    """Adds ``team_reward``, ``individual_reward``, ``score`` and ``env_reward`` (mpe2's own reward) to
    each agent's info. The reward it returns is the agent's learning reward: by default its per-step
    ``score`` (team + individual on cover), or, for agents that do not score (a learning prey), its mpe2
    reward. The episode score (``episode.r``) is summed from ``score`` whatever the learning reward.

    :param agent_obs_dims: unpadded observation size per agent (read by ``MultiAgentVecEnv``).
    :param reward: the learning reward, one of ``LEARNING_REWARDS``: ``"score"`` (default), or the
        ``"individual"`` / ``"team"`` reward of the split (what MAGAC's local / global critic learns), so
        a single-critic learner (SAC, MAAC, MASAC, MADDPG) can be given the same signal, or
        ``"score+individual"``, the two summed (the score plus a shaping term such as cover's
        ``difference_reward``; on cover without one it counts the agent's collisions twice).
    :param potential: ``Phi(env) -> {agent: value}`` read at each reset and after each step; each agent's
        individual reward gains ``Phi(s') - Phi(s)`` (potential-based shaping, tag's ``spread_shaping``).
    """

    def __init__(self, env: ParallelEnv, split: SplitFn, agent_obs_dims: dict[str, int],
                 reward: str = "score", potential: Potential | None = None) -> None:
        super().__init__(env)
        if reward not in LEARNING_REWARDS:
            raise ValueError(f"unknown reward {reward!r}; use one of {LEARNING_REWARDS}")
        self.split, self.reward, self.potential = split, reward, potential
        self._field = "reward" if reward in ("score", "score+individual") else reward  # returned (+ individual)
        self.agent_obs_dims = dict(agent_obs_dims)
        self._phi: dict[str, float] = {}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        obs, infos = self.env.reset(seed=seed, options=options)
        if self.potential is not None:
            self._phi = self.potential(self.env)
        return obs, infos

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        split = self.split(self.env, list(rewards), rewards)
        if self.potential is not None:
            phi, before = self.potential(self.env), self._phi
            split = split._replace(individual={a: r + phi.get(a, 0.0) - before.get(a, 0.0)
                                               for a, r in split.individual.items()})
            self._phi = phi
        for a in rewards:
            infos[a] = {**infos.get(a, {}), "team_reward": split.team[a], "individual_reward": split.individual[a],
                        "score": split.score[a], "env_reward": float(rewards[a])}
        if self.reward == "score+individual":
            return obs, {a: split.reward[a] + split.individual[a] for a in rewards}, terms, truncs, infos
        return obs, getattr(split, self._field), terms, truncs, infos


@dataclass(frozen=True)
class ScenarioSpec:
    """How an env id maps onto mpe2: the module, fixed kwargs, and the reward split."""

    module: str
    fixed: dict[str, Any]
    split: SplitFn


# the env kwargs this package adds to mpe2's, with what each does (the unknown-kwarg error quotes them)
WRAPPER_KWARGS = {"prey": "tag only: 'random' (default), 'flee' or 'learn'",
                  "reward": "the VecEnv's learning reward: 'score' (default), 'individual', 'team' or "
                            "'score+individual'",
                  "overlap_penalty": "tag only: subtracted from a predator's individual reward for each other "
                                     "predator it overlaps (default 0; the score is unchanged)",
                  "pincer_bonus": "tag only: added to a predator's individual reward for each other predator "
                                  "touching the same prey from the opposite side (default 0; the score is unchanged)",
                  "spread_shaping": "tag only: c adds c times the change of a predator's spread potential (near "
                                    "the prey, with no other near predator on its side; spread_potential) to its "
                                    "individual reward (default 0; the score is unchanged)",
                  "difference_reward": "cover only: w adds w times each agent's difference reward (its own "
                                       "share of the team reward) to its individual reward (default 0; the score "
                                       "is unchanged)",
                  "collision_weight": "cover only: c multiplies the agent's collisions in its individual reward "
                                      "(default 1; 0 with reward: score+individual counts them once, as the "
                                      "score does; the score is unchanged)",
                  "agent_id": "True appends a one-hot of the agent's index (among the learning agents) to its "
                              "observation, so agents that share parameters can take different roles (default "
                              "False; the observation then grows with N, so no transfer across N)",
                  "planar_actions": "True makes each learning agent's action the 2-D force in [-1, 1]^2 in place of "
                                    "mpe2's [no_action, left, right, down, up] (default False)"}
TAG_SHAPING = ("overlap_penalty", "pincer_bonus", "spread_shaping")  # tag's shaping terms: numbers >= 0
SHAPING = {split_tag: TAG_SHAPING, split_cover: ("difference_reward", "collision_weight")}  # a split's shaping kwargs
SHAPING_DEFAULTS = {"collision_weight": 1.0}  # a shaping kwarg's no-op value where it is not 0
FAMILIES = ("cover-N", "formation-N", "tag-PvQ", "<any mpe2 module or family, e.g. simple_line>")


def shaping_is_set(key: str, value: Any) -> bool:
    """Whether shaping kwarg ``key`` at ``value`` changes the learning reward: anything but its no-op value
    (0, or ``SHAPING_DEFAULTS``')."""
    return value != SHAPING_DEFAULTS.get(key, 0)


@functools.cache
def _mpe2_modules() -> list[str]:
    from mpe2.all_modules import mpe_environments

    return sorted(name.split("/")[-1] for name in mpe_environments)  # (a cached list: do not mutate)


def _newest(family: str) -> str | None:
    """The newest installed ``<family>_v<k>`` mpe2 module, or None."""
    pattern = rf"{re.escape(family)}_v(\d+)"
    versions = [(int(m[1]), name) for name in _mpe2_modules() if (m := re.fullmatch(pattern, name))]
    return max(versions)[1] if versions else None


def mpe2_module(family: str) -> str:
    """The newest installed version of an mpe2 env family: ``"simple_spread"`` -> ``"simple_spread_v4"``
    under mpe2 1.2 (``"simple_spread_v3"`` under 1.1). mpe2 renames a module when it changes any
    behaviour (1.2 did, for an option the scenarios here leave off), so no version is hard-coded."""
    if (name := _newest(family)) is None:
        raise ValueError(f"mpe2 has no {family!r} env; installed: {', '.join(_mpe2_modules())}")
    return name


def parse_env_id(env_id: str) -> ScenarioSpec:
    """``cover-3`` / ``formation-10`` / ``tag-3v1`` / an mpe2 module name -> its ``ScenarioSpec``."""
    if m := re.fullmatch(r"(cover|formation)-(\d+)", env_id):
        if int(m[2]) < 1:
            raise ValueError(f"env id {env_id!r} has no agents: {m[1]}-N needs N >= 1 (e.g. {m[1]}-3)")
        family, split = ("simple_spread", split_cover) if m[1] == "cover" else ("simple_formation", split_shared)
        return ScenarioSpec(mpe2_module(family), {"N": int(m[2])}, split)
    if m := re.fullmatch(r"tag-(\d+)v(\d+)", env_id):
        p, q = int(m[1]), int(m[2])
        if p < 1 or q < 1:
            raise ValueError(f"env id {env_id!r}: tag-PvQ needs P >= 1 predators and Q >= 1 prey (e.g. tag-3v1)")
        return ScenarioSpec(mpe2_module("simple_tag"), {"num_adversaries": p, "num_good": q,
                                                       "num_obstacles": 3 if (p, q) == (6, 2) else 2}, split_tag)
    modules = _mpe2_modules()
    name = env_id.removeprefix("mpe2.")
    if name in modules:
        return ScenarioSpec(name, {}, split_shared)
    if newest := _newest(name):  # a family name: its newest version
        return ScenarioSpec(newest, {}, split_shared)
    if (family := re.fullmatch(r"(.+)_v\d+", name)) and (newest := _newest(family[1])):  # another version
        raise ValueError(f"mpe2 {importlib.metadata.version('mpe2')} has no {name!r}: it installs "
                         f"{newest!r}; pass {family[1]!r} for the newest version, or install "
                         f"the mpe2 release that has {name!r}")
    raise ValueError(f"unknown env id {env_id!r}: use one of {', '.join(FAMILIES)}; "
                     f"mpe2 modules: {', '.join(modules)}")


def _env_module(spec: ScenarioSpec) -> Any:
    return importlib.import_module(f"mpe2.{spec.module}")


def valid_kwargs(env_id: str) -> list[str]:
    """The keyword arguments ``env_id`` accepts (mpe2's, less those the id fixes, plus ours)."""
    spec = parse_env_id(env_id)
    params = inspect.signature(_env_module(spec).raw_env.__init__).parameters
    own = [k for k in params if k != "self" and (k not in spec.fixed or k == "num_obstacles")]
    return sorted(set(own) | set(_wrapper_kwargs(spec)))


def _wrapper_kwargs(spec: ScenarioSpec) -> list[str]:
    """The keys of ``WRAPPER_KWARGS`` that ``spec`` takes: ``reward``, ``agent_id`` and ``planar_actions`` on every
    id, its split's shaping terms, ``prey`` on tag."""
    tag = ["prey"] if spec.split is split_tag else []
    return ["reward", "agent_id", "planar_actions", *SHAPING.get(spec.split, ()), *tag]


def unknown_kwargs_error(env_id: str, unknown: list[str]) -> ValueError:
    """The error for env kwargs ``env_id`` does not take: each with the nearest valid name, where one is
    close, then every valid name, then what each of ours does."""
    spec, allowed = parse_env_id(env_id), valid_kwargs(env_id)
    near = {k: difflib.get_close_matches(k, allowed, n=1, cutoff=0.7) for k in unknown}
    hints = ", ".join(f"{m[0]!r} for {k!r}" for k, m in near.items() if m)
    hints = f" (did you mean {hints}?)" if hints else ""
    ours = "; ".join(f"{k}: {WRAPPER_KWARGS[k]}" for k in _wrapper_kwargs(spec))
    return ValueError(f"unknown kwarg(s) {unknown} for env {env_id!r}{hints}; valid: {', '.join(allowed)} "
                      f"(this package's own, the rest are mpe2's: {ours})")


def with_agent_ids(env: ParallelEnv) -> ParallelEnv:
    """``env`` with a one-hot of each agent's index in ``possible_agents`` appended to its observation
    (supersuit's ``agent_indicator_v0`` needs one observation shape; this one takes each agent's own)."""
    n = len(env.possible_agents)
    index = {a: i for i, a in enumerate(env.possible_agents)}
    eye = np.eye(n, dtype=np.float32)

    def space(obs_space: Any, agent: str) -> Any:
        return type(obs_space)(np.append(obs_space.low, np.zeros(n)).astype(obs_space.dtype),
                               np.append(obs_space.high, np.ones(n)).astype(obs_space.dtype))

    def observe(obs: np.ndarray, obs_space: Any, agent: str) -> np.ndarray:  # (per agent and step: one copy)
        return np.concatenate([obs, eye[index[agent]]]).astype(obs.dtype, copy=False)

    return ss.observation_lambda_v0(env, observe, space)


class PlanarActions(BaseParallelWrapper):
    """Each learning agent acts with the 2-D force ``(fx, fy)`` in ``[-1, 1]^2`` in place of mpe2's
    ``[no_action, left, right, down, up]`` in ``[0, 1]^5`` (``planar_action`` maps one to the other; mpe2
    moves by right - left and up - down, so the two are the same forces). In the 5-D form a zero force is
    any point of the diagonal ``left = right`` and a full force needs two components at opposite ends of
    the box; here it is the centre and one end."""

    SPACE = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def __init__(self, env: ParallelEnv) -> None:
        super().__init__(env)
        for agent in env.possible_agents:
            space = env.action_space(agent)
            if not (isinstance(space, spaces.Box) and space.shape == (5,)):
                raise ValueError(f"planar_actions needs mpe2's continuous 5-D actions, but {agent!r} has {space}; "
                                 "drop planar_actions or keep continuous_actions=True")

    def action_space(self, agent: str) -> spaces.Box:
        return self.SPACE

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        return self.env.step({a: planar_action(np.clip(np.asarray(u, dtype=np.float32).reshape(2), -1.0, 1.0))
                              for a, u in actions.items()})


def make_parallel_env(env_id: str, **env_kwargs: Any) -> ParallelEnv:
    """One wrapped ParallelEnv for ``env_id``: scripted prey removed, observations padded to one size
    where classes differ (supersuit), reward split attached. ``parallel_api_test`` passes on it."""
    spec = parse_env_id(env_id)
    unknown = sorted(set(env_kwargs) - set(valid_kwargs(env_id)))
    if unknown:
        raise unknown_kwargs_error(env_id, unknown)
    kwargs = {"continuous_actions": True, "max_cycles": 25, **spec.fixed, **env_kwargs}
    prey, reward = kwargs.pop("prey", "random"), kwargs.pop("reward", "score")
    agent_id, planar = kwargs.pop("agent_id", False), kwargs.pop("planar_actions", False)
    for key, flag in (("agent_id", agent_id), ("planar_actions", planar)):
        if not isinstance(flag, bool):
            raise ValueError(f"{key} must be true or false, got {flag!r}")
    split, shaping = spec.split, {k: kwargs.pop(k) for k in SHAPING.get(spec.split, ()) if k in kwargs}
    for key, value in shaping.items():
        if not isinstance(value, int | float) or isinstance(value, bool) or value < 0:
            raise ValueError(f"{key} must be a number >= 0, got {value!r}")
    spread = float(shaping.pop("spread_shaping", 0.0))  # paid by RewardSplit, not the split
    potential = functools.partial(spread_potential, weight=spread) if spread else None
    if any(shaping_is_set(k, v) for k, v in shaping.items()):
        split = functools.partial(spec.split, **{k: float(v) for k, v in shaping.items()})
    try:
        env = _env_module(spec).parallel_env(**kwargs)  # (no probe reset: it would seed every unseeded copy alike)
    except (TypeError, ValueError, AssertionError, IndexError) as err:
        given = ", ".join(f"{k}={v!r}" for k, v in env_kwargs.items()) or "none"
        why = f"{type(err).__name__}: {err or 'a failed check'}"
        raise ValueError(f"mpe2's {spec.module} refused the env kwargs of {env_id!r} ({given}): {why}; check each "
                         "value's type and range") from None
    if spec.split is split_tag and prey != "learn":
        if prey not in PREY_POLICIES:
            raise ValueError(f"unknown prey {prey!r}; use one of {sorted(PREY_POLICIES)} or 'learn'")
        preys = [a for a in env.possible_agents if not a.startswith("adversary")]
        env = ScriptedAgents(env, {a: PREY_POLICIES[prey](env.action_space(a)) for a in preys})
    if agent_id:  # before the padding: the one-hot is part of each class's own observation
        env = with_agent_ids(env)
    if planar:
        env = PlanarActions(env)
    dims = {a: int(np.prod(env.observation_space(a).shape)) for a in env.possible_agents}
    if len(set(dims.values())) > 1:  # classes see different amounts: supersuit pads with zeros at the end
        env = ss.pad_observations_v0(env)
    if len({env.action_space(a).shape for a in env.possible_agents}) > 1:
        env = ss.pad_action_space_v0(env)
    return RewardSplit(env, split, dims, reward=reward, potential=potential)


def make_vec_env(env_id: str, n_envs: int = 1, seed: int | None = None, n_procs: int = 0,
                 **env_kwargs: Any) -> MultiAgentVecEnv:
    """``n_envs`` copies of ``env_id`` as one SB3 VecEnv of ``n_envs * N`` slots.

    :param seed: copy ``e`` is reset with ``seed + e`` at the first ``reset()``.
    :param n_procs: run the copies in that many subprocesses (0: in this process).
    :param env_kwargs: mpe2 kwargs (e.g. ``num_agent_neighbors``, ``local_ratio``) and ``prey`` for tag.
    """
    venv = MultiAgentVecEnv(functools.partial(make_parallel_env, env_id, **env_kwargs), n_envs, n_procs=n_procs)
    venv.env_id, venv.env_kwargs = env_id, dict(env_kwargs)  # read by the algorithms' reward check
    if seed is not None:
        venv.seed(seed)
    return venv
