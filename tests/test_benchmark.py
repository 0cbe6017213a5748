"""``sb3-magac benchmark``: a shared queue of runs, each done exactly once, resumable; Table 2 and figures."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from sb3_magac.runs import checkpoint_wall_time

SCRIPT = Path(sys.executable).with_name("sb3-magac")
ENV = {**os.environ, "SDL_VIDEODRIVER": "dummy", "PYTHONUNBUFFERED": "1"}

ALGOS = ["magac", "masac"]


def bench(cwd: Path, *extra: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([str(SCRIPT), "benchmark", "--envs", "cover-3", "--seeds", "0", "1", "--eval-episodes", "10",
                           "--curve-evals", "2", "--curve-episodes", "5", "--checkpoints", "2", "-f", "bm", *extra],
                          cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout)


def _trials(cwd: Path) -> list:
    import optuna

    return optuna.load_study(study_name="benchmark", storage=f"sqlite:///{cwd / 'bm' / 'tune.db'}").get_trials()


def test_tiny_grid_two_workers_each_run_once(tmp_path: Path) -> None:
    res = bench(tmp_path, "--algos", *ALGOS, "--budget", "12", "--workers", "2")
    assert res.returncode == 0, res.stderr
    trials = _trials(tmp_path)
    runs = [t.user_attrs["run"] for t in trials if t.state.name == "COMPLETE"]
    assert sorted(runs) == sorted(f"{a}|cover-3|{s}" for a in ALGOS for s in (0, 1))  # each exactly once
    assert all(t.state.name == "COMPLETE" or t.user_attrs.get("empty") for t in trials)
    for algo in ALGOS:
        for seed in (0, 1):
            info = json.loads((tmp_path / "bm" / algo / f"cover-3_{seed + 1}" / "results.json").read_text())
            assert info["env_steps"] == 12 * 25 and info["n_episodes"] == 10 and info["seed"] == seed
    table = (tmp_path / "bm" / "benchmark.md").read_text()
    assert all(f"| cover-3 | {a} |" in table for a in ALGOS) and "(episodes)" not in table  # 2 seeds: CI over seeds
    assert "other settings" not in res.stderr  # each run recorded what the zoo gives its grid point
    csv_rows = (tmp_path / "bm" / "benchmark.csv").read_text().splitlines()
    assert csv_rows[0].startswith("env_id,algo,score,ci95,seeds") and len(csv_rows) == 1 + len(ALGOS)
    assert all(row.endswith(",seeds") for row in csv_rows[1:])
    assert (tmp_path / "bm" / "cover-3_curves.png").read_bytes()[:4] == b"\x89PNG"

    before = {p: p.stat().st_mtime for p in (tmp_path / "bm").glob("*/cover-3_*/results.json")}
    again = bench(tmp_path, "--algos", *ALGOS, "--budget", "12")
    assert again.returncode == 0, again.stderr
    assert "0 runs queued now, 0 trained by this worker" in again.stdout
    assert len(_trials(tmp_path)) == len(trials)
    assert {p: p.stat().st_mtime for p in before} == before  # nothing trained again

    grown = ["--algos", *ALGOS, "sac", "--budget", "12"]  # the grid grows: only the new runs
    table_time = (tmp_path / "bm" / "benchmark.md").stat().st_mtime
    queued = bench(tmp_path, *grown, "--workers", "0")  # queue only, for workers elsewhere
    assert queued.returncode == 0, queued.stderr
    assert "2 runs queued now, 0 trained by this worker" in queued.stdout and "table:" not in queued.stdout
    assert (tmp_path / "bm" / "benchmark.md").stat().st_mtime == table_time  # the table is left alone
    assert not list((tmp_path / "bm").glob("sac/*/results.json"))
    one = bench(tmp_path, *grown, "--worker", "--max-runs", "1")  # stops after one run, between runs
    assert one.returncode == 0, one.stderr
    assert "benchmark worker on sqlite:" in one.stdout and ": 1 trained by this worker" in one.stdout
    assert "queued now" not in one.stdout
    assert len(list((tmp_path / "bm").glob("sac/cover-3_*/results.json"))) == 1
    more = bench(tmp_path, *grown, "--worker")
    assert more.returncode == 0, more.stderr
    assert ": 1 trained by this worker" in more.stdout and "failed" not in more.stdout
    assert {p: p.stat().st_mtime for p in before} == before
    assert len(list((tmp_path / "bm").glob("sac/cover-3_*/results.json"))) == 2
    report = bench(tmp_path, *grown, "--report")
    assert report.returncode == 0, report.stderr
    assert "| cover-3 | sac |" in (tmp_path / "bm" / "benchmark.md").read_text()

    # the log folder carried to another machine without its models, replay buffers and queue (as this repo's
    # .gitignore keeps benchmark folders under docs/benchmark): a fresh queue, every run found finished
    shutil.copytree(tmp_path / "bm", tmp_path / "other" / "bm", ignore=shutil.ignore_patterns("*.zip", "*.pkl", "*.db"))
    moved = bench(tmp_path / "other", *grown)
    assert moved.returncode == 0, moved.stderr
    assert "6 runs queued now, 0 trained by this worker, 6 found finished" in moved.stdout
    assert "training" not in moved.stdout
    assert moved.stdout.count("| cover-3 |") == 3 and "cover-3_curves.png" in moved.stdout
    assert {p: p.stat().st_mtime for p in (tmp_path / "other" / "bm").glob("*/cover-3_*/results.json")} == {
        tmp_path / "other" / p.relative_to(tmp_path): p.stat().st_mtime
        for p in (tmp_path / "bm").glob("*/cover-3_*/results.json")}  # copied, never rewritten


def test_withdraw_takes_queued_runs_off_the_queue_until_queued_again(tmp_path: Path) -> None:
    from sb3_magac.benchmark import BenchmarkSpec, enqueue, open_queue, work

    queued = bench(tmp_path, "--algos", *ALGOS, "--budget", "12", "--workers", "0")
    assert queued.returncode == 0 and "4 runs queued now" in queued.stdout, queued.stderr
    out = bench(tmp_path, "--algos", *ALGOS, "--budget", "12", "--withdraw", "--seeds", "1")  # the last --seeds wins
    assert out.returncode == 0, out.stderr
    assert "2 queued runs withdrawn" in out.stdout and "withdrawn: magac|cover-3|1" in out.stdout
    states = {t.user_attrs["run"]: (t.state.name, t.user_attrs.get("withdrawn")) for t in _trials(tmp_path)}
    assert states == {"magac|cover-3|0": ("WAITING", None), "masac|cover-3|0": ("WAITING", None),
                      "magac|cover-3|1": ("FAIL", True), "masac|cover-3|1": ("FAIL", True)}

    spec = BenchmarkSpec(algos=ALGOS, envs=["cover-3"], seeds=[0], episodes=12, log_folder=tmp_path / "bm")
    storage, study = open_queue(spec)
    for trial in study.get_trials(deepcopy=False):  # as if a worker popped them while they were withdrawn
        if trial.state.name == "WAITING":
            study._storage.set_trial_user_attr(trial._trial_id, "withdrawn", True)
    assert work(spec, study, poll=0.1) == (0, 0, 0)  # both popped and skipped: neither trained nor found
    assert not list((tmp_path / "bm").glob("*/cover-3_*")) and not (tmp_path / "bm" / "benchmark.md").exists()
    assert sorted(t.state.name for t in study.get_trials()) == ["FAIL", "FAIL", "PRUNED", "PRUNED"]
    assert enqueue(study, BenchmarkSpec(algos=ALGOS, envs=["cover-3"], seeds=[1])) == 2  # queued again
    again = bench(tmp_path, "--algos", *ALGOS, "--budget", "12", "--withdraw")
    assert "2 queued runs withdrawn" in again.stdout, again.stderr  # seed 0's pruned runs are not queued


def test_a_worker_with_other_run_settings_than_the_queue_is_refused(tmp_path: Path) -> None:
    """The queue stores its budget and env kwargs: a worker (or a second grid) with others runs nothing."""
    queued = bench(tmp_path, "--algos", *ALGOS, "--budget", "12", "--workers", "0", "--env-kwargs", "reward:individual")
    assert queued.returncode == 0 and "4 runs queued now" in queued.stdout, queued.stderr
    for flags, says in [(["--budget", "12"], "env_kwargs: queued {'reward': 'individual'}, here {}"),
                        (["--budget", "20", "--env-kwargs", "reward:individual"], "episodes: queued 12, here 20")]:
        out = bench(tmp_path, "--algos", *ALGOS, "--worker", *flags)
        assert out.returncode == 2, (out.stdout, out.stderr)
        assert "was queued with other run settings" in out.stderr and says in out.stderr, out.stderr
        assert "put a new grid in another -f" in out.stderr
    assert sorted(t.state.name for t in _trials(tmp_path)) == ["WAITING"] * 4  # nothing taken, nothing run
    assert not list((tmp_path / "bm").glob("*/cover-3_*"))
    # a new queue for the same folder with other settings would take its run folders as its own: refused too
    other = bench(tmp_path, "--algos", *ALGOS, "--budget", "20", "--workers", "0", "--study-name", "variant")
    assert other.returncode == 2 and "the runs under bm were made with other run settings" in other.stderr, other.stderr
    assert "episodes: there 12, here 20" in other.stderr and "another -f" in other.stderr


def test_no_grid_flags_beside_a_queue_are_refused_until_the_grid_is_named(tmp_path: Path, capsys) -> None:
    """``benchmark`` with no --algos / --envs / --seeds means the default grid (54 runs): beside a queue with
    waiting runs that is a slip for ``--worker`` (session 60), so it queues nothing and names both fixes; once
    the queue holds the default grid, the bare command (to resume it) is not refused."""
    from sb3_magac.cli import main

    queued = bench(tmp_path, "--algos", *ALGOS, "--budget", "12", "--workers", "0")
    assert queued.returncode == 0 and "4 runs queued now" in queued.stdout, queued.stderr
    settings = ["--budget", "12", "--eval-episodes", "10", "--curve-evals", "2", "--curve-episodes", "5",
                "--checkpoints", "2", "-f", str(tmp_path / "bm"), "--workers", "0"]
    assert main(["benchmark", *settings]) == 2
    err = capsys.readouterr().err
    assert "would queue 50 runs of the default grid beside the 4 waiting or running runs" in err, err
    assert "(magac|cover-3|0, magac|cover-3|1, masac|cover-3|0, ...)" in err and "nothing was queued" in err
    assert f"sb3-magac benchmark -f {tmp_path / 'bm'} --worker" in err
    assert sorted(t.user_attrs["run"] for t in _trials(tmp_path)) == sorted(
        f"{a}|cover-3|{s}" for a in ALGOS for s in (0, 1))  # the queue as it was
    named = err.split("name it: ")[1].split()
    assert named[:2] == ["--algos", "magac"] and "--seeds" in named
    assert main(["benchmark", *named, *settings]) == 0  # the default grid, named: queued beside the other runs
    assert "50 runs queued now" in capsys.readouterr().out
    assert main(["benchmark", *settings]) == 0  # the bare command again: the default grid is all queued
    assert "0 runs queued now" in capsys.readouterr().out and len(_trials(tmp_path)) == 54


def test_worker_children_never_start_workers_of_their_own() -> None:
    from sb3_magac.commands import worker_args

    for spelled in (["--workers", "2"], ["--workers=2"]):
        assert worker_args(["benchmark", *spelled, "--budget", "4", "-f", "b"]) == [
            "benchmark", "--budget", "4", "-f", "b", "--worker"]


def test_params_override_every_run_and_belong_to_the_queues_run_settings(tmp_path: Path) -> None:
    """``-params`` is checked against every algorithm of the grid before anything is queued, reaches each run's
    config.yml, and a queue made with other overrides refuses the command."""
    bad = bench(tmp_path, "--algos", "magac", "sac", "--budget", "12", "-params", "dual_critic:true")
    assert bad.returncode == 2 and "unknown key 'dual_critic' for sac" in bad.stderr, bad.stderr  # MAGAC's, not SAC's
    wide = bench(tmp_path, "--algos", "magac", "sac", "--budget", "12", "-params", "policy_kwargs:{hidden_dim: 64}")
    assert wide.returncode == 2 and "unknown policy_kwargs key 'hidden_dim' for SACPolicy" in wide.stderr, wide.stderr
    own = bench(tmp_path, "--algos", "magac", "--budget", "12", "-params", "n_timesteps:900")
    assert own.returncode == 2 and "use --budget" in own.stderr, own.stderr
    assert not (tmp_path / "bm").exists()  # nothing queued, no folder
    ok = bench(tmp_path, "--algos", "magac", "--seeds", "0", "--budget", "12", "-params", "gamma:0.9",
               "learning_rate:lin_0.002")
    assert ok.returncode == 0, ok.stderr
    config = yaml.safe_load((tmp_path / "bm" / "magac" / "cover-3_1" / "config.yml").read_text())
    assert (config["gamma"], config["learning_rate"], config["n_timesteps"]) == (0.9, "lin_0.002", 12 * 25 * 3)
    plain = bench(tmp_path, "--algos", "magac", "--seeds", "0", "--budget", "12")
    assert plain.returncode == 2, plain.stderr
    assert "params: queued {'gamma': 0.9, 'learning_rate': 'lin_0.002'}, here {}" in plain.stderr


def test_a_queue_stored_before_params_existed_is_one_without_params(tmp_path: Path) -> None:
    from sb3_magac.benchmark import BenchmarkSpec, check_run_settings, open_queue, run_settings

    spec = BenchmarkSpec(algos=["magac"], envs=["cover-3"], seeds=[0], log_folder=tmp_path)
    _, study = open_queue(spec)
    study.set_user_attr("run_settings", {k: v for k, v in run_settings(spec).items() if k != "params"})
    check_run_settings(study, spec)  # the folders benchmarked before -params go on as they were
    with pytest.raises(ValueError, match=r"params: queued \{\}, here \{'gamma': 0.9\}"):
        check_run_settings(study, BenchmarkSpec(**{**vars(spec), "params": {"gamma": 0.9}}))


def test_withdraw_also_takes_the_run_of_a_dead_worker(tmp_path: Path) -> None:
    from sb3_magac.benchmark import BenchmarkSpec, enqueue, open_queue, withdraw

    spec = BenchmarkSpec(algos=["magac"], envs=["cover-3"], seeds=[0, 1], log_folder=tmp_path, heartbeat=1)
    _, study = open_queue(spec)
    assert enqueue(study, spec) == 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # optuna: heartbeats are meant for optimize (here: a worker, by hand)
        trial = study.ask()  # a worker took seed 0, beat once and died
    study._storage.record_heartbeat(trial._trial_id)
    time.sleep(6)
    assert withdraw(study, spec) == (["magac|cover-3|0", "magac|cover-3|1"], [])
    assert sorted(t.state.name for t in study.get_trials()) == ["FAIL", "FAIL", "FAIL"]  # dead, withdrawn x2


def test_runs_with_a_checkpoint_are_queued_ahead_of_untouched_ones(tmp_path: Path) -> None:
    """A stopped run goes back at the end of the queue; the next ``benchmark`` moves it (most advanced first)
    ahead of the runs not started, so a restart finishes half-done seeds before it begins new ones."""
    from sb3_magac.benchmark import BenchmarkSpec, enqueue, open_queue, parse_key, resume_first, run_dir

    spec = BenchmarkSpec(algos=ALGOS, envs=["cover-3"], seeds=[0, 1], log_folder=tmp_path)
    _, study = open_queue(spec)
    assert enqueue(study, spec) == 4

    def waiting() -> list[str]:
        return [t.user_attrs["run"] for t in study.get_trials() if t.state.name == "WAITING"]  # the pop order

    assert resume_first(study, spec) == [] and len(study.get_trials()) == 4  # no checkpoint: left as queued
    for key, steps in [("masac|cover-3|1", 300), ("magac|cover-3|1", 600)]:
        run = run_dir(spec, *parse_key(key))
        run.mkdir(parents=True)
        (run / f"rl_model_{steps}_steps.zip").touch()
    assert resume_first(study, spec) == ["magac|cover-3|1", "masac|cover-3|1"]
    assert waiting() == ["magac|cover-3|1", "masac|cover-3|1", "magac|cover-3|0", "masac|cover-3|0"]
    assert sorted(t.state.name for t in study.get_trials()) == ["FAIL"] * 4 + ["WAITING"] * 4  # withdrawn, re-queued
    assert resume_first(study, spec) == [] and len(study.get_trials()) == 8  # in order now: untouched


def test_a_killed_worker_is_resumed_from_its_checkpoint(tmp_path: Path) -> None:
    args = ["benchmark", "--algos", "magac", "--envs", "cover-3", "--seeds", "0", "--budget", "40",
            "--eval-episodes", "10", "--curve-evals", "4", "--curve-episodes", "5", "--checkpoints", "4", "-f", "bm",
            "--heartbeat", "1"]
    proc = subprocess.Popen([str(SCRIPT), *args], cwd=tmp_path, env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    run = tmp_path / "bm" / "magac" / "cover-3_1"
    deadline = time.time() + 300
    while time.time() < deadline and not list(run.glob("rl_model_*_steps.zip")):
        time.sleep(0.2)
    time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGKILL)  # no clean-up at all: the trial stays RUNNING
    proc.wait()
    ckpt = sorted(run.glob("rl_model_*_steps.zip"))
    assert ckpt and not (run / "results.json").exists()
    killed_at = int(ckpt[-1].name.split("_")[2])
    assert checkpoint_wall_time(ckpt[-1]) > 0  # the killed segment's training time, up to its checkpoint
    record = ckpt[-1].with_suffix(".time.json")
    record.write_text(json.dumps({"wall_time_s": 1e4}))  # a long first segment, to see it counted
    evals_before = np.load(run / "evaluations.npz")["timesteps"].tolist()

    t0 = time.time()
    res = subprocess.run([str(SCRIPT), *args], cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=600)
    resumed_for = time.time() - t0
    assert res.returncode == 0, res.stderr
    info = json.loads((run / "results.json").read_text())
    assert 1e4 < info["wall_time_s"] < 1e4 + resumed_for  # the wall time counts both segments
    assert info["timesteps"] == 40 * 25 * 3  # the whole budget, not the budget again after the checkpoint
    assert yaml.safe_load((run / "config.yml").read_text())["n_timesteps"] == 40 * 25 * 3  # and what it records
    timesteps = np.load(run / "evaluations.npz")["timesteps"].tolist()
    assert timesteps[:len(evals_before)] == evals_before and timesteps[-1] == 40 * 25 * 3
    assert killed_at < 40 * 25 * 3
    trials = _trials(tmp_path)
    states = sorted(t.state.name for t in trials if "run" in t.user_attrs)
    assert states == ["COMPLETE", "FAIL"]  # the dead worker's trial failed, its retry completed: one result
    row = next(r for r in (tmp_path / "bm" / "benchmark.md").read_text().splitlines() if "| cover-3 | magac |" in r)
    assert f"± {info['score_ci']:.2f} (episodes) | 1 |" in row  # one seed: its episodes' CI, said so
    assert "other settings" not in res.stderr  # a resumed run records the settings a fresh one would


def test_a_stopped_benchmark_saves_its_runs_at_the_stop_and_queues_them_again(tmp_path: Path) -> None:
    """``kill`` (SIGTERM) to the benchmark process only: it stops its worker subprocess too, each worker
    saves a checkpoint of the stop and puts its run back on the queue; the next invocation goes on from
    those checkpoints, not from the periodic ones before them."""
    # 32 episodes: the zoo's learning_starts (1000 agent-steps, 13 episodes) come in a blink, the rest trains
    # for seconds, so the worker subprocess (seconds of imports behind) is mid-run too at the stop
    total = 32 * 25 * 3
    args = ["benchmark", "--algos", "magac", "--envs", "cover-3", "--seeds", "0", "1", "--budget", "32",
            "--eval-episodes", "10", "--curve-evals", "2", "--curve-episodes", "5", "--checkpoints", "2", "-f", "bm"]
    proc = subprocess.Popen([str(SCRIPT), *args, "--workers", "2"], cwd=tmp_path, env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    runs = [tmp_path / "bm" / "magac" / f"cover-3_{seed + 1}" for seed in (0, 1)]

    def episodes(run: Path) -> int:
        monitor = run / "monitor.csv"
        return len(monitor.read_text().splitlines()) - 1 if monitor.is_file() else 0

    deadline = time.time() + 300
    while time.time() < deadline and min(episodes(r) for r in runs) < 17:  # past the first checkpoint (1200)
        time.sleep(0.2)
    seen = [episodes(r) for r in runs]
    proc.send_signal(signal.SIGTERM)  # the parent only, not its process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "Traceback" not in err, err  # optuna's one-line warning of the stopped trial, not its traceback
    stopped_at = []
    for run, n in zip(runs, seen):
        ckpt = sorted(run.glob("rl_model_*_steps.zip"))
        assert len(ckpt) == 1, ckpt  # keep 1: the stop's, which replaced the periodic one
        stopped_at.append(int(ckpt[0].name.split("_")[2]))
        assert n * 25 * 3 <= stopped_at[-1] < total
        assert (run / f"replay_buffer_{stopped_at[-1]}_steps.pkl").is_file()
        assert json.loads((run / "results.json").read_text())["interrupted"] is True
    queued = sorted((t.user_attrs["run"], t.state.name) for t in _trials(tmp_path) if "run" in t.user_attrs)
    assert queued == [(k, state) for k in ("magac|cover-3|0", "magac|cover-3|1") for state in ("FAIL", "WAITING")]

    res = subprocess.run([str(SCRIPT), *args], cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    for run, t in zip(runs, stopped_at):
        assert f"training magac on cover-3: {total - t} agent-steps" in res.stdout  # resumed at the stop
        info = json.loads((run / "results.json").read_text())
        assert info["timesteps"] == total and not info["interrupted"]
    trials = [t for t in _trials(tmp_path) if "run" in t.user_attrs and not t.user_attrs.get("withdrawn")]
    states = sorted(t.state.name for t in trials)
    assert states == ["COMPLETE", "COMPLETE", "FAIL", "FAIL"]  # one result per run (withdrawn: put ahead, re-queued)


def test_transfer_runs_the_cover3_model_untouched_at_other_n(tmp_path: Path) -> None:
    import hashlib

    res = bench(tmp_path, "--transfer", "--envs", "cover-3", "cover-5", "--seeds", "0", "--budget", "8")
    assert res.returncode == 0, res.stderr
    folder = tmp_path / "bm" / "transfer"
    source = folder / "magac" / "cover-3_1" / "cover-3.zip"
    digest = hashlib.sha256(source.read_bytes()).hexdigest()
    config = (folder / "magac" / "cover-3_1" / "config.yml").read_text()
    assert "num_agent_neighbors: 2" in config and "num_landmark_neighbors: 3" in config  # fixed-size obs
    rows = (folder / "transfer.csv").read_text().splitlines()
    assert rows[0].startswith("source,target,transferred") and len(rows) == 3  # cover-3 -> cover-3, cover-5
    moved = {r.split(",")[1]: float(r.split(",")[2]) for r in rows[1:]}
    assert set(moved) == {"cover-3", "cover-5"} and all(np.isfinite(v) for v in moved.values())
    # the N=5 score is on the cover-5 scale (5 agents, 5 landmarks): far below any cover-3 score
    assert moved["cover-5"] < moved["cover-3"]
    assert "| cover-3 | cover-5 |" in (folder / "transfer.md").read_text()

    again = bench(tmp_path, "--transfer", "--envs", "cover-3", "cover-5", "--seeds", "0", "--budget", "8")
    assert again.returncode == 0, again.stderr
    assert "0 runs queued now, 0 trained by this worker" in again.stdout
    assert hashlib.sha256(source.read_bytes()).hexdigest() == digest  # the source model is never retrained


def test_confidence_interval_over_few_seeds_uses_students_t() -> None:
    from sb3_magac.common.evaluation import confidence_interval

    scores = np.array([-100.0, -110.0, -120.0])  # std 10 over 3 seeds
    assert abs(confidence_interval(scores) - 4.303 * 10 / np.sqrt(3)) < 1e-6  # t(2), not the normal 1.96
    many = np.random.default_rng(0).normal(size=1000)
    assert abs(confidence_interval(many) - 1.96 * many.std(ddof=1) / np.sqrt(1000)) < 1e-9
    assert np.isnan(confidence_interval(np.array([1.0])))
    from sb3_magac.common.evaluation import score_text  # what the commands print: no "± nan" for one episode

    assert score_text(-95.514, 1.3249, 200) == "-95.51 ± 1.32 (95% CI, 200 episodes)"
    assert score_text(-95.5, float("nan"), 1, "stochastic") == ("-95.50 (1 episode, stochastic: no CI, score more "
                                                                "with --n-episodes)")


def test_checkpoint_time_record_missing_or_corrupt_counts_as_zero(tmp_path: Path) -> None:
    zip_path = tmp_path / "rl_model_100_steps.zip"
    assert checkpoint_wall_time(None) == checkpoint_wall_time(zip_path) == 0.0
    record = tmp_path / "rl_model_100_steps.time.json"
    record.write_text('{"wall_time_s": 12.5}')
    assert checkpoint_wall_time(zip_path) == 12.5
    record.write_text('{"wall_time')  # a torn write: the resume goes on, counting nothing before it
    assert checkpoint_wall_time(zip_path) == 0.0


def fake_run(path: Path, score: float | None) -> None:
    """A run folder with a two-point curve; finished (a results.json with ``score``) unless ``score`` is None."""
    path.mkdir(parents=True)
    first = -100.0 if score is None else score - 20.0
    np.savez(path / "evaluations.npz", env_steps=np.array([100.0, 200.0]), timesteps=np.array([300, 600]),
             results=np.array([[first], [first + 10.0]]))
    if score is not None:
        (path / "results.json").write_text(json.dumps({"score": score, "score_ci": 1.0, "n_episodes": 10,
                                                       "env_steps": 200, "wall_time_s": 1.0}))


def test_the_table_says_whether_the_lead_is_larger_than_the_cis(tmp_path: Path) -> None:
    from sb3_magac.benchmark import BenchmarkSpec, run_dir
    from sb3_magac.report import write_tables

    spec = BenchmarkSpec(algos=("magac", "magac-dd", "maac", "sac"), envs=("cover-3", "tag-3v1", "formation-3"),
                         seeds=(0, 1, 2), log_folder=tmp_path)
    scores = {("cover-3", "magac"): [-55.0, -56.0, -57.0], ("cover-3", "magac-dd"): [-60.0, -61.0, -62.0],
              ("cover-3", "maac"): [-100.0, -104.0, -108.0], ("cover-3", "sac"): [-120.0, -121.0, -122.0],
              ("tag-3v1", "magac"): [220.0, 225.0, 230.0], ("tag-3v1", "maac"): [130.0, 175.0, 190.0],
              ("formation-3", "magac-dd"): [-14.0], ("formation-3", "sac"): [-12.0, -13.0, -11.0]}
    for (env_id, algo), per_seed in scores.items():
        for seed, score in enumerate(per_seed):
            fake_run(run_dir(spec, algo, env_id, seed), score)
    lines = write_tables(spec)[0].read_text().splitlines()
    # MAGAC's better row against the best of the others (not MAGAC-DD, not the third row):
    # cover-3: lead 48, CIs ± 2.48 and ± 9.94; tag-3v1: lead 60, CIs ± 12.42 and ± 77.57 (4.303 sd/sqrt 3)
    assert "- cover-3: magac +48.00 on maac (CIs ± 2.48, ± 9.94): larger than both CIs" in lines
    assert "- tag-3v1: magac +60.00 on maac (CIs ± 12.42, ± 77.57): larger than magac's CI only" in lines
    assert ("- formation-3: magac-dd -2.00 on sac (CIs ± 1.00, ± 2.48): behind (a one-seed CI is over episodes, "
            "not seeds)") in lines


def test_the_figures_use_the_tables_runs_only(tmp_path: Path) -> None:
    from sb3_magac.benchmark import BenchmarkSpec, run_dir
    from sb3_magac.report import curves, write_tables

    spec = BenchmarkSpec(algos=("magac", "maac"), envs=("cover-3",), seeds=(0, 1), log_folder=tmp_path)

    fake_run(run_dir(spec, "magac", "cover-3", 0), -80.0)
    fake_run(run_dir(spec, "magac", "cover-3", 1), None)  # still training: in neither the table nor the figure
    fake_run(run_dir(spec, "magac", "cover-3", 7), -87.0)  # a seed outside the grid, in the same folder
    fake_run(run_dir(spec, "maac", "cover-3", 1), -81.0)
    runs = curves(spec)["cover-3"]
    assert sorted(runs) == ["maac", "magac"]
    assert [r.path.name for r in runs["magac"]] == ["cover-3_1"] and [r.final for r in runs["maac"]] == [-81.0]
    md, _, pngs = write_tables(spec)
    assert "| cover-3 | magac | -80.00 | ± 1.00 (episodes) | 1 |" in md.read_text()
    assert [p.name for p in pngs] == ["cover-3_curves.png"] and pngs[0].read_bytes()[:4] == b"\x89PNG"


def test_a_resumed_run_drops_the_monitor_rows_past_its_checkpoint(tmp_path: Path) -> None:
    """After ``kill -9`` a run resumes from its last checkpoint and plays those episodes again: monitor.csv
    keeps one row per episode."""
    from sb3_magac import MAGAC
    from sb3_magac.common.evaluation import ScoreLogCallback

    monitor = tmp_path / "monitor.csv"
    monitor.write_text("r,l,t,env_steps\n-90,25,1.0,25\n-80,25,2.0,50\n-70,25,3.0,75\n")
    model = MAGAC("GraphPolicy", "cover-3", policy_kwargs={"hidden_dim": 16, "net_arch": [16]})
    model.num_timesteps = 50 * 3  # the checkpoint: 50 env steps of 3 agents
    callback = ScoreLogCallback(monitor)
    callback.init_callback(model)
    callback.on_training_start({}, {})
    callback.on_training_end()
    assert monitor.read_text().splitlines() == ["r,l,t,env_steps", "-90,25,1.0,25", "-80,25,2.0,50"]


def test_plot_labels_folders_of_one_name_by_their_paths(tmp_path: Path) -> None:
    from sb3_magac.plotting import collect

    fake_run(tmp_path / "a" / "logs" / "magac" / "cover-3_1", -80.0)
    fake_run(tmp_path / "b" / "logs" / "magac" / "cover-3_1", -90.0)
    both = collect([tmp_path / "a" / "logs", tmp_path / "b" / "logs"], "cover-3")
    assert {k: [r.final for r in v] for k, v in both.items()} == {f"{tmp_path}/a/logs/magac": [-80.0],
                                                                  f"{tmp_path}/b/logs/magac": [-90.0]}


def test_a_transfer_report_without_a_source_env_keeps_the_transfer_table(tmp_path: Path) -> None:
    from sb3_magac.benchmark import BenchmarkSpec
    from sb3_magac.report import write_transfer

    (tmp_path / "transfer.md").write_text("the table of the whole transfer grid\n")
    assert write_transfer(BenchmarkSpec(algos=("magac",), envs=("cover-5",), seeds=(0,), log_folder=tmp_path)) is None
    assert (tmp_path / "transfer.md").read_text() == "the table of the whole transfer grid\n"


def test_report_without_finished_runs_is_an_error_that_keeps_the_tables(tmp_path: Path, capsys) -> None:
    from sb3_magac.cli import main

    (tmp_path / "benchmark.md").write_text("the table of a wider grid\n")
    fake_run(tmp_path / "magac" / "cover-3_1", None)  # still training: not a finished run
    argv = ["benchmark", "--algos", "magac", "--envs", "cover-3", "--seeds", "0", "-f", str(tmp_path), "--report"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "no finished runs of the grid (magac x cover-3 x seeds 0)" in err and "drop --report" in err
    assert (tmp_path / "benchmark.md").read_text() == "the table of a wider grid\n"
    assert not (tmp_path / "benchmark.csv").exists()
    (tmp_path / "magac" / "cover-3_1" / "results.json").write_text(json.dumps(
        {"score": -80.0, "score_ci": 1.0, "n_episodes": 10, "env_steps": 200, "wall_time_s": 1.0}))  # it finishes
    assert main(argv) == 0
    assert "| cover-3 | magac | -80.00 |" in (tmp_path / "benchmark.md").read_text()


def test_a_report_of_a_sub_grid_names_the_finished_runs_it_leaves_out(tmp_path: Path, capsys) -> None:
    from sb3_magac.cli import main

    for algo, seed in (("magac", 0), ("magac", 1), ("magac", 3), ("maac", 0), ("maac", 1)):
        fake_run(tmp_path / algo / f"cover-3_{seed + 1}", -80.0 - seed)
    fake_run(tmp_path / "sac" / "cover-3_1", None)  # still training: not a finished run
    fake_run(tmp_path / "sac" / "cover-30_1", -90.0)  # another env id whose name starts with this one
    fake_run(tmp_path / "sac" / "tag-3v1_1", -90.0)  # an env id outside the grid
    def report(algos: list[str], seeds: list[str]) -> int:
        return main(["benchmark", "--algos", *algos, "--envs", "cover-3", "--seeds", *seeds, "-f", str(tmp_path),
                     "--report"])

    assert report(["magac"], ["0", "1"]) == 0
    out = capsys.readouterr().out
    assert "| cover-3 | magac | -80.50 |" in out and "| cover-3 | maac |" not in out
    assert "also holds finished runs of these env ids that the table leaves out (maac: 2, magac: 1)" in out
    assert report(["magac", "maac"], ["0", "1", "3"]) == 0  # the whole folder
    out = capsys.readouterr().out
    assert "| cover-3 | maac |" in out and "leaves out" not in out


def test_a_report_names_the_runs_trained_with_other_settings_than_the_zoo_gives_now(tmp_path: Path,
                                                                                     capsys) -> None:
    """A finished run is never trained again, so when the zoo (or -params) changes after it ran, its score
    in the table is of other settings: the report says which runs and which keys, and leaves them be."""
    from sb3_magac.benchmark import BenchmarkSpec, expected_config, run_dir
    from sb3_magac.cli import main

    spec = BenchmarkSpec(algos=("magac", "masac"), envs=("cover-3",), seeds=(0, 1, 2), log_folder=tmp_path,
                         episodes=40)
    for algo in spec.algos:
        for seed in spec.seeds:
            fake_run(path := run_dir(spec, algo, "cover-3", seed), -80.0 - seed)
            config = expected_config(spec, algo, "cover-3")
            if (algo, seed) == ("masac", 1):  # trained before the zoo's gamma changed, say
                config = {**config, "gamma": 0.5}
            # (a run whose config.yml cannot be read is not judged, nor does it stop the report)
            (path / "config.yml").write_text("gamma: [0.9" if (algo, seed) == ("magac", 2) else yaml.safe_dump(config))
    grid = ["benchmark", "--algos", "magac", "masac", "--envs", "cover-3", "--budget", "40", "-f", str(tmp_path),
            "--report", "--seeds"]
    assert main([*grid, "0", "1", "2"]) == 0
    err = capsys.readouterr().err
    assert ("the table holds runs trained with other settings than the zoo gives them now (masac on cover-3: "
            "1 run, gamma): their scores stand as they ran") in err
    assert "magac on" not in err
    assert main([*grid, "0", "2"]) == 0  # a table without that run
    assert "other settings" not in capsys.readouterr().err
    assert main([*grid, "0", "1", "2", "--budget", "80"]) == 0  # the budget is part of what a run records
    assert "masac on cover-3: 3 runs, buffer_size, gamma, n_timesteps" in capsys.readouterr().err


def _compare_runs():
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "compare_runs.py"
    spec = importlib.util.spec_from_file_location("compare_runs", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_compare_runs_gives_the_tables_statistics_and_refuses_a_seed_counted_twice(
        tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from scipy import stats

    compare_runs = _compare_runs()
    scores = {"a": [10.0, 12.0, 14.0], "b": [1.0, 2.0, 3.0, 4.0]}
    for group, values in scores.items():
        for seed, score in enumerate(values):
            run = tmp_path / group / f"cover-3_{seed + 1}"
            run.mkdir(parents=True)
            (run / "results.json").write_text(json.dumps({"seed": seed, "score": score, "interrupted": False}))
    compare_runs.main(["--a", str(tmp_path / "a"), "--b", str(tmp_path / "b" / "*")])
    out = capsys.readouterr().out
    welch = stats.ttest_ind(scores["a"], scores["b"], equal_var=False)
    # means 12 and 2.5; CIs t(2) 4.303 * 2 / sqrt(3) = 4.97 and t(3) 3.182 * 1.29 / 2 = 2.05
    assert "a: 12.00 ± 4.97 (3 seeds: 0: 10.00, 1: 12.00, 2: 14.00)" in out
    assert "b: 2.50 ± 2.05 (4 seeds" in out
    assert f"a - b: +9.50, Welch t = {welch.statistic:.2f}, p = {welch.pvalue:.3f}: larger than both CIs" in out
    verdicts = [compare_runs.compare(dict(enumerate(a)), dict(enumerate(b)))["verdict"]
                for a, b in [([5.0, 7.0], [4.0, 6.0]), ([0.0, 20.0], [0.9, 1.0, 1.1]), ([3.0, 5.0], [2.0, 6.0])]]
    assert verdicts == ["inside both CIs", "larger than b's CI only", "behind"]
    with pytest.raises(SystemExit, match="seed 0 is in the group twice"):
        compare_runs.load_group([str(tmp_path / "a"), str(tmp_path / "a" / "cover-3_1" / "results.json")])
    (tmp_path / "a" / "cover-3_1" / "results.json").write_text(json.dumps({"seed": 0, "interrupted": True}))
    with pytest.raises(SystemExit, match="interrupted run"):
        compare_runs.load_group([str(tmp_path / "a")])
    with pytest.raises(SystemExit, match="no such file or folder"):
        compare_runs.load_group([str(tmp_path / "missing")])
