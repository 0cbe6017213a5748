"""Tests of ``sb3_magac.wrappers``: the mpe2 scenarios, ``ScriptedAgents`` and ``MultiAgentVecEnv``."""

from __future__ import annotations

import importlib

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo.test import parallel_api_test
from pettingzoo.utils.env import ParallelEnv
from stable_baselines3 import SAC
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env.base_vec_env import tile_images

from sb3_magac.wrappers import (
    MultiAgentVecEnv,
    RandomPolicy,
    RewardSplit,
    ScriptedAgents,
    make_parallel_env,
    make_vec_env,
    mpe2_module,
    parse_env_id,
)
from sb3_magac.wrappers.scenarios import coverage_difference, split_cover, split_tag, spread_potential
from sb3_magac.wrappers.scripted import planar_action

EPISODE = 25  # the default max_cycles
simple_spread = importlib.import_module(f"mpe2.{mpe2_module('simple_spread')}")  # v3 in mpe2 1.1, v4 in 1.2
simple_tag = importlib.import_module(f"mpe2.{mpe2_module('simple_tag')}")


def random_actions(n_steps: int, n_slots: int, seed: int = 0) -> np.ndarray:
    """A fixed sequence of uniform actions in Box(0, 1, (5,)), one row per step."""
    return np.random.default_rng(seed).uniform(0.0, 1.0, (n_steps, n_slots, 5)).astype(np.float32)


def rollout(venv: MultiAgentVecEnv, actions: np.ndarray, reset_seed: int | None = None,
            first_obs: np.ndarray | None = None) -> np.ndarray:
    """Observations (the reset one, then one per step) for a fixed action sequence; ``first_obs``:
    go on from there instead of resetting."""
    obs = [venv.reset(seed=reset_seed) if first_obs is None else first_obs]
    for act in actions:
        o, _, _, _ = venv.step(act)
        obs.append(o)
    return np.stack(obs)


# ----- a tiny custom ParallelEnv with real terminations and a departing agent ---------------------------


class CountdownEnv(ParallelEnv):
    """Three agents; observation of ``a_i`` = ``[i + 1, t, action[0] it just took, episode]``.

    All agents terminate (or truncate, with ``truncate=True``) at step ``end_step``; ``leave=(agent, t)``
    makes that agent terminate at step ``t`` and leave ``agents`` while the others go on. Agent ``a_i``
    earns ``i + 1`` per step it is alive. ``step`` asserts it is only given actions of live agents.
    """

    metadata = {"name": "countdown_v0", "render_modes": []}

    def __init__(self, end_step: int = 3, leave: tuple[str, int] | None = None,
                 truncate: bool = False) -> None:
        self.possible_agents = ["a_0", "a_1", "a_2"]
        self.agents: list[str] = []
        self.end_step, self.leave, self.truncate = end_step, leave, truncate
        self.render_mode = None
        self.t, self.episode = 0, 0
        self._obs_space = spaces.Box(-np.inf, np.inf, (4,), np.float32)
        self._act_space = spaces.Box(0.0, 1.0, (5,), np.float32)

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._act_space

    def _obs(self, agent: str, action: np.ndarray | None = None) -> np.ndarray:
        a0 = 0.0 if action is None else float(action[0])
        return np.array([int(agent[-1]) + 1, self.t, a0, self.episode], dtype=np.float32)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self.agents = list(self.possible_agents)
        self.t = 0
        self.episode += 1
        return {a: self._obs(a) for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions: dict) -> tuple[dict, dict, dict, dict, dict]:
        assert set(actions) == set(self.agents), f"actions for {sorted(actions)}, live: {self.agents}"
        self.t += 1
        end = self.t >= self.end_step
        obs = {a: self._obs(a, actions[a]) for a in self.agents}
        rew = {a: float(int(a[-1]) + 1) for a in self.agents}
        terms = {a: (end and not self.truncate) or self.leave == (a, self.t) for a in self.agents}
        truncs = {a: end and self.truncate for a in self.agents}
        infos = {a: {} for a in self.agents}
        self.agents = [a for a in self.agents if not (terms[a] or truncs[a])]
        return obs, rew, terms, truncs, infos


def slot_actions(n_slots: int, step: int) -> np.ndarray:
    """Distinct per-slot actions, so a shifted slot shows up in the observations."""
    act = np.zeros((n_slots, 5), dtype=np.float32)
    act[:, 0] = (np.arange(n_slots) + 1 + 10 * step) / 1000.0
    return act


# ----- 1. the PettingZoo parallel API -----------------------------------------------------------------


@pytest.mark.parametrize(("env_id", "kwargs"), [
    ("cover-3", {}),
    ("formation-3", {}),
    ("tag-3v1", {}),
    ("tag-3v1", {"prey": "learn"}),
    ("tag-3v1", {"prey": "flee"}),
    ("simple_line", {}),
    (mpe2_module("simple_line"), {}),
])
def test_parallel_api(env_id: str, kwargs: dict) -> None:
    env = make_parallel_env(env_id, **kwargs)
    parallel_api_test(env, num_cycles=100)
    env.close()


def test_parallel_api_scripted_agents() -> None:
    raw = simple_tag.parallel_env(num_good=1, num_adversaries=3, num_obstacles=2, continuous_actions=True)
    env = ScriptedAgents(raw, {"agent_0": RandomPolicy(raw.action_space("agent_0"))})
    assert env.possible_agents == ["adversary_0", "adversary_1", "adversary_2"]
    parallel_api_test(env, num_cycles=100)
    obs, _ = env.reset(seed=0)
    assert set(obs) == set(env.agents) == set(env.possible_agents)
    with pytest.raises(ValueError, match="not in"):
        ScriptedAgents(raw, {"nobody": RandomPolicy(raw.action_space("agent_0"))})


def test_custom_env_passes_parallel_api() -> None:
    """The test env itself is a valid ParallelEnv (so the checks below test the VecEnv, not the env)."""
    parallel_api_test(CountdownEnv(end_step=5, leave=("a_1", 2)), num_cycles=10)


# ----- 2. shapes, dtypes, episode ends ----------------------------------------------------------------


