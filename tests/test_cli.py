"""End to end through the real ``sb3-magac`` console script, in a temporary folder (issue 4)."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from sb3_magac.hyperparams import ALGOS, hyperparams_for, load_zoo, merge, unread_reward_kwargs, zoo_algos
from sb3_magac.provenance import (
    checkout_commit,
    checkout_diff,
    installed_commit,
    running_dirs,
    source_commit,
    split_checkouts,
    split_commit,
)

SCRIPT = Path(sys.executable).with_name("sb3-magac")
# headless, as CI is, on any machine: no window opens, and --render says it needs a display
ENV = {**{k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")},
       "SDL_VIDEODRIVER": "dummy", "PYTHONUNBUFFERED": "1"}
# a few thousand agent-steps with a small net: seconds, not minutes
DIRS = ("sb3_magac", "wrappers", "zoo")  # the package's folders in a checkout (setup.cfg's package_dir)
FAST = ["-params", "learning_starts:300", "policy_kwargs:{hidden_dim: 32, net_arch: [32, 32]}"]


def cli(*args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    assert SCRIPT.is_file(), f"console script {SCRIPT} not installed (pip install -e .)"
    return subprocess.run([str(SCRIPT), *args], cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One short ``train`` run shared by the tests that read its logs."""
    cwd = tmp_path_factory.mktemp("cli")
    res = cli("train", "--env", "cover-3", "-n", "3000", "--seed", "3", "--eval-freq", "1500", "--eval-episodes", "10",
              "--final-episodes", "20", "--save-freq", "1500", *FAST, "gamma:0.95", "--no-progress", cwd=cwd)
    assert res.returncode == 0, res.stderr
    return cwd


def test_train_writes_rl_zoo_layout(trained: Path) -> None:
    run = trained / "logs" / "magac" / "cover-3_1"
    for name in ("cover-3.zip", "best_model.zip", "rl_model_1500_steps.zip", "rl_model_3000_steps.zip",
                 "rl_model_1500_steps.time.json", "rl_model_3000_steps.time.json", "evaluations.npz",
                 "monitor.csv", "config.yml", "args.yml", "command.txt", "results.json"):
        assert (run / name).is_file(), name
    assert list(run.glob("tensorboard_1/events.out.tfevents.*")), "no tensorboard events"
    assert not list(run.glob(".*tmp*")), "a temporary file was left behind"
    with np.load(run / "evaluations.npz") as ev:
        assert ev["timesteps"].tolist() == [1500, 3000]
        assert ev["env_steps"].tolist() == [500, 1000]
        assert ev["results"].shape == (2, 10)
    rows = (run / "monitor.csv").read_text().splitlines()
    assert rows[0] == "r,l,t,env_steps" and len(rows) - 1 == 1000 // 25  # every episode of 2 copies
    res = json.loads((run / "results.json").read_text())
    assert res["timesteps"] == 3000 and res["n_episodes"] == 20 and np.isfinite(res["score"])
    if (Path(__file__).parents[1] / ".git").exists():  # a checkout: the commit the run's code came from
        assert re.fullmatch(r"[0-9a-f]{7,40}(\+dirty)?", res["commit"] or ""), res["commit"]
        # uncommitted code is recorded beside the run (a clean checkout, as in CI: no patch)
        assert (run / "source.diff").is_file() == res["commit"].endswith("+dirty")
    assert "sb3-magac train --env cover-3" in (run / "command.txt").read_text()
    assert yaml.safe_load((run / "args.yml").read_text())["seed"] == 3


def _git(cwd: Path, *args: str) -> str:
    return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=cwd, check=True,
                          capture_output=True, text=True).stdout.strip()


def _commit_all(root: Path, message: str) -> str:
    """A new repository at ``root`` with everything under it committed; its short HEAD."""
    for args in (("init", "-q"), ("add", "."), ("commit", "-qm", message)):
        _git(root, *args)
    return _git(root, "rev-parse", "--short", "HEAD")


