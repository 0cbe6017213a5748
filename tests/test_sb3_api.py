"""MAGAC inside Stable-Baselines3: learn, callbacks, predict, evaluation, parameters, buffers, logging."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from helpers import fixed_batch
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_magac import MAGAC, MultiAgentReplayBuffer, episode_scores
from sb3_magac.wrappers import make_vec_env

SMALL = {"hidden_dim": 32, "net_arch": [32, 32]}


def model_on(env_id: str = "cover-3", n_envs: int = 2, **kwargs) -> MAGAC:
    return MAGAC("GraphPolicy", make_vec_env(env_id, n_envs=n_envs, seed=0), seed=0, learning_starts=60,
                 policy_kwargs=dict(SMALL), **kwargs)


def test_learn_with_callbacks_progress_bar_and_tensorboard(tmp_path) -> None:
    model = model_on(tensorboard_log=str(tmp_path / "tb"), dual_critic=True)
    eval_cb = EvalCallback(make_vec_env("cover-3", n_envs=2, seed=9), n_eval_episodes=6, eval_freq=50,
                           best_model_save_path=str(tmp_path / "best"), log_path=str(tmp_path / "eval"))
    ckpt = CheckpointCallback(save_freq=100, save_path=str(tmp_path / "ckpt"), name_prefix="magac")
    model.learn(900, callback=[eval_cb, ckpt], log_interval=2, tb_log_name="run", progress_bar=True)
    assert model.num_timesteps >= 900 and model._n_updates > 0
    assert (tmp_path / "best" / "best_model.zip").exists()
    evals = np.load(tmp_path / "eval" / "evaluations.npz")
    assert evals["results"].shape[0] >= 2 and np.all(evals["results"] < 0)  # cover scores are negative
    assert sorted(p.name for p in (tmp_path / "ckpt").iterdir())[0].startswith("magac_")
    events = list((tmp_path / "tb").rglob("events.out.tfevents.*"))
    assert events and events[0].stat().st_size > 0
    for key in ("train/actor_loss", "train/local_critic_loss", "train/global_critic_loss", "train/ent_coef",
                "train/local_weight"):
        assert key in model.logger.name_to_value
    assert len(model.ep_info_buffer) > 0 and all(ep["l"] == 25 for ep in model.ep_info_buffer)
    # one entry per env episode, not one per slot: 900 agent-steps = 150 vec steps of 2 copies = 12 episodes
    assert len(model.ep_info_buffer) == 2 * (900 // 6 // 25)


def test_predict_shapes() -> None:
    model = model_on(n_envs=3)
    obs = model.env.reset()
    assert obs.shape == (9, 18)
    actions, state = model.predict(obs, deterministic=True)
    assert actions.shape == (9, 5) and state is None
    assert np.all((actions >= 0) & (actions <= 1))  # unscaled to mpe2's Box(0, 1)
    one, _ = model.predict(obs[:3], deterministic=True)  # one env's (N, D)
    np.testing.assert_allclose(one, actions[:3], atol=1e-6)
    with pytest.raises(ValueError, match="whole number"):
        model.predict(obs[:4])
    stacked, _ = model.predict(obs.reshape(3, 3, 18), deterministic=True)  # (n_envs, N, D) -> (n_envs, N, A)
    assert stacked.shape == (3, 3, 5)
    np.testing.assert_allclose(stacked.reshape(9, 5), actions, atol=1e-6)


def test_predict_steps_a_pettingzoo_env_with_its_dicts() -> None:
    from sb3_magac.wrappers import make_parallel_env

    model = model_on()
    env = make_parallel_env("cover-3")
    obs, _ = env.reset(seed=3)
    flat, _ = model.predict(np.stack([obs[a] for a in model.layout.agent_names]), deterministic=True)
    actions, _ = model.predict(obs, deterministic=True)
    assert sorted(actions) == sorted(env.agents)
    np.testing.assert_allclose(np.stack([actions[a] for a in model.layout.agent_names]), flat, atol=1e-6)
    steps = 0
    while env.agents:  # the PettingZoo loop, the model's dicts straight into step
        obs, *_ = env.step(model.predict(obs, deterministic=True)[0])
        steps += 1
    assert steps == 25
    one = {"agent_1": obs["agent_1"]}  # an agent that is gone reads zeros, as its VecEnv slot does
    assert list(model.predict(one)[0]) == ["agent_1"]
    with pytest.raises(ValueError, match=r"agents \['adversary_0'\] the model does not know; its agents: \['agent_0'"):
        model.predict({"adversary_0": obs["agent_0"]})
    with pytest.raises(ValueError, match="agent_0's observation has 17 values, the model reads 18; pad them"):
        model.predict({"agent_0": obs["agent_0"][:17]})


@pytest.mark.parametrize(("name", "policy_kwargs", "error"), [
    ("MAGAC", {"net_arch": 16}, r"net_arch is a list of hidden-layer widths, such as \[128, 128\].*got 16"),
    ("MAGAC", {"net_arch": [32, "64"]}, r"net_arch is a list of hidden-layer widths"),
    ("MADDPG", {"net_arch": {"pi": [64], "qf": [64]}}, r"MADDPGPolicy takes one net_arch .* not SB3's dict"),
    ("MAGAC", {"n_graph_layers": 1.5}, r"n_graph_layers must be a whole number, got 1.5 \(float\)"),
    ("MAAC", {"n_heads": 0}, r"n_heads must be >= 1, got 0"),
    ("MAGAC", {"activation_fn": "tanh"}, r"activation_fn is a torch.nn.Module class .*got 'tanh'"),
    ("MAGAC", {"activation_fn": th.nn.Tanh()}, r"got an instance; pass its class, Tanh"),
    ("MASAC", {"hiden_dim": 64}, r"unknown policy_kwargs key 'hiden_dim' for MASACPolicy; did you mean "
                                  r"'hidden_dim'\?"),  # its **kwargs followed up to GraphPolicy
])
def test_bad_policy_kwargs_are_refused_with_the_fix(name: str, policy_kwargs: dict, error: str) -> None:
    import sb3_magac

    algo = getattr(sb3_magac, name)
    policy = "GraphPolicy" if name == "MAGAC" else "MlpPolicy"
    with pytest.raises((TypeError, ValueError), match=error):
        algo(policy, "cover-3", policy_kwargs=policy_kwargs)


def test_evaluate_policy_reports_episode_scores() -> None:
    model = model_on()
    env = make_vec_env("cover-3", n_envs=2, seed=3)
    rewards, lengths = evaluate_policy(model, env, n_eval_episodes=12, return_episode_rewards=True)
    assert len(rewards) == 12 and set(lengths) == {25}
    assert -1000 < np.mean(rewards) < 0
    # as the README says, SB3 counts slot-episodes: 12 of them are 4 env episodes (2 copies x 2), each listed
    # by its 3 slots; episode_scores counts each once, the same 4 scores
    values, counts = np.unique(np.round(rewards, 4), return_counts=True)
    assert len(values) == 4 and set(counts) == {3}
    once = episode_scores(model, make_vec_env("cover-3", n_envs=2, seed=3), 4)
    np.testing.assert_allclose(np.sort(once), values, atol=1e-3)


def test_get_and_set_parameters_roundtrip() -> None:
    a, b = model_on(), model_on()
    b.policy.actor.mu.weight.data.add_(1.0)
    obs = a.env.reset()
    assert not np.allclose(a.predict(obs, deterministic=True)[0], b.predict(obs, deterministic=True)[0])
    b.set_parameters(a.get_parameters())
    np.testing.assert_array_equal(a.predict(obs, deterministic=True)[0], b.predict(obs, deterministic=True)[0])
    assert set(a.get_parameters()) == {"policy", "policy.actor_optimizer", "policy.critic_optimizer"}
    auto = model_on(ent_coef="auto")  # it has an ent_coef_optimizer, a fixed-coefficient model has none
    auto.policy.actor.mu.weight.data.add_(1.0)
    with pytest.raises(ValueError, match="hold 'ent_coef_optimizer', which this MAGAC has not .*ent_coef='auto'.*"
                                         "exact_match=False"):
        b.set_parameters(auto.get_parameters())  # SB3: 'NoneType' object has no attribute 'load_state_dict'
    b.set_parameters(auto.get_parameters(), exact_match=False)  # the networks and their optimizers
    np.testing.assert_array_equal(auto.predict(obs, deterministic=True)[0], b.predict(obs, deterministic=True)[0])


def test_auto_entropy_learns_the_temperature(tmp_path) -> None:
    model = model_on(ent_coef="auto_0.5")
    model.learn(600)
    alpha = model.logger.name_to_value["train/ent_coef"]
    assert 0 < alpha < 0.5  # moved from its initial value
    model.save(tmp_path / "auto.zip")
    loaded = MAGAC.load(tmp_path / "auto.zip", env=make_vec_env("cover-3", n_envs=2))
    assert th.equal(loaded.log_ent_coef, model.log_ent_coef)


def test_replay_buffer_is_joint_and_saves(tmp_path) -> None:
    model = model_on(dual_critic=True)
    model.learn(300)
    buf = model.replay_buffer
    assert isinstance(buf, MultiAgentReplayBuffer) and buf.n_agents == 3 and buf.n_copies == 2
    batch = buf.sample(16)
    assert batch.observations.shape == (16, 3, 18) and batch.actions.shape == (16, 3, 5)
    assert batch.dones.shape == (16, 1) and batch.team_rewards.shape == (16, 3)
    assert float(batch.actions.abs().max()) <= 1.0
    # every episode ends by the step limit: stored as timeouts, so no sample is terminal
    assert buf.timeouts[: buf.pos].sum() > 0 and float(batch.dones.sum()) == 0.0
    rows = buf.buffer_size * buf.n_copies * buf.n_agents
    assert buf.nbytes() == pytest.approx(rows * (4 * (2 * 18 + 5 + 3) + 8 / 3), rel=1e-6)
    # team reward is shared on cover: equal across the agents of a sample
    assert np.allclose(buf.team_rewards[: buf.pos], buf.team_rewards[: buf.pos, :, :1])
    model.save_replay_buffer(tmp_path / "buf.pkl")
    other = model_on(dual_critic=True)
    other.load_replay_buffer(tmp_path / "buf.pkl")
    assert other.replay_buffer.pos == buf.pos
    np.testing.assert_array_equal(other.replay_buffer.observations, buf.observations)
    # only the filled rows are written; the loaded buffer has its whole capacity again
    assert buf.pos < buf.buffer_size and (tmp_path / "buf.pkl").stat().st_size < buf.nbytes() / 100
    assert other.replay_buffer.buffer_size == buf.buffer_size and other.replay_buffer.nbytes() == buf.nbytes()
    for key in MultiAgentReplayBuffer.ARRAYS:
        np.testing.assert_array_equal(getattr(other.replay_buffer, key), getattr(buf, key))
    other.learn(60)  # and it trains from the loaded buffer
    # a buffer of another layout (1 copy, or cover-4) is refused at load, and the model's own buffer stays
    for wrong, says in ((model_on(n_envs=1), "2 env copies x 3 agents .* has 1 env copy x 3 agents"),
                        (model_on("cover-4"), "x 3 agents \\(obs \\(18,\\).*x 4 agents \\(obs \\(24,\\)")):
        own = wrong.replay_buffer
        with pytest.raises(ValueError, match=says):
            wrong.load_replay_buffer(tmp_path / "buf.pkl")
        assert wrong.replay_buffer is own


def test_load_names_a_missing_corrupt_or_foreign_zip(tmp_path) -> None:
    """Bad input to ``load`` gets a one-line error naming the problem, and the saved file is left as it was."""
    from sb3_magac import MASAC

    model = model_on()
    model.save(tmp_path / "m")  # SB3 writes m.zip
    saved = (tmp_path / "m.zip").read_bytes()
    assert MAGAC.load(tmp_path / "m").algo_class == "MAGAC"  # the suffix is optional, as in SB3
    with pytest.raises(FileNotFoundError, match="other.zip not found"):
        MAGAC.load(tmp_path / "other.zip")
    (tmp_path / "cut.zip").write_bytes(saved[: len(saved) // 2])
    (tmp_path / "text.zip").write_text("not a zip")
    for name in ("cut.zip", "text.zip"):
        with pytest.raises(ValueError, match=f"{name} is not a model zip"):
            MAGAC.load(tmp_path / name)
    with pytest.raises(ValueError, match="holds a MAGAC model, not a MASAC one: load it with MAGAC.load"):
        MASAC.load(tmp_path / "m.zip")
    with open(tmp_path / "m.zip", "rb") as f:  # an open file is checked too, and read from where it was
        with pytest.raises(ValueError, match="the file object holds a MAGAC model, not a MASAC one"):
            MASAC.load(f)
        assert f.tell() == 0 and MAGAC.load(f).algo_class == "MAGAC"
    SAC("MlpPolicy", "Pendulum-v1").save(tmp_path / "sac.zip")  # a single-agent SB3 zip has no agent layout
    with pytest.raises(ValueError, match=r"single-agent model \(policy from stable_baselines3.sac.policies.*"
                                         r"load it with stable_baselines3's SAC.load \(sb3-magac: --algo sac\)"):
        MAGAC.load(tmp_path / "sac.zip")
    assert (tmp_path / "m.zip").read_bytes() == saved


def test_per_agent_samples_draw_a_step_for_each_agent() -> None:
    """``sample_per_agent``: agent j of a row is a stored transition of agent j (its obs, action, next obs and
    rewards from one (step, copy)), and the agents of a row come from different steps."""
    model = model_on(dual_critic=True)
    model.learn(300)
    buf = model.replay_buffer
    batch = buf.sample_per_agent(64)
    assert batch.observations.shape == (64, 3, 18) and batch.actions.shape == (64, 3, 5)
    assert batch.dones.shape == (64, 3) and batch.individual_rewards.shape == (64, 3)
    stored = buf.observations[: buf.pos]  # (T, copies, N, D)
    steps = np.zeros((64, 3), dtype=int)
    for b in range(64):
        for j in range(3):
            t, c = np.argwhere((stored[:, :, j] == batch.observations[b, j].numpy()).all(-1))[0]
            steps[b, j] = t
            for key in ("actions", "next_observations", "individual_rewards", "team_rewards"):
                np.testing.assert_array_equal(getattr(batch, key)[b, j].numpy(), getattr(buf, key)[t, c, j])
    assert (steps != steps[:, :1]).any(axis=1).mean() > 0.9  # joint rows would hold one step each


def test_a_checkpoint_is_the_run_as_it_stood_at_its_step(tmp_path) -> None:
    """Our ``CheckpointCallback`` (``train``'s, with the buffer): the checkpoint at T of a longer run holds the
    buffer, update count and weights of a run trained to exactly T. SB3 calls ``on_step`` before it stores
    the step's transition and trains on it, so a checkpoint written there resumes one step and one round
    of updates behind."""
    from sb3_magac.callbacks import CheckpointCallback as Checkpoints
    from sb3_magac.runs import replay_buffer_beside

    longer = model_on()
    longer.learn(240, callback=Checkpoints(120, tmp_path, save_replay_buffer=True))
    checkpoint = tmp_path / "rl_model_120_steps.zip"
    resumed = MAGAC.load(checkpoint, env=make_vec_env("cover-3", n_envs=2, seed=0))
    resumed.load_replay_buffer(replay_buffer_beside(checkpoint))
    exact = model_on()
    exact.learn(120)
    assert resumed.num_timesteps == exact.num_timesteps == 120
    assert resumed.replay_buffer.size() == exact.replay_buffer.size() == 120 // exact.n_envs
    assert resumed._n_updates == exact._n_updates > 0
    for (name, mine), theirs in zip(resumed.policy.state_dict().items(), exact.policy.state_dict().values()):
        th.testing.assert_close(mine, theirs, msg=name)
    assert (tmp_path / "rl_model_240_steps.zip").is_file()  # the one due at the last step, at training's end


@pytest.mark.parametrize("name", ["MAGAC", "MASAC", "MAAC", "MADDPG"])
def test_predict_takes_float64_and_lists(name: str) -> None:
    import sb3_magac

    algo = getattr(sb3_magac, name)
    policy = {"MAGAC": "GraphPolicy", "MASAC": "MlpPolicy", "MAAC": "MlpPolicy", "MADDPG": "MlpPolicy"}[name]
    model = algo(policy, "cover-3", seed=0, learning_starts=10)
    obs = model.env.reset()
    want, _ = model.predict(obs, deterministic=True)
    for given in (obs.astype(np.float64), obs.tolist()):  # SB3's SAC takes both
        got, _ = model.predict(given, deterministic=True)
        np.testing.assert_allclose(got, want, atol=1e-6)


def test_wrong_setups_are_refused_with_the_fix() -> None:
    from stable_baselines3.common.vec_env import VecNormalize

    with pytest.raises(TypeError, match="does not support VecNormalize.*without it"):
        MAGAC("GraphPolicy", VecNormalize(make_vec_env("cover-3")))
    model = model_on()
    with pytest.raises(TypeError, match="does not support VecNormalize"):
        model.set_env(VecNormalize(make_vec_env("cover-3", n_envs=2)))
    with pytest.raises(ValueError, match=r"train_freq \(1, 'episode'\): SB3 trains every N episodes only on a "
                                         r"VecEnv of one slot.*\(25, 'step'\)"):
        MAGAC("GraphPolicy", "cover-3", train_freq=(1, "episode"))
    with pytest.raises(ValueError, match="initial temperature must be > 0"):
        MAGAC("GraphPolicy", "cover-3", ent_coef="auto_-1")
    with pytest.raises(ValueError, match="batch_size must be a whole number of joint samples >= 1, got 0"):
        MAGAC("GraphPolicy", "cover-3", batch_size=0)
    with pytest.raises(ValueError, match="MAGAC has no policy 'MlpPolicy'; use one of 'GraphPolicy'"):
        MAGAC("MlpPolicy", "cover-3")
    import importlib

    from sb3_magac.wrappers import MultiAgentVecEnv, mpe2_module

    spread = importlib.import_module(f"mpe2.{mpe2_module('simple_spread')}")  # v3 in mpe2 1.1, v4 in 1.2
    shared = spread.parallel_env(N=3, continuous_actions=True)
    with pytest.raises(ValueError, match="the same env object for 2 copies; give a function that builds a new"):
        MultiAgentVecEnv(lambda: shared, n_envs=2)
    # a model for N=3 given 6 agents would act as if on two copies of three: scoring it is refused
    kw = {"num_agent_neighbors": 2, "num_landmark_neighbors": 3}
    small = MAGAC("GraphPolicy", make_vec_env("cover-3", **kw), policy_kwargs=dict(SMALL))
    with pytest.raises(ValueError, match="acts for 3 agents and the env has 6: model.set_env"):
        episode_scores(small, make_vec_env("cover-6", **kw), 2)


def test_logs_and_gradient_steps_count_env_episodes_and_joint_transitions() -> None:
    """SB3 counts slots: with N agents ``time/episodes`` was N times the env episodes, ``log_interval`` fired
    up to N times an episode, and ``gradient_steps=-1`` made an update per slot instead of per transition."""
    from stable_baselines3.common.logger import KVWriter, Logger

    class Rows(KVWriter):
        def __init__(self) -> None:
            self.rows: list[tuple[int, int]] = []

        def write(self, key_values, key_excluded, step: int = 0) -> None:  # type: ignore[no-untyped-def]
            self.rows.append((step, key_values["time/episodes"]))

    rows = Rows()
    model = model_on(n_envs=1, gradient_steps=-1)  # 3 slots: one copy of cover-3
    model.set_logger(Logger(None, [rows]))
    model.learn(6 * 25 * 3, log_interval=2)  # 6 env episodes
    assert rows.rows == [(2 * 75, 2), (4 * 75, 4), (6 * 75, 6)]
    model = model_on(n_envs=2, gradient_steps=-1)  # 6 slots
    model.learn(120)  # 20 vector steps; the 10 after learning_starts (60 agent-steps) train
    assert model._n_updates == 10 * 2  # one per env copy's transition


def test_save_over_a_good_zip_is_atomic(tmp_path, monkeypatch) -> None:
    import stable_baselines3.common.base_class as base
    from stable_baselines3.common.save_util import open_path

    model = model_on()
    model.save(tmp_path / "m")  # no suffix: m.zip, as SB3 names it
    good = (tmp_path / "m.zip").read_bytes()

    def interrupted(save_path, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        with open_path(save_path, "w", suffix="zip") as file:  # SB3's own opening of a path or a file
            file.write(b"half a zip")
        raise KeyboardInterrupt

    monkeypatch.setattr(base, "save_to_zip_file", interrupted)
    with pytest.raises(KeyboardInterrupt):
        model.save(tmp_path / "m.zip")
    assert (tmp_path / "m.zip").read_bytes() == good and sorted(p.name for p in tmp_path.iterdir()) == ["m.zip"]


@pytest.mark.parametrize(("name", "kwargs", "env_kwargs", "warns"), [
    ("MAGAC", {"global_reward": "team"}, {"difference_reward": 3},  # team: the default (not the cover-3 entry's)
     "difference_reward shapes the individual reward, which MAGAC never"),
    ("MAGAC", {"dual_critic": True}, {"difference_reward": 3}, None),  # the local critic learns it (eq. 13)
    ("MAGAC", {"global_reward": "team"}, {"reward": "individual"}, "reward: individual sets the VecEnv reward"),
    ("MAGAC", {"global_reward": "reward"}, {"reward": "individual"}, None),
    ("MAAC", {}, {"difference_reward": 3}, "set reward: score\\+individual"),
    ("MAAC", {}, {"difference_reward": 3, "reward": "score+individual"}, None),
])
def test_a_reward_kwarg_the_update_never_reads_warns_in_the_python_api(name: str, kwargs: dict, env_kwargs: dict,
                                                                       warns: str | None) -> None:
    """``make_vec_env`` records its kwargs, so the model warns as the CLI does for a zoo entry; the CLI's
    build does not warn a second time (``resolve_config`` has)."""
    import warnings

    import sb3_magac
    from sb3_magac.common.inputs import RewardConfigWarning
    from sb3_magac.experiment import TrainSpec, build, resolve_config

    algo = getattr(sb3_magac, name)
    make = lambda: algo("GraphPolicy" if name == "MAGAC" else "MlpPolicy",  # noqa: E731
                        make_vec_env("cover-3", **env_kwargs), policy_kwargs=dict(SMALL), **kwargs)
    if warns is None:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RewardConfigWarning)
            make()
        return
    with pytest.warns(RewardConfigWarning, match=warns):
        make()
    with pytest.warns(UserWarning, match=f"(?i){warns}"):  # the CLI names the algo as its --algo
        config = resolve_config(name.lower(), "cover-3", {**kwargs, "buffer_size": 1000}, env_kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RewardConfigWarning)
        build(TrainSpec(algo=name.lower(), env_id="cover-3"), config)[1].close()


def test_set_env_and_load_warn_with_the_saved_settings(tmp_path: Path) -> None:
    """``set_env`` and ``load(path, env=...)`` check the new env's reward kwargs as ``__init__`` does, and
    ``load`` checks them against the saved settings: a dual-critic model (whose local critic learns the
    difference reward) loads onto such an env without a warning, a team-reward one warns."""
    import warnings

    from sb3_magac.common.inputs import RewardConfigWarning

    shaped = lambda: make_vec_env("cover-3", difference_reward=3)  # noqa: E731
    for dual, warns in ((True, False), (False, True)):
        model = MAGAC("GraphPolicy", make_vec_env("cover-3"), buffer_size=100, policy_kwargs=dict(SMALL),
                      dual_critic=dual, global_reward="team")
        with warnings.catch_warnings(record=True) as got:
            warnings.simplefilter("always", RewardConfigWarning)
            model.set_env(shaped())
            model.save(tmp_path / f"m{dual}.zip")
            MAGAC.load(tmp_path / f"m{dual}.zip", env=shaped())
        names = [(w.category, Path(w.filename).name) for w in got if issubclass(w.category, RewardConfigWarning)]
        assert names == ([(RewardConfigWarning, Path(__file__).name)] * 2 if warns else []), names


def reference_n_step(buf: MultiAgentReplayBuffer, t: int, c: int, n: int, gamma: float) -> dict[str, np.ndarray]:
    """One n-step transition from row ``t`` of copy ``c``, step by step: sum the rewards until the copy's
    episode ends, the newest row is reached or n steps are in; bootstrap from where it stopped."""
    newest = (buf.pos - 1) % buf.buffer_size
    sums = {k: np.zeros(buf.n_agents, np.float64) for k in ("rewards", "team_rewards", "individual_rewards")}
    row = t
    for k in range(n):
        for key in sums:
            sums[key] += gamma ** k * getattr(buf, key)[row, c]
        if buf.dones[row, c] or buf.timeouts[row, c] or row == newest or k == n - 1:
            break
        row = (row + 1) % buf.buffer_size
    return {**sums, "next_observations": buf.next_observations[row, c], "discounts": gamma ** (k + 1),
            "dones": buf.dones[row, c] * (1 - buf.timeouts[row, c])}


@pytest.mark.parametrize("steps", [7, 13])  # 7: a partly filled buffer; 13: full and wrapped (pos 3)
def test_n_step_samples_sum_each_copys_rewards_up_to_its_episode_end(steps: int) -> None:
    """``n_steps=3`` samples, joint and per agent, against a step-by-step reference: the sums stop at a
    termination, at a step-limit timeout (bootstrapped), at the newest row (the next row is older data), and
    wrap around a full buffer; one-step samples have no ``discounts``."""
    n, gamma, space = 3, 0.9, spaces.Box(-1, 1, (2,), np.float32)
    buf = MultiAgentReplayBuffer(10 * 4, space, space, device="cpu", n_envs=4, n_agents=2, n_steps=n, gamma=gamma)
    rng = np.random.default_rng(0)
    for step in range(steps):
        end = {2: (True, False), 5: (True, True), 9: (True, False)}.get(step, (False, False))  # copy 0's ends
        infos = [{"team_reward": rng.normal(), "individual_reward": rng.normal(), "TimeLimit.truncated": end[1]}
                 for _ in range(2)] + [{"team_reward": rng.normal(), "individual_reward": rng.normal()}] * 2
        buf.add(rng.normal(size=(4, 2)), rng.normal(size=(4, 2)), rng.uniform(-1, 1, (4, 2)), rng.normal(size=4),
                np.array([end[0]] * 2 + [False] * 2), infos)
    rows = buf.buffer_size if buf.full else buf.pos
    t, c = np.meshgrid(np.arange(rows), np.arange(2), indexing="ij")
    t, c = t.ravel(), c.ravel()
    joint = buf._get_samples(t, copies=c)
    assert joint.discounts.shape == (len(t), 1) and joint.rewards.shape == (len(t), 2)
    for b in range(len(t)):
        want = reference_n_step(buf, t[b], c[b], n, gamma)
        for key, value in want.items():
            got = getattr(joint, key)[b].numpy()
            np.testing.assert_allclose(got, np.broadcast_to(value, got.shape), rtol=1e-5, atol=1e-6, err_msg=key)
    assert 0 < float(joint.dones.sum()) < len(t) and len(set(joint.discounts.flatten().tolist())) == n
    # per agent: agent j of row b from its own (step, copy), each summed as the reference sums it
    ts, cs = rng.integers(0, rows, (64, 2)), rng.integers(0, 2, (64, 2))
    per = buf._get_samples(ts, copies=cs)
    assert per.dones.shape == per.discounts.shape == (64, 2)
    for b in range(64):
        for j in range(2):
            want = reference_n_step(buf, ts[b, j], cs[b, j], n, gamma)
            for key in ("individual_rewards", "next_observations"):
                np.testing.assert_allclose(getattr(per, key)[b, j].numpy(), want[key][j], rtol=1e-5, atol=1e-6)
            assert float(per.discounts[b, j]) == pytest.approx(want["discounts"])
    buf.n_steps = 1
    assert buf.sample(8).discounts is None


@pytest.mark.parametrize("name", ["magac-dd", "maac", "maddpg", "masac"])
def test_the_n_step_discount_multiplies_the_bootstrapped_value(name: str, tmp_path: Path) -> None:
    """Each algorithm's TD targets take the sample's ``discounts`` in place of gamma: an update on a batch
    with ``discounts = gamma`` is the one-step update and one with ``discounts = 0`` the update with every
    sample terminal, weight for weight (and differs from the one-step update); ``n_steps`` trains on the
    buffer's n-step samples, saves and loads, and a bad value is refused."""
    from sb3_magac.hyperparams import ALGOS

    algo, policy = ALGOS[name]
    extra = {"dual_critic": True} if name in ("magac-dd", "masac") else {}

    def make(**kwargs):
        return algo(policy, make_vec_env("cover-3", n_envs=2, seed=0), seed=0, learning_starts=60, gamma=0.9,
                    **extra, **kwargs)

    def updated(data) -> list[th.Tensor]:
        model = make()
        model.learn(80)  # sets up the logger
        model.replay_buffer.sample = lambda *a, **k: data  # type: ignore[method-assign]
        th.manual_seed(5)
        model.train(gradient_steps=2, batch_size=8)
        return [p.detach().clone() for p in model.policy.parameters()]

    data = fixed_batch(make())
    ones, one_step = th.ones_like(data.dones), updated(data)
    for x, y in zip(updated(data._replace(discounts=0.9 * ones)), one_step, strict=True):
        th.testing.assert_close(x, y)
    no_bootstrap = updated(data._replace(discounts=0 * ones))
    for x, y in zip(no_bootstrap, updated(data._replace(dones=ones)), strict=True):
        th.testing.assert_close(x, y)
    assert any(not th.equal(x, y) for x, y in zip(no_bootstrap, one_step, strict=True))
    model = make(n_steps=3)
    model.learn(300)
    assert model.replay_buffer.n_steps == 3 and model.replay_buffer.sample(4).discounts.shape == (4, 1)
    model.save(tmp_path / "m.zip")
    loaded = algo.load(tmp_path / "m.zip", env=make_vec_env("cover-3", n_envs=2, seed=1))
    assert loaded.n_steps == 3 and loaded.replay_buffer.n_steps == 3 and loaded.replay_buffer.gamma == 0.9
    for bad in (0, 2.5, True):
        with pytest.raises(ValueError, match="n_steps must be a whole number of env steps >= 1"):
            make(n_steps=bad)