def test_reset_step_shapes_dtypes_and_time_limit() -> None:
    n_envs, n = 2, 3
    venv = make_vec_env("cover-3", n_envs=n_envs, seed=0)
    assert venv.num_envs == n_envs * n and venv.num_agents == n and venv.n_envs == n_envs
    obs = venv.reset()
    assert obs.dtype == np.float32 and obs.shape == (n_envs * n, 18)
    assert venv.observation_space.shape == (18,)
    assert venv.action_space == spaces.Box(0.0, 1.0, (5,), np.float32)
    actions = random_actions(EPISODE, venv.num_envs, seed=1)
    for t, act in enumerate(actions, start=1):
        obs, rew, done, infos = venv.step(act)
        assert obs.dtype == np.float32 and obs.shape == (n_envs * n, 18)
        assert rew.dtype == np.float32 and rew.shape == (n_envs * n,)
        assert done.dtype == np.bool_ and done.shape == (n_envs * n,)
        assert len(infos) == n_envs * n
        assert [info["agent"] for info in infos] == venv.agent_names * n_envs
        for info in infos:
            assert {"team_reward", "individual_reward", "score", "env_reward"} <= set(info)
        if t < EPISODE:
            assert not done.any()
            assert not any("terminal_observation" in i or "episode" in i for i in infos)
    # step 25: the time limit ends every copy
    assert done.all()
    for slot, info in enumerate(infos):
        assert info["TimeLimit.truncated"] is True
        term = info["terminal_observation"]
        assert term.shape == (18,) and term.dtype == np.float32
        assert not np.allclose(term, obs[slot])  # obs is already the next episode's reset obs
        assert info["episode"]["l"] == EPISODE
    # the reset observation starts at rest: mpe2 obs begin with the agent's velocity
    assert np.all(obs[:, :2] == 0.0)
    assert not np.all(np.stack([i["terminal_observation"] for i in infos])[:, :2] == 0.0)
    venv.close()


@pytest.mark.parametrize("truncate", [False, True])
def test_real_termination_is_not_truncation(truncate: bool) -> None:
    venv = MultiAgentVecEnv(lambda: CountdownEnv(end_step=3, truncate=truncate), n_envs=2)
    assert venv.num_envs == 6 and venv.agent_names == ["a_0", "a_1", "a_2"]
    obs = venv.reset()
    assert np.array_equal(obs[:, 0], [1, 2, 3, 1, 2, 3]) and np.all(obs[:, 1] == 0)
    for t in (1, 2, 3):
        obs, rew, done, infos = venv.step(slot_actions(6, t))
        if t < 3:
            assert not done.any()
    assert done.all()
    for slot, info in enumerate(infos):
        assert info["TimeLimit.truncated"] is truncate
        expected = [slot % 3 + 1, 3, slot_actions(6, 3)[slot, 0], 1]
        np.testing.assert_array_equal(info["terminal_observation"], np.float32(expected))
        assert info["episode"] == {"r": pytest.approx(3 * (1 + 2 + 3)), "l": 3}
    # the returned obs is the next episode's first one
    np.testing.assert_array_equal(obs[:, 1], 0)
    np.testing.assert_array_equal(obs[:, 3], 2)
    venv.close()


def test_agent_leaving_mid_episode_keeps_its_slot() -> None:
    """``a_1`` terminates at step 2 and leaves; the others run to step 5."""
    venv = MultiAgentVecEnv(lambda: CountdownEnv(end_step=5, leave=("a_1", 2)), n_envs=2)
    venv.reset()
    gone = [1, 4]  # a_1 of both copies
    stay = [0, 2, 3, 5]
    for t in range(1, 7):
        act = slot_actions(6, t)
        obs, rew, done, infos = venv.step(act)
        if t == 1:
            assert not done.any()
        # the live agents' slots hold their own observation of this step, with their own action
        if t < 5:
            for s in stay:
                np.testing.assert_array_equal(obs[s], np.float32([s % 3 + 1, t, act[s, 0], 1]))
                assert not done[s]
                assert "terminal_observation" not in infos[s]
                assert rew[s] == s % 3 + 1
        if t == 2:  # a_1 terminates: done, its final obs in place and as terminal observation
            for s in gone:
                assert done[s]
                expected = np.float32([2, 2, act[s, 0], 1])
                np.testing.assert_array_equal(obs[s], expected)
                np.testing.assert_array_equal(infos[s]["terminal_observation"], expected)
                assert infos[s]["TimeLimit.truncated"] is False
                assert "episode" not in infos[s]
                assert rew[s] == 2
        if t in (3, 4):  # a_1 is gone: zero obs, done, no reward, marked inactive
            for s in gone:
                assert done[s]
                np.testing.assert_array_equal(obs[s], np.zeros(4, np.float32))
                assert rew[s] == 0.0
                assert infos[s]["active"] is False
                assert infos[s]["agent"] == "a_1"
        if t == 5:  # the copies end: every slot done, the episode reported on each
            assert done.all()
            for s in stay:
                np.testing.assert_array_equal(infos[s]["terminal_observation"],
                                              np.float32([s % 3 + 1, 5, act[s, 0], 1]))
            for s in gone:
                np.testing.assert_array_equal(infos[s]["terminal_observation"], np.zeros(4, np.float32))
            for info in infos:
                assert info["TimeLimit.truncated"] is False
                assert info["episode"] == {"r": pytest.approx(5 * 1 + 2 * 2 + 5 * 3), "l": 5}
            # auto-reset: everyone is back, in their own slot
            np.testing.assert_array_equal(obs[:, 0], [1, 2, 3, 1, 2, 3])
            np.testing.assert_array_equal(obs[:, 1], 0)
            np.testing.assert_array_equal(obs[:, 3], 2)
        if t == 6:  # the new episode: a_1 is live again in its slot
            assert not done.any()
            for s in range(6):
                np.testing.assert_array_equal(obs[s], np.float32([s % 3 + 1, 1, act[s, 0], 2]))
    venv.close()


# ----- 3. the reward split on cover ----------------------------------------------------------------------