def test_results_name_the_commit_of_a_checkout_or_of_the_install(tmp_path: Path) -> None:
    """results.json's ``commit``: a checkout's HEAD (``+dirty`` with changes); for a non-editable install,
    pip's PEP 610 record; never the HEAD of an unrelated checkout that a venv happens to lie in."""
    def git(*args: str) -> str:
        return _git(tmp_path, *args)

    for pkg in ("sb3_magac", "venv/site-packages/sb3_magac"):
        (tmp_path / pkg).mkdir(parents=True)
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / ".gitignore").write_text("venv/\n")
    assert checkout_commit(tmp_path) is None  # not a git checkout yet
    git("init", "-q")
    assert checkout_commit(tmp_path) is None  # a checkout that does not track the package
    git("add", ".")
    git("commit", "-qm", "code")
    head = git("rev-parse", "--short", "HEAD")
    assert re.fullmatch(r"[0-9a-f]{7,40}", head) and checkout_commit(tmp_path) == head
    assert checkout_commit(tmp_path / "venv" / "site-packages") is None  # ignored: not this checkout's code
    assert checkout_diff(tmp_path) is None  # clean: nothing to record
    (tmp_path / "sb3_magac" / "__init__.py").write_text("x = 1\n")
    assert checkout_commit(tmp_path) == head + "+dirty"
    (tmp_path / "sb3_magac" / "new.py").write_text("y = 2\n")  # untracked: in the patch as a new file
    patch = checkout_diff(tmp_path)
    assert patch is not None and "+x = 1" in patch and "+y = 2" in patch and "venv" not in patch
    git("stash", "-q", "--include-untracked")  # the patch on the commit restores the dirty tree exactly
    assert checkout_diff(tmp_path) is None
    (tmp_path / "p.diff").write_text(patch)
    git("apply", "p.diff")
    assert (tmp_path / "sb3_magac" / "__init__.py").read_text() == "x = 1\n"
    assert (tmp_path / "sb3_magac" / "new.py").read_text() == "y = 2\n"
    assert installed_commit({"url": tmp_path.as_uri(), "dir_info": {}}) == f"{head}+dirty (from {tmp_path})"
    sha = "0123456789abcdef0123456789abcdef01234567"
    assert installed_commit({"url": "https://github.com/o/r", "vcs_info": {"vcs": "git", "commit_id": sha}}) == sha
    assert installed_commit({"url": "https://example.org/sb3_magac-0.1.0.whl", "archive_info": {}}) is None
    assert installed_commit({"url": (tmp_path / "gone").as_uri(), "dir_info": {}}) is None
    assert installed_commit(None) is None


def test_code_from_two_checkouts_is_recorded_as_both(tmp_path: Path) -> None:
    """A ``PYTHONPATH`` entry holding another checkout's ``sb3_magac`` replaces that folder only: an editable
    install still maps ``sb3_magac.wrappers`` and ``sb3_magac.zoo`` to its own checkout. The record names
    both commits, each with its own ``+dirty``, never the first checkout's alone (session 63 ran that way)."""
    heads = {}
    for name in ("a", "b"):
        for d in DIRS:
            (tmp_path / name / d).mkdir(parents=True)
            (tmp_path / name / d / "__init__.py").write_text(f"# {name}\n")
        heads[name] = _commit_all(tmp_path / name, name)
    a, b, site = tmp_path / "a", tmp_path / "b", tmp_path / "site-packages"
    assert split_checkouts({d: a / d for d in DIRS}) == {a: list(DIRS)}
    installed = {"sb3_magac": site / "sb3_magac", "wrappers": site / "sb3_magac" / "wrappers",
                 "zoo": site / "sb3_magac" / "zoo"}
    assert split_checkouts(installed) == {site: list(DIRS)}
    roots = split_checkouts({"sb3_magac": a / "sb3_magac", "wrappers": b / "wrappers", "zoo": b / "zoo"})
    assert roots == {a: ["sb3_magac"], b: ["wrappers", "zoo"]}
    assert split_commit(roots) == f"{heads['a']} + wrappers, zoo {heads['b']} (from {b})"
    (a / "wrappers" / "__init__.py").write_text("x = 1\n")  # a's own wrappers do not run: still clean
    assert split_commit(roots) == f"{heads['a']} + wrappers, zoo {heads['b']} (from {b})"
    (b / "wrappers" / "__init__.py").write_text("x = 1\n")
    assert split_commit(roots) == f"{heads['a']} + wrappers, zoo {heads['b']}+dirty (from {b})"
    # this process: one checkout or one install, so its record is one commit
    assert len(split_checkouts(running_dirs())) == 1 and " + " not in (source_commit() or "")
    here = running_dirs()
    if here["wrappers"] != here["sb3_magac"].parent / "wrappers":
        return  # not an editable checkout: nothing maps the folders apart
    shutil.copytree(here["sb3_magac"], tmp_path / "c" / "sb3_magac", ignore=shutil.ignore_patterns("__pycache__"))
    head_c = _commit_all(tmp_path / "c", "c")
    (tmp_path / "c" / "sb3_magac" / "local.py").write_text("z = 3\n")  # c's uncommitted code, in the patch
    code = "from sb3_magac.provenance import source_commit, source_diff; print(source_commit()); print(source_diff())"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                         env={**ENV, "PYTHONPATH": str(tmp_path / "c")}, check=True).stdout
    commit, patch = out.split("\n", 1)
    assert commit.startswith(f"{head_c}+dirty + wrappers, zoo "), commit
    assert commit.endswith(f"(from {here['wrappers'].parent})"), commit
    assert patch.startswith(f"# {tmp_path / 'c'}: sb3_magac\n") and "+z = 3" in patch, patch