@pytest.mark.parametrize("local_ratio", [0.0, 0.5, 1.0])
def test_cover_reward_split_matches_mpe2(local_ratio: float) -> None:
    n_envs, n, seed, n_episodes = 6, 3, 11, 4  # 24 episodes: 34 slot-steps with a collision
    venv = make_vec_env("cover-3", n_envs=n_envs, seed=seed, local_ratio=local_ratio)
    raws = [simple_spread.parallel_env(N=3, local_ratio=local_ratio, continuous_actions=True,
                                          max_cycles=EPISODE) for _ in range(n_envs)]
    raw_obs = [r.reset(seed=seed + e)[0] for e, r in enumerate(raws)]
    names = raws[0].possible_agents
    obs = venv.reset()
    np.testing.assert_allclose(obs, np.concatenate([[o[a] for a in names] for o in raw_obs]), atol=1e-6)
    actions = random_actions(n_episodes * EPISODE, venv.num_envs, seed=2)
    score_sum = np.zeros(n_envs)
    n_collision_steps, n_episode_ends = 0, 0
    for act in actions:
        obs, rew, done, infos = venv.step(act)
        raw_steps = [r.step({a: act[e * n + i] for i, a in enumerate(names)}) for e, r in enumerate(raws)]
        for slot, info in enumerate(infos):
            e, i = divmod(slot, n)
            team, ind = info["team_reward"], info["individual_reward"]
            mixed = (1 - local_ratio) * team + local_ratio * ind
            assert mixed == pytest.approx(info["env_reward"], abs=1e-6)
            assert info["env_reward"] == pytest.approx(raw_steps[e][1][names[i]], abs=1e-6)
            assert info["score"] == pytest.approx(team + ind, abs=1e-9)
            assert rew[slot] == pytest.approx(team + ind, abs=1e-5)
            n_collision_steps += ind != 0.0
            score_sum[e] += info["score"]
        # the team reward is shared by the agents of a copy
        team = np.array([i["team_reward"] for i in infos]).reshape(n_envs, n)
        assert np.all(team == team[:, :1]) and np.all(team < 0)
        # same seed, same actions: our observations are mpe2's own
        raw_next = [{a: o[a] for a in names} for o, *_ in raw_steps]
        for e in np.flatnonzero(done.reshape(n_envs, n).all(axis=1)):
            for i in range(n):
                info = infos[e * n + i]
                assert info["episode"]["r"] == pytest.approx(score_sum[e], rel=1e-9)
                np.testing.assert_allclose(info["terminal_observation"], raw_next[e][names[i]], atol=1e-6)
            score_sum[e] = 0.0
            n_episode_ends += 1
            assert not raws[e].agents
            raw_next[e] = raws[e].reset()[0]  # unseeded, like the VecEnv's auto-reset
        np.testing.assert_allclose(obs, np.concatenate([[o[a] for a in names] for o in raw_next]), atol=1e-6)
    assert n_episode_ends == n_envs * n_episodes
    assert n_collision_steps > 0, "no collisions: the individual reward was never tested"
    venv.close()


# ----- 4. seeding ------------------------------------------------------------------------------------


def test_seed_reproducibility_cover() -> None:
    steps = 2 * EPISODE  # two episodes, so the auto-reset is covered
    actions = random_actions(steps, 6, seed=3)
    a = rollout(make_vec_env("cover-3", n_envs=2, seed=7), actions)
    b = rollout(make_vec_env("cover-3", n_envs=2, seed=7), actions)
    np.testing.assert_array_equal(a, b)
    # venv.reset(seed=...) on an unseeded VecEnv is the same as make_vec_env(seed=...)
    venv = make_vec_env("cover-3", n_envs=2)
    c = rollout(venv, actions, reset_seed=7)
    np.testing.assert_array_equal(a, c)
    # a used VecEnv reseeded starts over
    np.testing.assert_array_equal(a, rollout(venv, actions, reset_seed=7))
    # another seed, other episodes (first and second)
    d = rollout(make_vec_env("cover-3", n_envs=2, seed=8), actions)
    assert not np.allclose(a[0], d[0]) and not np.allclose(a[EPISODE], d[EPISODE])
    e = rollout(venv, actions, reset_seed=8)
    np.testing.assert_array_equal(d, e)
    # the copies differ from each other, and the auto-reset does not replay the first episode
    assert not np.allclose(a[0, :3], a[0, 3:])
    assert not np.allclose(a[0], a[EPISODE])
    # an unseeded reset continues the random stream instead of repeating the seeded episode
    assert not np.allclose(venv.reset(), a[0])
    venv.close()


def test_seed_reproducibility_tag_random_prey() -> None:
    steps = 2 * EPISODE
    actions = random_actions(steps, 6, seed=4)
    a = rollout(make_vec_env("tag-3v1", n_envs=2, seed=5), actions)
    b = rollout(make_vec_env("tag-3v1", n_envs=2, seed=5), actions)
    np.testing.assert_array_equal(a, b)
    venv = make_vec_env("tag-3v1", n_envs=2)
    np.testing.assert_array_equal(a, rollout(venv, actions, reset_seed=5))
    assert not np.allclose(a, rollout(venv, actions, reset_seed=6))
    # the prey's random actions do matter: same world seed, copy 0's prey reseeded -> same start,
    # other moves in copy 0 (slots 0-2), copy 1 (slots 3-5) unchanged
    first = venv.reset(seed=5)
    np.testing.assert_array_equal(first, a[0])
    for policies in venv.get_attr("policies", indices=[0]):
        for policy in policies.values():
            assert isinstance(policy, RandomPolicy)
            policy.rng = np.random.default_rng(12345)
    c = rollout(venv, actions, first_obs=first)
    assert not np.allclose(a[1, :3], c[1, :3])
    np.testing.assert_array_equal(a[:, 3:], c[:, 3:])
    venv.close()


# ----- 4b. the mpe2 version ----------------------------------------------------------------------------
# Every score in docs/results.md was measured on mpe2 1.1.1 (simple_spread_v3 / simple_formation_v1 /
# simple_tag_v3). mpe2 1.2 renamed them (_v4 / _v2 / _v4) for a change (success on the last cycle is a
# termination) that needs terminate_on_success=True, which no scenario here sets. These figures were
# taken on mpe2 1.1.1 (and are the same on 1.2.0): if an mpe2 release changes the dynamics, the
# observations or the rewards of an env id, this fails, and the results must be re-measured (or mpe2
# pinned) before they are compared with docs/results.md.
MPE2_1_1_1_FINGERPRINTS = {  # obs sum, obs sum of squares, VecEnv reward sum, score sum, team sum, dones
    ("cover-3", ()): [-482.7973913979513, 3510.4030322464046, -764.8432006835938, -764.8432354325578,
                      -758.8432354325577, 12],
    ("formation-3", ()): [-34.53157260455191, 803.2965266322143, -297.51092529296875, -297.5109076768226,
                          -297.5109076768226, 12],
    ("tag-3v1", ()): [-433.7222467945976, 2882.6927286134996, 90.0, 90.0, 90.0, 12],
    ("tag-6v2", ()): [578.5657153782358, 9631.48066918233, 960.0, 960.0, 960.0, 24],
    ("cover-5", (("num_agent_neighbors", 2), ("num_landmark_neighbors", 2))): [
        -185.33311606441566, 2717.782663240022, -1436.2266845703125, -1436.2266579801294, -1420.2266579801294, 20],
}


@pytest.mark.parametrize(("env_id", "kwargs"), list(MPE2_1_1_1_FINGERPRINTS))
def test_trajectories_match_mpe2_1_1_1(env_id: str, kwargs: tuple) -> None:
    venv = make_vec_env(env_id, n_envs=2, seed=7, **dict(kwargs))
    rng = np.random.default_rng(3)
    obs, rewards, scores, teams, dones = [venv.reset()], [], [], [], 0
    for _ in range(2 * EPISODE + 10):  # two episode ends, then into a third episode
        o, r, d, infos = venv.step(rng.uniform(0, 1, (venv.num_envs, *venv.action_space.shape)).astype(np.float32))
        obs.append(o)
        rewards.append(r)
        dones += int(d.sum())
        scores.append([i["score"] for i in infos])
        teams.append([i["team_reward"] for i in infos])
    venv.close()
    o = np.stack(obs).astype(np.float64)
    got = [o.sum(), (o ** 2).sum(), np.sum(rewards), np.sum(scores), np.sum(teams), dones]
    np.testing.assert_allclose(got, MPE2_1_1_1_FINGERPRINTS[(env_id, kwargs)], rtol=1e-6, err_msg=(
        f"{env_id} {dict(kwargs)} no longer behaves as on mpe2 1.1.1, on which docs/results.md was measured"))


# ----- 5. Stable-Baselines3 SAC ------------------------------------------------------------------------


def make_sac(seed: int = 0) -> SAC:
    return SAC("MlpPolicy", make_vec_env("cover-3", n_envs=1), seed=seed, learning_starts=100, batch_size=64,
               buffer_size=10_000, device="cpu", policy_kwargs=dict(net_arch=[32, 32]))


def test_sac_learns() -> None:
    model = make_sac()
    assert model.n_envs == 3  # one slot per agent
    model.learn(500)
    assert model.num_timesteps >= 500
    buf = model.replay_buffer
    assert buf.observations.shape[1:] == (3, 18)
    assert buf.pos == model.num_timesteps // 3
    assert np.any(buf.dones[:buf.pos])  # episodes ended (and were auto-reset) during learning
    assert model._n_updates > 0
    model.env.close()


def test_sac_reproducible() -> None:
    bufs = []
    for _ in range(2):
        model = make_sac(seed=0)
        model.learn(300)
        bufs.append(model.replay_buffer)
        model.env.close()
    pos = bufs[0].pos
    assert pos == bufs[1].pos and pos > 100 // 3  # past learning_starts: policy actions are compared too
    np.testing.assert_array_equal(bufs[0].observations[:pos], bufs[1].observations[:pos])
    np.testing.assert_array_equal(bufs[0].actions[:pos], bufs[1].actions[:pos])
    np.testing.assert_array_equal(bufs[0].rewards[:pos], bufs[1].rewards[:pos])
    assert np.any(bufs[0].observations[1:pos] != bufs[0].observations[: pos - 1])


# ----- 6. evaluate_policy with a random policy ---------------------------------------------------------


class UniformRandomAgent:
    """``predict`` with SB3's signature, returning seeded uniform actions for every slot."""

    def __init__(self, env: MultiAgentVecEnv, seed: int = 0) -> None:
        self.env = env
        env.action_space.seed(seed)

    def predict(self, obs: np.ndarray, state: object = None, episode_start: object = None,
                deterministic: bool = False) -> tuple[np.ndarray, None]:
        return np.stack([self.env.action_space.sample() for _ in range(len(obs))]), None


TAG_REASON = ("the uniform-random score on tag-3v1 measures 10.5 (400 env episodes, seed 0), 10.6 +- 0.7 "
              "(1600 episodes), raw mpe2 with all agents uniform 9.8 +- 0.6 (2000 episodes): "
              "the reference 13.5 is outside 15%")


@pytest.mark.parametrize(("env_id", "reference", "env_episodes"), [
    ("cover-3", -148.2, 200),
    ("formation-3", -53.9, 200),
    pytest.param("tag-3v1", 13.5, 400, marks=pytest.mark.xfail(strict=True, reason=TAG_REASON)),
])
def test_evaluate_policy_random_scores(env_id: str, reference: float, env_episodes: int) -> None:
    n_envs = 4
    venv = make_vec_env(env_id, n_envs=n_envs, seed=0)
    assert venv.env_is_wrapped(Monitor) == [True] * venv.num_envs
    # evaluate_policy counts slot-episodes: each env episode ends on all N slots of its copy
    n_eval = env_episodes * venv.num_agents
    returns, lengths = evaluate_policy(UniformRandomAgent(venv), venv, n_eval_episodes=n_eval,
                                       return_episode_rewards=True)
    assert len(returns) == n_eval and set(lengths) == {EPISODE}
    mean = float(np.mean(returns))
    venv.close()
    assert abs(mean - reference) <= 0.15 * abs(reference), f"{env_id}: random mean {mean:.2f} vs {reference}"


def test_tag_random_score_within_reference_uncertainty() -> None:
    """REFERENCE.md's 13.5 +- 30.1 is a 100-episode estimate: its own 95% CI is 13.5 +- 5.9. The measured
    random mean must fall inside it (the 15% band above is narrower than the reference's noise)."""
    venv = make_vec_env("tag-3v1", n_envs=4, seed=0)
    returns, _ = evaluate_policy(UniformRandomAgent(venv), venv, n_eval_episodes=400 * 3, return_episode_rewards=True)
    venv.close()
    assert abs(float(np.mean(returns)) - 13.5) <= 1.96 * 30.1 / np.sqrt(100)


# ----- 7. the agent layout of tag ----------------------------------------------------------------------


def test_tag_layout_scripted_prey() -> None:
    venv = make_vec_env("tag-3v1", n_envs=2, seed=0)
    assert venv.num_agents == 3 and venv.num_envs == 6
    assert venv.agent_names == ["adversary_0", "adversary_1", "adversary_2"]
    assert venv.agent_classes == [0, 0, 0] and venv.class_obs_dims == [16]
    assert venv.observation_space.shape == (16,)
    assert venv.reset().shape == (6, 16)
    venv.close()


def test_tag_layout_learning_prey_is_padded() -> None:
    venv = make_vec_env("tag-3v1", n_envs=2, seed=0, prey="learn")
    assert venv.num_agents == 4 and venv.num_envs == 8
    assert venv.agent_names == ["adversary_0", "adversary_1", "adversary_2", "agent_0"]
    assert venv.agent_classes == [0, 0, 0, 1] and venv.class_obs_dims == [16, 14]
    assert venv.observation_space.shape == (16,)
    prey = [3, 7]
    obs = venv.reset()
    frames = [obs]
    for act in random_actions(EPISODE, 8, seed=5):
        obs, _, done, infos = venv.step(act)
        frames.append(obs)
    assert done.all()
    frames.append(np.stack([i["terminal_observation"] for i in infos]))
    frames = np.stack(frames)
    assert frames.shape[1:] == (8, 16)
    np.testing.assert_array_equal(frames[:, prey, 14:], 0.0)
    assert np.all(np.abs(frames[1:, prey, :14]).sum(-1) > 0)
    # the predators' last two entries are real (the prey's velocity): not padding
    assert np.any(frames[1:, [0, 1, 2, 4, 5, 6], 14:] != 0.0)
    venv.close()