def test_config_is_the_zoo_entry_plus_overrides(trained: Path) -> None:
    entry, _ = hyperparams_for("magac", "cover-3")
    expected = merge(entry, {"n_timesteps": 3000, "learning_starts": 300, "gamma": 0.95,
                             "policy_kwargs": {"hidden_dim": 32, "net_arch": [32, 32]}})
    config = yaml.safe_load((trained / "logs" / "magac" / "cover-3_1" / "config.yml").read_text())
    assert config == expected
    assert config["policy_kwargs"]["n_graph_layers"] == entry["policy_kwargs"]["n_graph_layers"]  # merged, kept


def test_evaluate_prints_a_score_with_ci(trained: Path) -> None:
    res = cli("evaluate", "--env", "cover-3", "--n-episodes", "20", cwd=trained)
    assert res.returncode == 0, res.stderr
    assert "cover-3.zip on cover-3: score" in res.stdout and "(95% CI, 20 episodes" in res.stdout
    best = cli("evaluate", "--env", "cover-3", "--load-best", "--n-episodes", "10", cwd=trained)
    assert best.returncode == 0 and "best_model.zip" in best.stdout, best.stderr


def test_enjoy_records_a_gif(trained: Path) -> None:
    res = cli("enjoy", "--env", "cover-3", "--record", "x.gif", "--n-episodes", "1", cwd=trained)
    assert res.returncode == 0, res.stderr
    from PIL import Image

    with Image.open(trained / "x.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames > 10  # up to 26: the reset frame and 25 steps
        assert np.asarray(gif.convert("RGB")).std() > 0  # not a blank frame
    rec = cli("record-video", "--env", "cover-3", "--load-checkpoint", "1500", cwd=trained)
    assert rec.returncode == 0, rec.stderr
    assert list((trained / "logs" / "magac" / "cover-3_1" / "videos").glob("*.gif"))


def test_plot_writes_png_and_table(trained: Path) -> None:
    res = cli("plot", "--env", "cover-3", "-o", "fig.png", "--random-episodes", "20", cwd=trained)
    assert res.returncode == 0, res.stderr
    png = trained / "fig.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "| magac |" in (trained / "fig.md").read_text()
    rows = (trained / "fig.csv").read_text().splitlines()
    assert rows[0].startswith("env_id,algo,seeds,score,ci95") and rows[1].startswith("cover-3,magac,1,")


def test_plot_by_default_leaves_a_benchmark_figure_alone(trained: Path) -> None:
    figure = trained / "logs" / "cover-3_curves.png"  # where benchmark -f logs puts its cover-3 figure
    figure.write_bytes(b"the benchmark's figure")
    res = cli("plot", "--env", "cover-3", "--random-episodes", "0", cwd=trained)
    assert res.returncode == 0, res.stderr
    assert figure.read_bytes() == b"the benchmark's figure"
    assert (trained / "logs" / "cover-3_plot.png").read_bytes()[:4] == b"\x89PNG"
    assert "| magac |" in (trained / "logs" / "cover-3_plot.md").read_text()
    figure.unlink()


def test_train_continues_from_a_zip(trained: Path) -> None:
    res = cli("train", "--env", "cover-3", "-i", "logs/magac/cover-3_1/cover-3.zip", "-n", "1500", "--eval-freq",
              "1500", "--eval-episodes", "5", "--final-episodes", "5", "--no-progress", cwd=trained)
    assert res.returncode == 0, res.stderr
    run = sorted((trained / "logs" / "magac").glob("cover-3_*"))[-1]
    assert json.loads((run / "results.json").read_text())["timesteps"] == 4500
    with np.load(run / "evaluations.npz") as ev:  # the rhythm continues: one evaluation at 4500
        assert ev["timesteps"].tolist() == [4500]
    # plot counts the two segments as one seed: the continued run, its curve from the first run's start
    from sb3_magac.plotting import collect

    (only,) = collect(trained / "logs", "cover-3")["magac"]
    assert only.path == run and only.env_steps.tolist() == [500, 1000, 1500]


def test_a_lin_learning_rate_falls_over_the_whole_run_across_a_resume(tmp_path: Path) -> None:
    """rl-zoo's ``learning_rate: lin_<v>`` is ``v * progress_remaining``; continuing a checkpoint with the rest of
    the budget (what ``benchmark`` does after a stop) goes on down the same line instead of starting it again."""
    from sb3_magac.magac import MAGAC

    common = ["--env", "cover-3", "--eval-freq", "-1", "--final-episodes", "5", "--save-freq", "600", "--no-progress",
              *FAST, "learning_rate:lin_0.002", "train_freq:1", "gradient_steps:1"]
    first = cli("train", "-n", "1200", "--seed", "1", *common, cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    run = tmp_path / "logs" / "magac" / "cover-3_1"
    assert yaml.safe_load((run / "config.yml").read_text())["learning_rate"] == "lin_0.002"  # as written

    def lr(path: Path) -> float:
        return MAGAC.load(path, device="cpu").policy.actor_optimizer.param_groups[0]["lr"]

    assert MAGAC.load(run / "cover-3.zip", device="cpu").lr_schedule(0.5) == pytest.approx(0.001)
    assert lr(run / "rl_model_600_steps.zip") == pytest.approx(0.001, rel=0.02)  # half-way: half the rate
    assert lr(run / "cover-3.zip") < 0.002 * 0.02  # the end: all but 0
    again = cli("train", "-i", str(run / "rl_model_600_steps.zip"), "-n", "600", "--seed", "1", *common,
                "--save-freq", "300", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    # 900 of 1200 agent-steps: a quarter of the rate left (a schedule started again would give half)
    assert lr(tmp_path / "logs" / "magac" / "cover-3_2" / "rl_model_900_steps.zip") == pytest.approx(0.0005, rel=0.04)


def test_evaluate_with_the_wrong_algo_names_the_right_one(trained: Path) -> None:
    for algo in ("masac", "sac"):  # SB3's SAC is checked by the same code as the algorithms here
        res = cli("evaluate", "--algo", algo, "--model", "logs/magac/cover-3_1/cover-3.zip", "--n-episodes", "1",
                  cwd=trained, timeout=120)
        assert res.returncode == 2, (res.stdout, res.stderr)
        assert "holds a MAGAC model, not a" in res.stderr and "--algo magac" in res.stderr, res.stderr


def test_evaluate_on_another_n(trained: Path) -> None:
    """Transfer through the CLI: fixed-size observations run at another N; other sizes fail clearly."""
    po = ["--env-kwargs", "num_agent_neighbors:2", "num_landmark_neighbors:3"]
    res = cli("train", "--env", "cover-3", "-n", "600", "--eval-freq", "-1", "--final-episodes", "0", *FAST, *po,
              "--no-progress", "-f", "po", cwd=trained)
    assert res.returncode == 0, res.stderr
    moved = cli("evaluate", "--env", "cover-5", "--train-env", "cover-3", "-f", "po", "--n-episodes", "5",
                cwd=trained)  # the run's env kwargs (config.yml) are used without being repeated
    assert moved.returncode == 0 and "on cover-5: score" in moved.stdout, moved.stderr
    assert "env kwargs of the training run" in moved.stdout and "num_landmark_neighbors': 3" in moved.stdout
    bad = cli("evaluate", "--env", "cover-5", "--train-env", "cover-3", "-f", "po", "--n-episodes", "5",
              "--env-kwargs", "num_agent_neighbors:4", cwd=trained)  # another observation size
    assert bad.returncode == 2 and "num_agent_neighbors" in bad.stderr and len(bad.stderr.splitlines()) == 1
    plain = cli("evaluate", "--env", "cover-5", "--train-env", "cover-3", "--n-episodes", "5", cwd=trained)
    assert plain.returncode == 2 and "num_agent_neighbors" in plain.stderr  # trained on cover-3's full obs


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_every_zoo_entry_builds(algo: str) -> None:
    from sb3_magac.experiment import TrainSpec, build, resolve_config

    assert algo in zoo_algos(), f"zoo/{algo}.yml missing"
    zoo = load_zoo(algo)
    for env_id in ("cover-3", "cover-10", "formation-3", "formation-10", "tag-3v1", "tag-6v2", "default"):
        assert env_id in zoo, f"zoo/{algo}.yml has no {env_id} entry"
    runs = [(env_id, bound) for env_id in zoo for bound in (None, *zoo[env_id].get("budgets", {}))]
    for env_id, bound in runs:  # the entry, and its settings for each shorter budget
        target = "cover-3" if env_id == "default" else env_id
        config = resolve_config(algo, target, {"buffer_size": 1000, **({"n_timesteps": bound} if bound else {})}, {})
        assert unread_reward_kwargs(algo, config) is None, (algo, env_id)  # its reward kwargs reach the update
        model, env = build(TrainSpec(algo=algo, env_id=target), config)
        try:
            assert model.n_envs == env.num_envs == config.get("n_envs", 1) * env.num_agents
            obs = env.reset()
            actions, _ = model.predict(obs)
            assert actions.shape == (env.num_envs, *env.action_space.shape)
        finally:
            env.close()


def test_a_run_takes_the_settings_of_the_smallest_budget_bound_at_or_above_its_budget(tmp_path: Path) -> None:
    """``budgets`` in an entry: a run of n agent-steps takes the settings of the smallest bound >= n, merged
    as -params are; longer runs take the entry; a resumed benchmark segment is judged by its whole budget;
    config.yml records what ran, without ``budgets``."""
    from sb3_magac.experiment import TrainSpec, resolve_config, train_run
    from sb3_magac.hyperparams import ZooError, check_entry, for_budget

    entry = check_entry("magac", {"gamma": 0.9, "policy_kwargs": {"hidden_dim": 64, "net_arch": [64, 64]},
                                  "budgets": {1000: {"gamma": 0.5}, 5000: {"policy_kwargs": {"net_arch": [8]}}}},
                        "test")
    expect = {999: (1000, 0.5, [64, 64]), 1000: (1000, 0.5, [64, 64]), 1001: (5000, 0.9, [8]),
              5000: (5000, 0.9, [8]), 5001: (None, 0.9, [64, 64])}
    for n, (bound, gamma, net_arch) in expect.items():
        got, took = for_budget(entry, n)
        assert (took, got["gamma"], got["policy_kwargs"]) == (bound, gamma, {"hidden_dim": 64, "net_arch": net_arch})
        assert "budgets" not in got
    assert entry["budgets"][1000] == {"gamma": 0.5}  # the entry itself is left as it was
    for budgets, says in ((5, "budgets must be a non-empty mapping"), ({"short": {}}, "budgets key 'short' must be"),
                          ({100: {"n_timesteps": 50}}, r"budgets\[100\] cannot set n_timesteps"),
                          ({100: {"gama": 0.5}}, r"test.budgets\[100\]: unknown key 'gama'"),
                          ({100: [1]}, r"budgets\[100\] must be a mapping")):
        with pytest.raises(ZooError, match=says):
            check_entry("magac", {"budgets": budgets}, "test")
    with pytest.raises(ZooError, match="-params budgets: budgets belongs in a zoo entry"):
        resolve_config("magac", "cover-3", {"budgets": {100: {}}}, {})
    # the shipped tag-6v2 entry of MAGAC-DD: n-step returns and one-layer heads up to 1000 episodes
    short = resolve_config("magac-dd", "tag-6v2", {"n_timesteps": 150_000}, {})
    long = resolve_config("magac-dd", "tag-6v2", {"n_timesteps": 150_001}, {})
    assert (short["n_steps"], short["policy_kwargs"]["net_arch"]) == (3, [128])
    assert ("n_steps" not in long, long["policy_kwargs"]["net_arch"]) == (True, [128, 128])
    resumed = resolve_config("magac-dd", "tag-6v2", {"n_timesteps": 20_000}, {}, budget=750_000)
    assert resumed["policy_kwargs"]["net_arch"] == [128, 128] and "n_steps" not in resumed
    spec = TrainSpec(algo="magac-dd", env_id="tag-6v2", log_folder=tmp_path, eval_freq=0, final_episodes=0,
                     params={"n_timesteps": 600, "learning_starts": 480, "batch_size": 32}, tensorboard_log=None,
                     verbose=0)
    run = train_run(spec)["run_dir"]
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config == {**resolve_config("magac-dd", "tag-6v2", spec.params, {}), "n_timesteps": 600}
    assert config["n_steps"] == 3 and "budgets" not in config
    from sb3_magac import MAGAC

    assert MAGAC.load(run / "tag-6v2.zip").n_steps == 3


DR3 = {"reward": "score+individual", "difference_reward": 3}  # cover-10's entries: the difference reward


@pytest.mark.parametrize("algo, params, env_kwargs, fix, mended", [
    ("masac", {}, DR3, "set global_reward: reward", ({"global_reward": "reward"}, DR3)),
    ("magac", {"global_reward": "team"}, {"difference_reward": 3},
     "set global_reward: reward and reward: score\\+individual", ({"global_reward": "reward"}, DR3)),
    ("sac", {}, {"difference_reward": 3}, "set reward: score\\+individual", ({}, DR3)),
    ("maddpg", {"global_reward": "team"}, {"reward": "individual"}, "set global_reward: reward",
     ({"global_reward": "reward"}, {"reward": "individual"})),
])
def test_a_reward_kwarg_the_update_never_reads_warns(algo: str, params: dict, env_kwargs: dict, fix: str,
                                                      mended: tuple[dict, dict]) -> None:
    """A reward kwarg (or shaping term) that the algorithm's update cannot see would leave the run learning
    what it learns without it (MASAC on cover-10, session 37: -933.00 both ways): a warning names the fix,
    and the fix silences it."""
    import warnings

    from sb3_magac.experiment import resolve_config

    with pytest.warns(UserWarning, match=f"{algo} on cover-3: .*{fix}"):
        resolve_config(algo, "cover-3", params, env_kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        resolve_config(algo, "cover-3", *mended)


def test_zoo_values_are_checked_before_a_run() -> None:
    """YAML has no tuples: ``train_freq: [4, step]`` reaches SB3 as ``(4, "step")``; a bad value names its key."""
    from sb3_magac.hyperparams import ZooError, check_entry, split_entry

    entry = check_entry("magac", {"train_freq": [4, "step"]}, "-params")
    assert split_entry("magac", entry)[1]["train_freq"] == (4, "step")
    for bad in ([0, "step"], [4, "steps"], "often"):
        with pytest.raises(ZooError, match="train_freq must be a number of steps >= 1 or \\[N, step\\]"):
            check_entry("magac", {"train_freq": bad}, "-params")
    # values SB3 would take and then fail on mid-run (or learn nothing with) are refused before a run starts
    for key, bad, says in (("gamma", 1.5, "between 0.0 and 1.0"), ("batch_size", 0, ">= 1"), ("tau", -0.1, "between"),
                           ("learning_starts", -5, ">= 0")):
        with pytest.raises(ZooError, match=f"-params: {key}={bad!r} is out of range: it must be {says}"):
            check_entry("magac", {key: bad}, "-params")
    with pytest.raises(ZooError, match="ent_coef='auto_abc': give a number, 'auto' or 'auto_<initial value>'"):
        check_entry("magac", {"ent_coef": "auto_abc"}, "-params")
    assert check_entry("magac", {"ent_coef": "auto_0.1", "gamma": 1.0, "learning_starts": 0}, "-params")
    from sb3_magac import MAGAC

    for policy_kwargs, says in (({"hidden_dim": 0}, "hidden_dim must be >= 1, got 0"),  # before any network
                                ({"net_arch": [64, "wide"]}, "net_arch is a list of hidden-layer widths")):
        with pytest.raises((TypeError, ValueError), match=says):
            MAGAC("GraphPolicy", "cover-3", policy_kwargs=policy_kwargs)
    from gymnasium import spaces

    from sb3_magac import GraphPolicy

    box = spaces.Box(-1, 1, (4,))  # a policy built by hand (no algorithm's check) says so where its layers are
    with pytest.raises(ValueError, match="layer sizes must be whole numbers >= 1, got .*: check policy_kwargs"):
        GraphPolicy(box, box, lambda _: 1e-3, hidden_dim=0)
    with pytest.raises(ValueError, match="unknown aggregation 'foo'"):  # even where no graph layer would use it
        MAGAC("GraphPolicy", "cover-3", policy_kwargs={"n_graph_layers": 0, "aggregation": "foo"})


def test_the_cli_says_its_warning_in_one_line(tmp_path: Path) -> None:
    res = cli("train", "--algo", "sac", "--env", "cover-3", "-n", "200", "--final-episodes", "1", "--eval-freq", "0",
              "--no-progress", "--env-kwargs", "difference_reward:3", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    warned = [x for x in res.stderr.splitlines() if "difference_reward" in x]
    assert warned == [x for x in warned if x.startswith("sb3-magac: warning: sac on cover-3: ")] and len(warned) == 1
    assert "resolve_config(" not in res.stderr  # not Python's format, with the source line under it


# MAGAC-DD's tag entries are tuned on their own (sessions 16-18, zoo/magac-dd.yml): w2 held at 1, the
# individual reward, the actor on its own encoder; plain MAGAC's actor follows the graph critic there.
TUNED_DD_ENTRIES = ("tag-3v1", "tag-6v2")


def test_magac_dd_entries_are_magacs_plus_the_dual_critic() -> None:
    """MAGAC-DD is the paper's ablation: on every env id but the tag ids its entry is MAGAC's with the dual
    critic on; on the tag ids it is its own, an actor that follows the local critic alone (decay 1)."""
    magac, dd = load_zoo("magac"), load_zoo("magac-dd")
    assert set(magac) == set(dd)
    for env_id in magac:
        a, b = hyperparams_for("magac", env_id)[0], hyperparams_for("magac-dd", env_id)[0]
        decay = b.pop("decay")
        assert b.pop("dual_critic") is True and 0 < decay <= 1, env_id
        if env_id in TUNED_DD_ENTRIES:
            assert decay == 1.0, env_id
        else:
            assert a == b, env_id


@pytest.mark.parametrize(("args", "message"), [
    (["train", "--algo", "nope"], "unknown algo 'nope'; use one of"),
    (["train", "--env", "cover"], "unknown env id 'cover'"),
    (["train", "-params", "gama:0.9"], "unknown key 'gama' for magac; valid keys:"),
    (["train", "-params", "batch_size:lots"], "batch_size='lots' has the wrong type (str)"),
    (["train", "-params", "learning_rate:lin_fast"], "learning_rate='lin_fast' is neither a number nor a schedule"),
    (["train", "-params", "learning_rate:1e-3"], "YAML reads an exponent without a dot as text; write 0.001"),
    (["train", "-params", "policy_kwargs:{hiden: 3}"],
     "unknown policy_kwargs key 'hiden' for GraphPolicy; did you mean 'hidden_dim'"),
    (["train", "--env-kwargs", "colour:1"], "unknown kwarg(s) ['colour'] for env 'cover-3'"),
    (["train", "-i", "missing.zip"], "-i: model file missing.zip not found"),
    (["evaluate", "--model", "missing.zip"], "model file missing.zip not found"),
    (["evaluate", "--env", "cover-3"], "no runs of magac on cover-3"),
    (["evaluate", "--model", "bad.zip"], "bad.zip is not a model zip"),
    (["enjoy", "--model", "bad.zip", "--record", "x.avi"], "bad.zip is not a model zip"),
    (["tune", "--sampler", "grid", "-n", "10"], "unknown sampler 'grid'"),
    (["plot", "--env", "cover-3"], "no finished runs for cover-3"),
    (["train", "--n-envs", "two"], "argument --n-envs: expected a whole number >= 1, got 'two'"),
    (["train", "--n-envs", "0"], "argument --n-envs: expected a whole number >= 1, got '0'"),
    (["train", "-n", "0"], "argument -n/--n-timesteps: expected agent-steps >= 1, got '0'"),
    (["train", "-f", "bad.zip"], "argument -f/--log-folder: bad.zip is a file, not a folder"),
    (["plot", "-f", "logs", "bad.zip"], "argument -f/--log-folder: bad.zip is a file, not a folder"),
    (["train", "-params", "train_freq:[1, episode]"], "training every N episodes needs a VecEnv of one slot"),
    (["tune", "--env", "cover3", "-n", "10"], "unknown env id 'cover3'"),
    (["tune", "--algo", "maac", "-n", "10"], "no tuning sampler for 'maac'; algorithms with one: magac"),
    (["benchmark", "--algos", "magac", "--envs", "cover3", "--budget", "1", "-f", "logs"], "unknown env id 'cover3'"),
    (["benchmark", "--transfer", "--algos", "sac", "-f", "logs"], "--transfer trains and transfers MAGAC only"),
    (["enjoy", "--model", "bad.zip", "--render"], "--render opens a window and this session has no display"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, args: list[str], message: str) -> None:
    (tmp_path / "bad.zip").write_bytes(b"not a zip")
    res = cli(*args, cwd=tmp_path, timeout=120)
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert message in lines[0], lines[0]
    assert not (tmp_path / "logs").exists(), list((tmp_path / "logs").rglob("*"))  # nothing made: no run, no study


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["ctrl-c", "kill"])
def test_ctrl_c_or_kill_saves_the_model(tmp_path: Path, signum: int, status: int) -> None:
    # a shell without job control starts background jobs with SIGINT ignored; give the child the default
    proc = subprocess.Popen([str(SCRIPT), "train", "--env", "cover-3", "-n", "1000000", "--eval-freq", "-1",
                             "--no-progress", *FAST], cwd=tmp_path, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    monitor = tmp_path / "logs" / "magac" / "cover-3_1" / "monitor.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not monitor.is_file() or len(monitor.read_text().splitlines()) < 30):
        time.sleep(0.5)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err
    zip_path = monitor.with_name("cover-3.zip")
    assert zipfile.is_zipfile(zip_path) and "interrupted: model saved to" in err
    from sb3_magac import MAGAC

    model = MAGAC.load(zip_path)
    assert model.num_timesteps >= 29 * 25 * 3  # 29 episodes of 25 env steps, 3 agents
    assert json.loads(monitor.with_name("results.json").read_text())["interrupted"] is True


def test_a_stop_signal_during_a_save_waits_for_the_save() -> None:
    code = """
import os, signal
from sb3_magac.stopping import Stopped, held, stop_signals
with stop_signals():
    try:
        with held():
            os.kill(os.getpid(), signal.SIGTERM)
            print("saved", flush=True)
        print("not reached", flush=True)
    except Stopped as err:
        print("stopped", err.signum, flush=True)
        os.kill(os.getpid(), signal.SIGINT)  # a second signal while stopping: ignored, with a message
        print("still here", flush=True)
print(signal.getsignal(signal.SIGTERM) is signal.SIG_DFL)
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.default_int_handler))
    assert res.stdout.split() == ["saved", "stopped", "15", "still", "here", "True"], res.stderr
    assert "SIGINT ignored: stopping" in res.stderr


def test_atomic_write_keeps_the_old_file_when_interrupted(tmp_path: Path) -> None:
    from sb3_magac.runs import atomic_write

    target = tmp_path / "model.zip"
    target.write_bytes(b"good")

    def half_written(path: Path) -> None:
        path.write_bytes(b"trunc")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, half_written)
    assert target.read_bytes() == b"good" and [p.name for p in tmp_path.iterdir()] == ["model.zip"]


# ------------------------------------------------------------------------------------------- shared tuning

TUNE = ["tune", "--env", "cover-3", "-n", "600", "--n-trials", "2", "--n-evaluations", "2", "--eval-episodes", "5",
        "--n-startup-trials", "2", "-params", "learning_starts:100", "policy_kwargs:{hidden_dim: 16, net_arch: [16]}"]


def _two_workers(tmp_path: Path, storage: list[str]) -> None:
    procs = [subprocess.Popen([str(SCRIPT), *TUNE, "--seed", str(i), *storage, "--study-name", "shared"],
                              cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for i in range(2)]
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        assert "study shared on" in out


def _check_study(url: str) -> None:
    import optuna

    study = optuna.load_study(study_name="shared", storage=url)
    trials = study.get_trials(deepcopy=False)
    assert len(trials) == 4  # 2 workers x 2 trials: none lost, none duplicated
    assert sorted(t.number for t in trials) == [0, 1, 2, 3]
    assert all(t.state.name in ("COMPLETE", "PRUNED") for t in trials), [t.state for t in trials]
    assert len({t.user_attrs["worker"] for t in trials}) == 2  # both workers took trials


def test_tune_two_processes_share_the_sqlite_default(tmp_path: Path) -> None:
    _two_workers(tmp_path, [])
    db = tmp_path / "logs" / "tune.db"
    assert db.is_file()
    _check_study(f"sqlite:///{db}")
    study_dir = tmp_path / "logs" / "magac" / "tune_shared"
    assert len((study_dir / "trials.csv").read_text().splitlines()) == 5
    best = yaml.safe_load((study_dir / "best.yml").read_text())
    assert set(best) == {"cover-3"} and best["cover-3"]["n_timesteps"] == 600
    assert (study_dir / "best.yml").read_text().startswith("# magac on cover-3: best of")
    # a later tune of the study with another budget is refused (its trials would be ranked with these), and
    # adds nothing; best.yml still names the command of the best trial
    later = [*TUNE, "--study-name", "shared"]
    later[later.index("600")] = "60"
    res = cli(*later, "--n-trials", "0", cwd=tmp_path)
    assert res.returncode == 2 and "was run with other settings (params:" in res.stderr, res.stderr
    assert "--study-name shared" in (study_dir / "best.yml").read_text().splitlines()[1]
    assert " -n 600 " in (study_dir / "best.yml").read_text().splitlines()[1]
    assert len((study_dir / "trials.csv").read_text().splitlines()) == 5


def _postgres_url() -> str | None:
    url = os.environ.get("SB3_MAGAC_TEST_POSTGRES")
    if url:
        return url
    if os.environ.get("SB3_MAGAC_REQUIRE_POSTGRES"):
        pytest.fail("SB3_MAGAC_REQUIRE_POSTGRES is set but SB3_MAGAC_TEST_POSTGRES (a server URL) is not")
    return None


def test_tune_two_processes_share_a_postgres_study(tmp_path: Path) -> None:
    url = _postgres_url()
    if url is None:
        pytest.skip("no PostgreSQL server: run .ci/postgres.sh and set SB3_MAGAC_TEST_POSTGRES to its URL")
    psycopg = pytest.importorskip("psycopg")
    name = f"sb3magac_test_{os.getpid()}_{int(time.time())}"
    admin = psycopg.connect(url, autocommit=True)
    admin.execute(f"CREATE DATABASE {name}")
    db_url = url.rsplit("/", 1)[0] + f"/{name}"
    try:
        _two_workers(tmp_path, ["--storage", db_url])
        _check_study(db_url)
        assert not (tmp_path / "logs" / "tune.db").exists()
    finally:
        admin.execute(f"DROP DATABASE IF EXISTS {name} WITH (FORCE)")
        admin.close()


def test_console_script_and_module_agree(tmp_path: Path) -> None:
    a = cli("--help", cwd=tmp_path)
    b = subprocess.run([sys.executable, "-m", "sb3_magac", "--help"], cwd=tmp_path, env=ENV, capture_output=True,
                       text=True)
    assert a.returncode == b.returncode == 0 and a.stdout == b.stdout
    for verb in ("train", "evaluate", "enjoy", "record-video", "plot", "tune"):
        assert verb in a.stdout
    assert "sb3-magac (also python -m sb3_magac)" in a.stdout and "``" not in a.stdout  # no RST quotes in --help
    assert shutil.which("sb3-magac", path=str(SCRIPT.parent))


def test_every_option_of_every_verb_says_what_it_is() -> None:
    import argparse

    from sb3_magac.cli import build_parser

    verbs = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)).choices
    assert {"train", "evaluate", "enjoy", "record-video", "plot", "tune", "benchmark", "demo"} <= set(verbs)
    silent = {name: [a.option_strings[-1] for a in parser._actions if a.option_strings and not a.help]
              for name, parser in verbs.items()}
    assert not any(silent.values()), f"options without a help text: {silent}"