@pytest.mark.parametrize("reward", ["individual", "team", "score+individual"])
def test_learning_reward_option_changes_the_reward_not_the_score(reward: str) -> None:
    """``reward=`` picks what the VecEnv returns; the trajectories and the episode scores stay the default's."""
    default, other = make_vec_env("tag-3v1", n_envs=2, seed=4), make_vec_env("tag-3v1", n_envs=2, seed=4, reward=reward)
    np.testing.assert_array_equal(default.reset(), other.reset())
    n_contacts, n_ends = 0, 0
    for act in random_actions(3 * EPISODE, 6, seed=6):
        obs_d, rew_d, done_d, infos_d = default.step(act)
        obs_o, rew_o, done_o, infos_o = other.step(act)
        np.testing.assert_array_equal(obs_d, obs_o)
        np.testing.assert_array_equal(done_d, done_o)
        want = np.array([i["score"] + i["individual_reward"] if reward == "score+individual" else i[f"{reward}_reward"]
                         for i in infos_o], dtype=np.float32)
        np.testing.assert_array_equal(rew_o, want)
        np.testing.assert_array_equal(rew_d, [i["score"] for i in infos_d])
        n_contacts += int(np.sum(want != rew_d)) if reward == "score+individual" else int(np.sum(want != 0))
        for d, o in zip(infos_d, infos_o):
            if "episode" in d:
                n_ends += 1
                assert o["episode"]["r"] == d["episode"]["r"]
    assert n_ends == 3 * 6 and n_contacts > 0  # the comparison saw episode ends and nonzero rewards
    listed = r"\('score', 'individual', 'team', 'score\+individual'\)"
    with pytest.raises(ValueError, match=rf"unknown reward 'bonus'; use one of {listed}"):
        make_vec_env("cover-3", reward="bonus")
    default.close()
    other.close()


def test_tag_overlap_penalty_shapes_the_individual_reward_only() -> None:
    """``overlap_penalty=c``: each predator's individual reward loses ``c`` per other predator within
    contact range (centres closer than two predator radii); observations, team rewards, scores and
    episode returns are the default's."""
    c, n_envs, n = 2.5, 2, 6
    default = make_vec_env("tag-6v2", n_envs=n_envs, seed=5, reward="individual")
    shaped = make_vec_env("tag-6v2", n_envs=n_envs, seed=5, reward="individual", overlap_penalty=c)
    np.testing.assert_array_equal(default.reset(), shaped.reset())
    n_overlaps = 0
    for act in random_actions(2 * EPISODE, n_envs * n, seed=9):
        obs_d, rew_d, done_d, infos_d = default.step(act)
        obs_s, rew_s, _, infos_s = shaped.step(act)
        np.testing.assert_array_equal(obs_d, obs_s)
        for key in ("team_reward", "score", "env_reward"):
            assert [i[key] for i in infos_d] == [i[key] for i in infos_s]
        assert [i["episode"]["r"] for i in infos_d if "episode" in i] == \
            [i["episode"]["r"] for i in infos_s if "episode" in i]
        for e in range(n_envs):
            if done_d[e * n]:  # the copy has reset: its world is the next episode's
                continue
            world = shaped.get_attr("world", [e * n])[0]  # (indices are slots, as in SB3)
            hunters = [a for a in world.agents if a.adversary]
            pos = np.array([h.state.p_pos for h in hunters])
            dist = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(len(hunters))
            count = (dist < 2 * hunters[0].size).sum(1)
            np.testing.assert_allclose(rew_d[e * n:(e + 1) * n] - rew_s[e * n:(e + 1) * n], c * count, atol=1e-5)
            n_overlaps += int(count.sum())
    assert n_overlaps > 0, "no predator overlapped: the penalty was never tested"
    for key in ("overlap_penalty", "pincer_bonus", "spread_shaping"):
        for bad in (-1.0, "high", True):
            with pytest.raises(ValueError, match=rf"{key} must be a number >= 0"):
                make_vec_env("tag-3v1", **{key: bad})
        with pytest.raises(ValueError, match=rf"unknown kwarg\(s\) \['{key}'\] for env 'cover-3'"):
            make_vec_env("cover-3", **{key: 1.0})
    default.close()
    shaped.close()


@pytest.mark.parametrize(("env_id", "kwargs"), [("tag-3v1", {}), ("tag-3v1", {"prey": "learn"}), ("cover-3", {})])
def test_agent_id_appends_each_agents_one_hot(env_id, kwargs) -> None:
    """``agent_id=True``: each agent's observation is the default's with a one-hot of its index among the
    learning agents appended before any padding (so ``class_obs_dims`` grows by N); rewards are unchanged."""
    n_envs = 2
    default = make_vec_env(env_id, n_envs=n_envs, seed=3, **kwargs)
    tagged = make_vec_env(env_id, n_envs=n_envs, seed=3, agent_id=True, **kwargs)
    n = default.num_agents
    assert tagged.class_obs_dims == [d + n for d in default.class_obs_dims]
    assert tagged.observation_space.shape == (default.observation_space.shape[0] + n,)
    obs_d, obs_t = default.reset(), tagged.reset()
    for act in [None, *random_actions(EPISODE + 2, n_envs * n, seed=4)]:  # across an episode's end
        if act is not None:
            (obs_d, rew_d, _, _), (obs_t, rew_t, _, _) = default.step(act), tagged.step(act)
            np.testing.assert_array_equal(rew_d, rew_t)
        for slot in range(n_envs * n):
            i, c = slot % n, tagged.agent_classes[slot % n]
            own_d, own_t = default.class_obs_dims[c], tagged.class_obs_dims[c]
            np.testing.assert_array_equal(obs_t[slot, : own_d], obs_d[slot, : own_d])
            np.testing.assert_array_equal(obs_t[slot, own_d:own_t], np.eye(n)[i])
            assert not obs_t[slot, own_t:].any()  # the padding after it
    with pytest.raises(ValueError, match="agent_id must be true or false, got 1"):
        make_vec_env(env_id, agent_id=1)
    default.close()
    tagged.close()


@pytest.mark.parametrize("env_id", ["tag-3v1", "cover-3"])
def test_planar_actions_are_the_same_forces_in_two_dimensions(env_id) -> None:
    """``planar_actions=True``: each learning agent's action is the force ``(fx, fy)`` in ``[-1, 1]^2``; the env
    then steps as the default one driven by ``planar_action(clip(u))`` (mpe2's ``[no_action, left, right,
    down, up]``): the same observations and rewards, over an episode's end."""
    n_envs = 2
    default = make_vec_env(env_id, n_envs=n_envs, seed=4)
    planar = make_vec_env(env_id, n_envs=n_envs, seed=4, planar_actions=True)
    assert planar.action_space == spaces.Box(-1.0, 1.0, (2,), np.float32)
    np.testing.assert_array_equal(default.reset(), planar.reset())
    rng = np.random.default_rng(2)
    for _ in range(EPISODE + 3):
        forces = rng.uniform(-1.3, 1.3, (n_envs * default.num_agents, 2)).astype(np.float32)  # clipped to the box
        obs_d, rew_d, done_d, _ = default.step(np.stack([planar_action(np.clip(f, -1, 1)) for f in forces]))
        obs_p, rew_p, done_p, _ = planar.step(forces)
        np.testing.assert_array_equal(obs_d, obs_p)
        np.testing.assert_array_equal(rew_d, rew_p)
        np.testing.assert_array_equal(done_d, done_p)
    with pytest.raises(ValueError, match="planar_actions needs mpe2's continuous 5-D actions.*continuous_actions=True"):
        make_vec_env(env_id, planar_actions=True, continuous_actions=False)
    with pytest.raises(ValueError, match="planar_actions must be true or false, got 'yes'"):
        make_vec_env(env_id, planar_actions="yes")
    default.close()
    planar.close()


def test_a_model_of_one_action_form_is_refused_on_the_other() -> None:
    """A model trained with ``planar_actions`` run on mpe2's 5-D actions, or the reverse, is refused before
    any step with the fix named (``evaluate`` / ``enjoy`` / transfer go through ``fit_to_env``), SB3's SAC
    and MAGAC alike; on its own action form it runs."""
    from sb3_magac import MAGAC
    from sb3_magac.experiment import fit_to_env

    default, planar = make_vec_env("cover-3"), make_vec_env("cover-3", planar_actions=True)
    for model, own, other in ((SAC("MlpPolicy", planar, buffer_size=100), planar, default),
                              (MAGAC("GraphPolicy", default, buffer_size=100), default, planar)):
        want = rf"actions of shape \({own.action_space.shape[0]},\), cover-3 takes \({other.action_space.shape[0]},\)"
        with pytest.raises(ValueError, match=want + r".*planar_actions: true"):
            fit_to_env(model, other)
        fit_to_env(model, own)
    default.close()
    planar.close()


@pytest.mark.parametrize(("offsets", "bonus"), [
    ([(0.1, 0.0), (-0.1, 0.02), (1.0, 1.0)], [1, 1, 0]),   # a pincer: both touching, opposite sides
    ([(0.1, 0.0), (0.02, 0.1), (1.0, 1.0)], [0, 0, 0]),    # both touching, at 90 degrees or less
    ([(0.1, 0.0), (-0.2, 0.0), (1.0, 1.0)], [0, 0, 0]),    # opposite, the second out of contact range
    ([(0.1, 0.0), (-0.1, 0.0), (-0.05, -0.1)], [2, 1, 1]),  # three touching: two pincers for the first
])
def test_tag_pincer_bonus_counts_predators_on_the_opposite_side(offsets, bonus) -> None:
    """``pincer_bonus=b``: a predator touching the prey gains ``b`` for each other predator that touches it
    from the opposite side (offsets from the prey at more than 90 degrees); team reward, score and mpe2's
    reward are the unshaped split's (predators placed by hand around the prey; contact range 0.125)."""
    b = 1.5
    env = make_parallel_env("tag-3v1", reward="individual", pincer_bonus=b)
    env.reset(seed=0)
    world = env.unwrapped.world
    prey, hunters = [a for a in world.agents if not a.adversary], [a for a in world.agents if a.adversary]
    prey[0].state.p_pos = np.array([0.3, -0.2])
    for h, off in zip(hunters, offsets, strict=True):
        h.state.p_pos = prey[0].state.p_pos + np.array(off)
    names = [h.name for h in hunters]
    rewards = {a: 10.0 * sum(np.linalg.norm(np.array(o)) < 0.125 for o in offsets) for a in names}
    plain, shaped = split_tag(env.env, names, rewards), env.split(env.env, names, rewards)
    np.testing.assert_allclose([shaped.individual[a] - plain.individual[a] for a in names], b * np.array(bonus))
    for field in ("team", "score", "reward"):
        assert getattr(shaped, field) == getattr(plain, field)


@pytest.mark.parametrize(("offsets", "phi"), [
    ([(0.25, 0.0), (-0.25, 0.0), (2.0, 2.0)], [0.5, 0.5, 0.0]),     # halfway in, opposite sides; one far off
    ([(0.25, 0.0), (0.25, 1e-9), (2.0, 2.0)], [0.25, 0.25, 0.0]),   # halfway in, on the same side
    ([(0.25, 0.0), (0.0, 0.25), (2.0, 2.0)], [0.375, 0.375, 0.0]),  # at 90 degrees: half a crowd
    ([(0.1, 0.0), (-0.25, 0.0), (0.0, -0.4)], [0.72, 0.45, 0.12]),  # each crowded by its 90-degree neighbours
])
def test_tag_spread_potential_is_closeness_less_the_crowd_on_the_same_side(offsets, phi) -> None:
    """``spread_potential``: ``Phi_i = w_i (1 - max_j w_j (1 + cos theta_ij) / 2)``, ``w = 1 - d / 0.5``
    clipped at 0 (predators placed by hand around the prey)."""
    env = make_parallel_env("tag-3v1")
    env.reset(seed=0)
    world = env.unwrapped.world
    prey, hunters = [a for a in world.agents if not a.adversary], [a for a in world.agents if a.adversary]
    prey[0].state.p_pos = np.array([0.3, -0.2])
    for h, off in zip(hunters, offsets, strict=True):
        h.state.p_pos = prey[0].state.p_pos + np.array(off)
    got = spread_potential(env, weight=2.0)
    np.testing.assert_allclose([got[h.name] for h in hunters], 2.0 * np.array(phi), atol=1e-6)


def test_tag_spread_shaping_pays_the_change_of_the_potential() -> None:
    """``spread_shaping=c``: each step, a predator's individual reward gains ``c (Phi(s') - Phi(s))`` over
    the unshaped env's (``Phi`` read before and after the step, from the reset on), and nothing else
    changes: team reward, score, mpe2's reward, observations (predators driven at the prey)."""
    c = 3.0
    default, shaped = make_parallel_env("tag-3v1", reward="individual"), \
        make_parallel_env("tag-3v1", reward="individual", spread_shaping=c)
    paid = []
    for seed in range(3):
        obs_d, _ = default.reset(seed=seed)
        obs_s, _ = shaped.reset(seed=seed)
        world = shaped.unwrapped.world
        prey = next(a for a in world.agents if not a.adversary)
        before = spread_potential(shaped, weight=c)
        for _ in range(EPISODE):
            act = {a.name: planar_action(3.0 * (prey.state.p_pos - a.state.p_pos)).clip(0, 1)
                   for a in world.agents if a.adversary}
            obs_d, rew_d, _, _, infos_d = default.step(act)
            obs_s, rew_s, _, _, infos_s = shaped.step(act)
            after = spread_potential(shaped, weight=c)
            for a in act:
                np.testing.assert_array_equal(obs_d[a], obs_s[a])
                np.testing.assert_allclose(rew_s[a] - rew_d[a], after[a] - before[a], atol=1e-9)
                assert infos_s[a]["individual_reward"] == rew_s[a]
                for key in ("team_reward", "score", "env_reward"):
                    assert infos_s[a][key] == infos_d[a][key]
                paid.append(abs(after[a] - before[a]))
            before = after
    assert max(paid) > 0.1, "the predators never came near the prey: the shaping was never tested"


@pytest.mark.parametrize("agents", [
    [(0.1, 0.0), (0.9, 0.0), (0.5, 0.5)],  # each agent nearest to one landmark
    [(0.0, 0.5), (0.9, 0.0), (3.0, 3.0)],  # the first nearest to two, the third to none (D = 0)
    [(0.5, 0.0), (0.5, 0.0), (0.0, 1.0)],  # a tie for two landmarks: neither of the two gains there
])
def test_cover_difference_reward_is_the_team_reward_less_the_team_reward_without_the_agent(agents) -> None:
    """``difference_reward=w``: each agent's individual reward gains w * (G - G without the agent), G being
    simple_spread's team reward (minus the summed nearest-agent distances to the landmarks), recomputed
    here by brute force; team reward, score and the VecEnv reward are the unshaped split's."""
    w = 2.5
    env = make_parallel_env("cover-3", reward="individual", difference_reward=w)
    env.reset(seed=0)
    world = env.unwrapped.world
    for lm, pos in zip(world.landmarks, [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], strict=True):
        lm.state.p_pos = np.array(pos)
    for a, pos in zip(world.agents, agents, strict=True):
        a.state.p_pos = np.array(pos)

    def team(without: int | None = None) -> float:
        return -sum(min(np.linalg.norm(np.array(p) - lm.state.p_pos) for j, p in enumerate(agents) if j != without)
                    for lm in world.landmarks)

    names = [a.name for a in world.agents]
    expected = [team() - team(without=i) for i in range(3)]
    assert min(expected) >= 0 and max(expected) > 0
    plain, shaped = split_cover(env.env, names, {}), env.split(env.env, names, {})
    assert plain.team[names[0]] == pytest.approx(team())
    np.testing.assert_allclose([shaped.individual[a] - plain.individual[a] for a in names], w * np.array(expected))
    for field in ("team", "score", "reward"):
        assert getattr(shaped, field) == getattr(plain, field)
    for bad in (-1.0, "yes", True):
        with pytest.raises(ValueError, match="difference_reward must be a number >= 0"):
            make_vec_env("cover-3", difference_reward=bad)
    with pytest.raises(ValueError, match=r"unknown kwarg\(s\) \['difference_reward'\] for env 'tag-3v1'"):
        make_vec_env("tag-3v1", difference_reward=1.0)


def test_cover_collision_weight_scales_the_collisions_in_the_individual_reward_only() -> None:
    """``collision_weight=c`` multiplies the agent's collisions in its individual reward, beside the difference
    reward; team reward and score are the unshaped split's, so ``reward: score+individual`` with c = 0 learns
    the score plus w D_i, the collisions counted once. c = 1 is the default, and no shaping."""
    from sb3_magac.common.inputs import reward_kwargs

    w = 2.0
    envs = {c: make_parallel_env("cover-3", reward="score+individual", difference_reward=w, collision_weight=c)
            for c in (1.0, 0.5, 0.0)}
    for env in envs.values():
        env.reset(seed=0)
        world = env.unwrapped.world
        for a, pos in zip(world.agents, [(0.0, 0.0), (0.05, 0.0), (1.0, 1.0)], strict=True):  # agents 0, 1 collide
            a.state.p_pos = np.array(pos)
    names = [a.name for a in envs[1.0].unwrapped.world.agents]
    split = {c: env.split(env.env, names, {}) for c, env in envs.items()}
    plain = split_cover(envs[1.0].env, names, {})
    diff = [split[1.0].individual[a] - plain.individual[a] for a in names]  # w * D_i
    assert plain.individual[names[0]] < 0 and plain.individual[names[2]] == 0  # a collision, and none
    for c in (0.5, 0.0):
        np.testing.assert_allclose([split[c].individual[a] for a in names],
                                   [c * plain.individual[a] + d for a, d in zip(names, diff, strict=True)])
        for field in ("team", "score", "reward"):
            assert getattr(split[c], field) == getattr(plain, field)
    env = envs[0.0]  # the learning reward: the score plus w * D_i
    _, rewards, *_ = env.step({a: env.action_space(a).sample() * 0 for a in names})
    world = env.unwrapped.world
    d, team = coverage_difference(world), float(env.unwrapped.scenario.global_reward(world))
    collisions = {x.name: float(env.unwrapped.scenario.reward(x, world)) for x in world.agents}
    assert collisions[names[0]] < 0  # still touching after the step: c = 1 would count it twice here
    for a in names:
        assert rewards[a] == pytest.approx(team + collisions[a] + w * d[a])
    assert reward_kwargs({"collision_weight": 0.0}) == ["collision_weight"]
    assert reward_kwargs({"collision_weight": 1.0}) == []
    with pytest.raises(ValueError, match="collision_weight must be a number >= 0"):
        make_vec_env("cover-3", collision_weight=-1.0)
    with pytest.raises(ValueError, match=r"unknown kwarg\(s\) \['collision_weight'\] for env 'tag-3v1'"):
        make_vec_env("tag-3v1", collision_weight=0.0)


# ----- 8. subprocess mode --------------------------------------------------------------------------------


def test_subprocess_mode_matches_in_process() -> None:
    local = make_vec_env("cover-3", n_envs=4, seed=3, n_procs=0)
    remote = make_vec_env("cover-3", n_envs=4, seed=3, n_procs=2)
    try:
        assert remote.num_envs == local.num_envs == 12
        np.testing.assert_array_equal(local.reset(), remote.reset())
        n_done = 0
        for act in random_actions(60, 12, seed=6):
            o1, r1, d1, i1 = local.step(act)
            o2, r2, d2, i2 = remote.step(act)
            np.testing.assert_array_equal(o1, o2)
            np.testing.assert_array_equal(r1, r2)
            np.testing.assert_array_equal(d1, d2)
            for a, b in zip(i1, i2):
                assert a.keys() == b.keys()
                assert a["agent"] == b["agent"] and a["score"] == b["score"]
                if "terminal_observation" in a:
                    np.testing.assert_array_equal(a["terminal_observation"], b["terminal_observation"])
                    assert a["episode"] == b["episode"]
            n_done += int(d1.sum())
        assert n_done == 2 * 12  # steps 25 and 50

        for venv in (local, remote):
            assert venv.get_attr("max_cycles") == [25] * 12
            assert venv.get_attr("local_ratio", indices=[0, 11]) == [0.5, 0.5]
            assert venv.get_attr("agent_obs_dims", indices=[5])[0] == {f"agent_{i}": 18 for i in range(3)}
            # set_attr on copy 1 (slots 3..5) and copy 3 (slots 9..11) only
            venv.set_attr("local_ratio", 0.25, indices=[4, 9])
            assert venv.get_attr("local_ratio") == [0.5] * 3 + [0.25] * 3 + [0.5] * 3 + [0.25] * 3
            states = venv.env_method("state", indices=[2, 6])
            assert len(states) == 2 and all(s.shape == (54,) for s in states)
            assert not np.allclose(states[0], states[1])  # copies 0 and 2
            spaces_ = venv.env_method("observation_space", "agent_1", indices=[0])
            assert spaces_[0].shape == (18,)
            assert venv.env_is_wrapped(Monitor) == [True] * 12
            assert venv.env_is_wrapped(RewardSplit) == [True] * 12
            assert venv.env_is_wrapped(ScriptedAgents, indices=[0, 7]) == [False, False]
        # the set_attr took effect in the worker: copy 1's mpe2 reward now mixes with 0.25
        _, _, _, infos = remote.step(random_actions(1, 12, seed=7)[0])
        for slot in (3, 0):
            info = infos[slot]
            lr = 0.25 if slot == 3 else 0.5
            mixed = (1 - lr) * info["team_reward"] + lr * info["individual_reward"]
            assert mixed == pytest.approx(info["env_reward"], abs=1e-6)
    finally:
        local.close()
        remote.close()
    assert all(not g.process.is_alive() for g in remote._groups)


def test_missing_attribute_in_process() -> None:
    venv = make_vec_env("cover-3", n_envs=2)
    with pytest.raises(AttributeError, match="no_such_attribute"):
        venv.get_attr("no_such_attribute")
    assert venv.get_attr("max_cycles") == [25] * 6  # still usable
    venv.close()


def test_missing_attribute_in_subprocess() -> None:
    venv = make_vec_env("cover-3", n_envs=2, n_procs=1)
    try:
        with pytest.raises(AttributeError, match="no_such_attribute"):
            venv.get_attr("no_such_attribute")
        assert venv.get_attr("max_cycles") == [25] * 6  # still usable
    finally:
        venv.close()


# ----- 9. bad input --------------------------------------------------------------------------------------


def test_unknown_env_id() -> None:
    with pytest.raises(ValueError, match="unknown env id") as err:
        make_vec_env("nonsense-3")
    for valid in ("cover-N", "formation-N", "tag-PvQ", mpe2_module("simple_spread"), "simple_line"):
        assert valid in str(err.value)
    with pytest.raises(ValueError, match="unknown env id"):
        make_parallel_env("cover-x")
    newest = mpe2_module("simple_line")
    stale = f"simple_line_v{int(newest.rsplit('_v', 1)[1]) + 1}"  # a version this mpe2 does not have
    with pytest.raises(ValueError, match=f"no '{stale}': it installs '{newest}'; pass 'simple_line'"):
        make_vec_env(stale)
    assert parse_env_id("simple_line").module == newest == mpe2_module("simple_line")
    for empty, needs in (("cover-0", "N >= 1"), ("formation-0", "N >= 1"), ("tag-0v1", "P >= 1 predators"),
                         ("tag-3v0", "Q >= 1 prey")):
        with pytest.raises(ValueError, match=needs):
            parse_env_id(empty)
    assert parse_env_id("cover-1").fixed == {"N": 1}


def test_unseeded_copies_are_not_alike() -> None:
    """Without a seed each copy draws its own world (a check of the env kwargs must not seed them alike)."""
    venv = make_vec_env("cover-3", n_envs=2)
    try:
        obs = venv.reset()
        assert not np.allclose(obs[:3], obs[3:])
    finally:
        venv.close()


def test_unknown_kwarg() -> None:
    with pytest.raises(ValueError, match="unknown kwarg") as err:
        make_vec_env("cover-3", bogus=1)
    msg = str(err.value)
    assert "bogus" in msg
    for valid in ("local_ratio", "max_cycles", "num_agent_neighbors"):
        assert valid in msg
    assert "prey" not in msg  # prey is for tag only
    assert "did you mean" not in msg  # nothing valid is near 'bogus'
    for env_id, typo, meant in (("cover-3", "agentid", "agent_id"), ("tag-3v1", "num_agent_neighbours",
                                                                    "num_agent_neighbors")):
        with pytest.raises(ValueError, match=rf"\['{typo}'\] for env '{env_id}' \(did you mean '{meant}' for "
                                             rf"'{typo}'\?\); valid: "):
            make_vec_env(env_id, **{typo: 1})
    with pytest.raises(ValueError) as err:  # each of this package's own kwargs says what it does
        make_vec_env("tag-3v1", bogus=1)
    for text in ("reward: the VecEnv's learning reward", "agent_id: True appends a one-hot", "prey: tag only: ",
                 "overlap_penalty: tag only", "pincer_bonus: tag only"):
        assert text in str(err.value), text
    with pytest.raises(ValueError, match="prey"):
        make_vec_env("tag-3v1", bogus=1)
    with pytest.raises(ValueError, match="unknown kwarg"):
        make_vec_env("cover-3", prey="flee")
    for kwargs in ({"local_ratio": "abc"}, {"num_agent_neighbors": -1}):  # a known kwarg with a bad value
        (key, value), = kwargs.items()
        with pytest.raises(ValueError, match=rf"refused the env kwargs of 'cover-3' \({key}={value!r}\)"):
            make_vec_env("cover-3", **kwargs)
    with pytest.raises(ValueError, match="unknown prey"):
        make_vec_env("tag-3v1", prey="sleepy")


def test_non_parallel_env_factory() -> None:
    with pytest.raises(TypeError, match="ParallelEnv"):
        MultiAgentVecEnv(lambda: gym.make("Pendulum-v1"))
    with pytest.raises(TypeError, match="ParallelEnv"):
        MultiAgentVecEnv(lambda: simple_spread.env(N=3, continuous_actions=True))


# ----- 10. render ------------------------------------------------------------------------------------------


def test_render_rgb_array() -> None:
    venv = make_vec_env("cover-3", n_envs=2, seed=0, render_mode="rgb_array")
    venv.reset()
    venv.step(random_actions(1, 6)[0])
    images = venv.get_images()
    assert len(images) == 2
    for img in images:
        assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert images[0].shape == images[1].shape
    assert not np.array_equal(images[0], images[1])  # two copies, two seeds, two pictures
    tiled = venv.render()
    assert tiled.dtype == np.uint8 and tiled.ndim == 3 and tiled.shape[2] == 3
    h, w, _ = images[0].shape
    assert tiled.shape in ((2 * h, w, 3), (h, 2 * w, 3))
    np.testing.assert_array_equal(tiled, tile_images(images))
    np.testing.assert_array_equal(tiled[:h, :w], images[0])
    venv.close()
