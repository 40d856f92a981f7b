"""The learning side: recipes, training with checkpoints and resume, loading, evaluation."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ccpp_env
from baselines.evaluation import EvalSpec, evaluate, evaluate_all, summarise
from baselines.learning import Recipe, default_recipe, load_policy, train
from baselines.scores import ScoreStore
from ccpp_env.cli import main as ccpp
from ccpp_env.sweep import expand_grid

#: These tests start processes that load the compiled core.
pytestmark = pytest.mark.usefixtures("compiled_core")

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")

ROOT = Path(__file__).resolve().parents[1]
TINY = dict(map="d", n_agents=3, num_envs=2, episode_ticks=40, n_steps=16, batch_size=48,
            n_epochs=1, hidden=16, layers=1, total_timesteps=192, checkpoint_every=96)  # fmt: skip


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A tiny run of each action mode's default recipe."""
    root = tmp_path_factory.mktemp("runs")
    return {mode: train(default_recipe(mode, **TINY), root / mode) for mode in ("move", "strategy")}


def test_default_recipes_use_ppo_for_moves_and_maskable_ppo_for_strategies():
    move, strategy = default_recipe("move"), default_recipe("strategy")
    assert (move.algorithm, move.env.team_reward, move.sample_actions) == ("ppo", False, False)
    assert (strategy.algorithm, strategy.env.team_reward, strategy.sample_actions) == (
        "maskable_ppo", True, True
    )  # fmt: skip
    assert default_recipe("strategy", gamma=0.9).gamma == 0.9


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"action_mode": "tick"}, "action_mode='tick' is not valid"),
        ({"num_envs": 0}, "num_envs=0 is not valid"),
        ({"gamma": 1.5}, "gamma=1.5 is not valid"),
        ({"map": "z"}, "map='z' is not valid"),
        ({"action_mode": "strategy", "algorithm": "ppo"}, "algorithm='ppo' is not valid"),
        ({"batch_size": 10**6}, "batch_size=1000000 is not valid"),
        ({"cost_budget": 0.1}, "cost_budget=0.1 needs env.reward='constrained'"),
    ],
)
def test_bad_recipes_name_the_parameter(changes, message):
    with pytest.raises(ValueError, match=message):
        Recipe.from_dict(changes)


@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_a_trained_model_loads_back_and_acts_through_parallel_env(trained, mode):
    path = trained[mode]
    assert path.name == "model.zip"
    assert sorted(p.name for p in (path.parent / "checkpoints").glob("model_*_steps.zip")) == [
        "model_192_steps.zip", "model_96_steps.zip"
    ]  # fmt: skip
    assert any((path.parent / "tensorboard").rglob("events.out.tfevents.*"))
    policy = load_policy(path, deterministic=True)
    assert policy.recipe == default_recipe(mode, **TINY)
    assert policy.model.num_timesteps == 192 and policy.model.ccpp_training_seconds > 0
    env = policy.make_env(max_cycles=30)
    observations, _ = env.reset(seed=3)
    policy.reset(env)
    while env.agents:
        actions = policy.act(observations)
        again = policy.act(observations)
        assert actions == again  # deterministic
        if mode == "strategy":  # MaskablePPO picks only legal choices
            assert all(observations[a]["action_mask"][actions[a]] for a in env.agents)
        observations, *_ = env.step(actions)
    # the loaded network is the trained one: same predictions as the saved model's policy
    obs = np.stack([observations[a]["observation"] for a in env.possible_agents])
    loaded = load_policy(path).model.predict(obs, deterministic=True)[0]  # a fresh load
    np.testing.assert_array_equal(loaded, policy.model.predict(obs, deterministic=True)[0])


def test_a_policy_acts_as_its_recipe_says_unless_told(trained):
    assert load_policy(trained["move"]).deterministic is True
    assert load_policy(trained["strategy"]).deterministic is False
    assert load_policy(trained["strategy"], deterministic=True).deterministic is True


def test_a_policy_refuses_an_env_with_other_observations(trained):
    policy = load_policy(trained["move"])
    env = ccpp_env.parallel_env(map_name="d", n_agents=3, obs_radius=5)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="obs_radius=3"):
        policy.reset(env)


def test_tensorboard_logs_the_papers_measures_during_training(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    # 2 rollouts of 64 steps: each copy closes one 100-tick window
    recipe = default_recipe("move", **{**TINY, "n_steps": 64, "total_timesteps": 768,
                                       "episode_ticks": 1000})  # fmt: skip
    train(recipe, tmp_path)
    (events,) = (tmp_path / "tensorboard").rglob("events.out.tfevents.*")
    accumulator = EventAccumulator(str(events))
    accumulator.Reload()
    tags = accumulator.Tags()["scalars"]
    assert {"ccpp/D", "ccpp/C", "ccpp/D_over_D_req"} <= set(tags)
    (d,) = accumulator.Scalars("ccpp/D")[-1:]
    (ratio,) = accumulator.Scalars("ccpp/D_over_D_req")[-1:]
    assert d.value > 0 and ratio.value == pytest.approx(d.value / 110.0, rel=1e-5)


def test_training_resumes_from_the_latest_checkpoint_with_a_larger_budget(tmp_path, capsys):
    recipe = default_recipe("move", **TINY)
    train(recipe, tmp_path)
    path = train(Recipe.from_dict({**recipe.as_dict(), "total_timesteps": 384}), tmp_path)
    said = capsys.readouterr().err  # which checkpoint the run went on from
    assert "from checkpoints/model_192_steps.zip: 192 of 384 agent-steps done" in said
    # The reward normaliser's statistics are JSON numbers, never a pickle.
    folder = tmp_path / "checkpoints"
    assert not list(folder.glob("*.pkl"))
    state = json.loads((folder / "model_vecnormalize_384_steps.json").read_text())
    assert (
        state["count"] > 1 and state["var"] > 0 and len(state["returns"]) == 2 * 3
    )  # 2 copies x 3 robots
    model = load_policy(path).model
    assert model.num_timesteps == 384
    steps = sorted(
        int(p.name.split("_")[1]) for p in (tmp_path / "checkpoints").glob("model_*_steps.zip")
    )
    assert steps == [96, 192, 288, 384]
    modified = path.stat().st_mtime_ns
    assert train(Recipe.from_dict({**recipe.as_dict(), "total_timesteps": 384}), tmp_path) == path
    assert path.stat().st_mtime_ns == modified  # finished: nothing trains or rewrites
    with pytest.raises(ValueError, match="differs in gamma"):
        train(Recipe.from_dict({**recipe.as_dict(), "gamma": 0.5}), tmp_path)


def test_an_interrupted_run_saves_a_checkpoint_and_resumes_from_it(tmp_path, monkeypatch):
    from stable_baselines3.common.callbacks import CheckpointCallback

    calls = {"n": 0}
    original = CheckpointCallback._on_step

    def interrupt_in_the_second_rollout(self):
        calls["n"] += 1
        if calls["n"] == 21:  # 16 steps per rollout
            raise KeyboardInterrupt
        return original(self)

    monkeypatch.setattr(CheckpointCallback, "_on_step", interrupt_in_the_second_rollout)
    recipe = default_recipe("move", **{**TINY, "checkpoint_every": 10**6})
    with pytest.raises(KeyboardInterrupt):
        train(recipe, tmp_path)
    saved = list((tmp_path / "checkpoints").glob("model_*_steps.zip"))
    assert [p.name for p in saved] == ["model_96_steps.zip"]  # the first rollout's update
    assert not (tmp_path / "model.zip").exists()
    monkeypatch.setattr(CheckpointCallback, "_on_step", original)
    model = load_policy(train(recipe, tmp_path)).model
    assert model.num_timesteps == 192


def test_scripted_scores_are_the_paper_experiment_on_the_same_seed():
    spec = EvalSpec("amtds-esc", map="d", regime="return", seed=4, ticks=2000)
    score = evaluate(spec)
    trial = ccpp_env.run_trial("d", "amtds-esc", "return", 2000, seed=4)
    assert spec.run_spec().run() == trial  # the run the score repeats, as a sweep keys it
    (swept,) = expand_grid("d", "amtds-esc", "return", [4], ticks=2000)
    assert spec.run_spec().key == swept.key
    with pytest.raises(ValueError, match="start='warm' repeats no run_trial"):
        EvalSpec("amtds-esc", map="d", start="warm").run_spec()
    np.testing.assert_array_equal(score["D"], trial.D)
    assert score["D_mean"] == pytest.approx(trial.D_mean)
    assert score["C_mean"] == pytest.approx(trial.C_mean)
    assert score["met_share"] == pytest.approx(np.mean(trial.D <= trial.d_req))
    assert score["dirt_vacuumed"] == trial.dirt_vacuumed


def test_the_reward_per_tick_adds_up_the_env_rewards():
    # reward="dirt": the fleet's reward is the dirt it vacuumed, tick by tick.
    spec = EvalSpec("pgs", map="d", seed=1, ticks=1500, reward="dirt")
    score = evaluate(spec)
    assert score["reward_per_tick"] * 1500 == pytest.approx(score["dirt_vacuumed"])
    # with the energy price: minus 0.01 x the fleet's energy, which is sum(C) x window
    score = evaluate(EvalSpec("pgs", map="d", seed=1, ticks=1500, reward="dirt_energy"))
    energy = score["C"].sum() * 100
    assert score["reward_per_tick"] * 1500 == pytest.approx(score["dirt_vacuumed"] - 0.01 * energy)


def test_warmup_leaves_the_first_windows_out():
    full = evaluate(EvalSpec("r", map="d", seed=2, ticks=1000))
    later = evaluate(EvalSpec("r", map="d", seed=2, ticks=1000, warmup=400))
    assert later["D_mean"] == pytest.approx(full["D"][4:].mean())


def test_a_sampling_policy_scores_the_same_twice_on_one_seed(trained):
    spec = EvalSpec(str(trained["strategy"]), map="d", n_agents=3, seed=5, ticks=300)
    first, again = evaluate(spec), evaluate(spec)
    np.testing.assert_array_equal(first["D"], again["D"])
    assert first["reward_per_tick"] == again["reward_per_tick"]


def test_learned_policies_are_scored_and_stored_once(trained, tmp_path, monkeypatch):
    store = tmp_path / "results.sqlite"
    specs = [EvalSpec(str(trained[m]), map="d", n_agents=3, seed=s, ticks=300)
             for m in ("move", "strategy") for s in (0, 1)]  # fmt: skip
    specs.append(EvalSpec("r", map="d", n_agents=3, seed=0, ticks=300))
    scores = evaluate_all(specs, store)
    assert len(scores) == 5
    for score in scores:
        assert 0.0 <= score["met_share"] <= 1.0 and score["D_mean"] >= 0.0
        assert np.isfinite(score["reward_per_tick"])
    import baselines.evaluation as evaluation

    monkeypatch.setattr(evaluation, "evaluate", lambda spec: pytest.fail("scored twice"))
    assert len(evaluate_all(specs, store)) == 5  # all known: nothing is played again
    with ScoreStore(store) as results:
        assert results.count() == 0 and len(list(results.evaluations())) == 5
    rows = summarise(scores)
    assert {(r["policy"], r["seeds"]) for r in rows} == {
        ("move", 2),
        ("strategy", 2),
        ("r/usual", 1),
    }


def test_the_summary_gives_the_saving_against_c_ref_and_the_last_fifth():
    scores = [evaluate(EvalSpec("amtds-esc", map="d", regime="return", seed=s, ticks=1000,
                                warmup=300, n_agents=5)) for s in (0, 1)]  # fmt: skip
    (row,) = summarise(scores)
    c_ref = 5 * 3 / (1 + 1 * 3)  # n B_cons / (1 + k_charge B_cons), with B_cons 3 and k_charge 1
    assert row["c_reference"] == pytest.approx(c_ref)
    savings = [1 - s["C"][3:].mean() / c_ref for s in scores]
    assert row["saving"] == pytest.approx(np.mean(savings))
    assert row["saving_se"] == pytest.approx(np.std(savings, ddof=1) / np.sqrt(2))
    assert row["met_share"] == pytest.approx(np.mean([s["met_share"] for s in scores]))
    assert row["D_tail"] == pytest.approx(np.mean([s["D"][8:].mean() for s in scores]))  # 2 of 10
    assert row["C_tail"] == pytest.approx(np.mean([s["C"][8:].mean() for s in scores]))
    bound = ccpp_env.bounds.protocol_bound("d", n_agents=5)  # D_req of map d: 110
    assert row["c_min"] == bound.c_min and row["d_req"] == 110.0
    assert row["bound_fraction"] == pytest.approx(row["saving"] / bound.max_saving)
    (alone,) = summarise(scores[:1])
    assert np.isnan(alone["D_se"])  # one seed has no standard error


@pytest.mark.parametrize("start", ["paper", "staggered", "warm"])
def test_every_policy_scored_under_the_protocol_starts_from_the_same_state(trained, start):
    from baselines.evaluation import _policy_and_env

    common = dict(map="d", n_agents=3, seed=5, ticks=300, start=start, warm_ticks=1500)
    states = []
    for policy in (str(trained["strategy"]), str(trained["move"]), "amtds-esc", "pgs"):
        _, env = _policy_and_env(EvalSpec(policy, **common))
        env.reset(seed=5)
        world = env.episode.world
        states.append((world.agents["position"].tolist(), world.agents["battery"].tolist(),
                       env.episode.dirt.amount.tolist(), world.t_visit.tolist()))  # fmt: skip
    strategy, move, *scripted = states
    assert scripted[0] == scripted[1] == strategy  # all in strategy mode, one tick played
    expected = {"paper": [2700.0] * 3, "staggered": [2700.0, 1800.0, 900.0]}
    if start in expected:  # move mode, at tick 0
        assert move[1] == expected[start]
    else:  # warm: the state after the warm-up
        assert max(move[3]) <= 1500 and sum(move[2]) > 0
    # the learned policies' recipes start staggered: the protocol overrode them
    assert load_policy(trained["move"]).recipe.env.start == "staggered"
    same_mode = [EvalSpec(str(trained["strategy"]), **{**common, "seed": 5}) for _ in range(2)]
    first, again = (_policy_and_env(spec)[1] for spec in same_mode)
    obs_first, _ = first.reset(seed=5)
    obs_again, _ = again.reset(seed=5)
    for agent in first.possible_agents:  # same observations at step 0 for the same seed
        np.testing.assert_array_equal(obs_first[agent]["observation"],
                                      obs_again[agent]["observation"])  # fmt: skip


def test_a_recipe_may_train_from_a_warm_start_and_old_recipes_keep_their_start():
    recipe = default_recipe(
        "strategy", map="d", n_agents=3, start="warm", warm_ticks=500, batch_size=256
    )
    env = ccpp_env.parallel_env(**recipe.env_kwargs())
    env.reset(seed=1)
    assert env.tick <= 1 and env.episode.dirt.amount.sum() > 0  # past the clean start
    legacy = Recipe.from_dict({**recipe.as_dict(), "env": {"action_mode": "move"},
                               "initial_battery": "full"})  # fmt: skip
    assert legacy.env.start == "paper"
    assert default_recipe("move").env.start == "staggered"


def test_lagrangian_training_moves_the_multiplier_by_the_measured_violation(tmp_path):
    from baselines.recipes import constrained_recipe

    # 4 robots cannot keep map d within the 20-robot D_req: the cost stays over its budget,
    # so mu climbs by multiplier_lr x (cost - budget) after every rollout
    recipe = constrained_recipe(map="d", n_agents=4, total_timesteps=2048, n_steps=32,
                                batch_size=256, num_envs=2, warm_ticks=1000)  # fmt: skip
    model = load_policy(train(recipe, tmp_path)).model
    rows = (tmp_path / "learning_curve.csv").read_text().splitlines()
    assert rows[0] == "agent_steps,C,saving,D_over_D_req,met_share,cost,multiplier"
    values = [[float(x) for x in row.split(",")] for row in rows[1:]]
    mu = 1.0  # multiplier_init
    for _, c, saving, _, met, cost, multiplier in values:
        mu = max(0.0, mu + 0.05 * (cost - 0.1))  # multiplier_lr x (cost - budget)
        assert multiplier == pytest.approx(mu, abs=1e-4)
        assert saving == pytest.approx(1 - c / 3.0, abs=1e-4) and 0 <= met <= 1
    assert model.ccpp_multiplier == pytest.approx(mu, abs=1e-4)  # saved: a resume goes on


def test_ccpp_train_lists_the_lagrangian_options(capsys):
    assert ccpp(["train", "--help"]) == 0  # help texts with "%" format
    assert "--cost-budget" in capsys.readouterr().out


def test_ccpp_train_help_shows_each_action_modes_own_defaults(capsys):
    # The two recipes differ in these fields; the help shows both, as default_recipe has them.
    assert ccpp(["train", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for shown in ("move 0.01, strategy 0.1", "move ppo, strategy maskable_ppo",
                  "move True, strategy False", "move False, strategy True",
                  "move 5000000, strategy 3000000"):  # fmt: skip
        assert f"(default: {shown})" in text, shown


def test_the_lagrangian_reward_is_the_constrained_reward_minus_mu_times_the_cost():
    from baselines.lagrangian import lagrangian_env
    from ccpp_env.vector import make_vec_env

    kwargs = dict(map_name="d", n_agents=3, reward="constrained", d_req=0.5, max_cycles=80)
    plain = make_vec_env(1, **kwargs)
    shaped = lagrangian_env(make_vec_env(1, **kwargs), n_agents=3, multiplier=0.7)
    plain.seed(4)
    shaped.seed(4)
    plain.reset()
    shaped.reset()
    rng = np.random.default_rng(0)
    for _ in range(60):
        actions = rng.integers(0, 5, size=3)
        _, r0, _, infos = plain.step(actions)
        _, r1, _, _ = shaped.step(actions)
        costs = np.array([info["cost_indicator"] for info in infos])
        np.testing.assert_allclose(r1, r0 - 0.7 * costs, atol=1e-6)
    assert shaped.ticks == 60 and shaped.cost_ticks > 0  # the floor went over D_req = 0.5


def test_seeds_train_side_by_side_through_the_sweeps_runner_and_resume(tmp_path, capsys):
    from baselines.learning import train_seeds

    recipe = default_recipe("strategy", **TINY)
    paths = train_seeds(recipe, tmp_path, [3, 4], workers=2)
    assert sorted(paths) == [3, 4]
    for seed, path in paths.items():
        assert path == tmp_path / f"seed_{seed}" / "model.zip"
        assert load_policy(path).recipe.seed == seed
    first = {s: p.read_bytes() for s, p in paths.items()}
    assert train_seeds(recipe, tmp_path, [3, 4], workers=1) == paths  # finished: returns
    assert {s: p.read_bytes() for s, p in paths.items()} == first
    assert ccpp(["train", "--action-mode", "strategy", "--map", "d", "--n-agents", "3",
                 "--num-envs", "2", "--episode-ticks", "40", "--n-steps", "16",
                 "--batch-size", "48", "--hidden", "16", "--layers", "1",
                 "--total-timesteps", "96", "--seeds", "5", "--workers", "1",
                 "--out", str(tmp_path / "cli")]) == 0  # fmt: skip
    assert (tmp_path / "cli" / "seed_5" / "model.zip").is_file()


def test_scores_in_worker_processes_are_the_scores_played_here(tmp_path):
    specs = [EvalSpec("pgs", map="d", seed=s, ticks=600, n_agents=3) for s in (0, 1, 2)]
    here = evaluate_all(specs)
    there = evaluate_all(specs, tmp_path / "s.sqlite", workers=2)
    assert sorted(s["D_mean"] for s in here) == sorted(s["D_mean"] for s in there)


def test_a_store_from_before_the_met_share_is_upgraded_in_place(tmp_path):
    import sqlite3

    path = tmp_path / "old.sqlite"
    score = evaluate(EvalSpec("r", map="d", seed=0, ticks=300))
    old = {**score, "fraction_met": score["met_share"], "finished_at": 0.0,
           "D": score["D"].tobytes(), "C": score["C"].tobytes()}  # fmt: skip
    del old["met_share"], old["c_reference"]
    with sqlite3.connect(path) as db:
        db.execute(f"CREATE TABLE evaluations ({', '.join(old)}, PRIMARY KEY (key))")
        db.execute(
            f"INSERT INTO evaluations VALUES ({','.join('?' * len(old))})", list(old.values())
        )
    newer = EvalSpec("r", map="d", seed=1, ticks=300)
    scores = evaluate_all([EvalSpec("r", map="d", seed=0, ticks=300), newer], path)
    assert [s["met_share"] for s in scores] == [score["met_share"], evaluate(newer)["met_share"]]
    assert [s["c_reference"] for s in scores] == [None, 15.0]  # the old row has no C_ref
    (row,) = summarise(scores)
    assert row["saving"] == pytest.approx(1 - scores[1]["C_mean"] / 15.0)


def test_ccpp_evaluate_prints_and_writes_a_summary(tmp_path, capsys):
    out = tmp_path / "summary.csv"
    code = ccpp(["evaluate", "--policy", "r", "--policy", "amtds-esc/return", "--map", "d",
                 "--seeds", "0-1", "--ticks", "600", "--warmup", "200", "--csv", str(out),
                 "--store", str(tmp_path / "s.sqlite")])  # fmt: skip
    assert code == 0
    printed = capsys.readouterr().out
    assert "amtds-esc/return" in printed and "r/usual" in printed
    lines = out.read_text().splitlines()
    assert lines[0].startswith("policy,map,seeds,ticks,warmup,start,d_req,D_mean,D_se,met_share")
    assert "c_reference,saving,saving_se" in lines[0] and "D_tail,C_tail" in lines[0]
    assert "burn-in of 200 ticks" in printed
    assert len(lines) == 3
    assert ccpp(["evaluate", "--policy", "pgs/sometimes", "--map", "d"]) == 2
    assert "the regime after / must be one of" in capsys.readouterr().err
    assert ccpp(["evaluate", "--policy", "best", "--map", "d"]) == 2
    assert "policy='best' is not valid" in capsys.readouterr().err


def test_ccpp_evaluate_scores_every_regime_from_one_warm_start(tmp_path, capsys):
    out = tmp_path / "summary.csv"
    code = ccpp(["evaluate", "--policy", "amtds-esc/all", "--map", "d", "--seeds", "0",
                 "--ticks", "400", "--start", "warm", "--warm-ticks", "800", "--warm-fleet",
                 "pgs", "--csv", str(out)])  # fmt: skip
    assert code == 0
    printed = capsys.readouterr().out
    assert printed.count("\namtds-esc/") == 5 and "amtds-esc/return-dock" in printed
    assert printed.splitlines()[5].startswith("start warm; means after a burn-in of 40 ticks")
    rows = out.read_text().splitlines()
    assert len(rows) == 6 and all(",warm," in row for row in rows[1:])
    spec = EvalSpec("amtds-esc", map="d", ticks=400, warmup=40, regime="both", start="warm",
                    warm_ticks=800, warm_fleet="pgs")  # fmt: skip
    both = next(r for r in rows if r.startswith("amtds-esc/both,"))
    assert float(both.split(",")[7]) == pytest.approx(evaluate(spec)["D_mean"], abs=1e-4)


def test_ccpp_train_and_the_example_write_model_zip(tmp_path):
    options = ["--map", "d", "--n-agents", "3", "--num-envs", "2", "--episode-ticks", "40",
               "--n-steps", "16", "--batch-size", "48", "--hidden", "16", "--layers", "1",
               "--total-timesteps", "96", "--checkpoint-every", "96"]  # fmt: skip
    assert ccpp(["train", "--action-mode", "strategy", "--out", str(tmp_path / "a"), *options]) == 0
    recipe = json.loads((tmp_path / "a" / "recipe.json").read_text())
    assert recipe["algorithm"] == "maskable_ppo" and recipe["n_agents"] == 3
    done = subprocess.run(
        [sys.executable, "examples/train_ppo.py", "--action-mode", "move", "--out",
         str(tmp_path / "b"), *options],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert load_policy(tmp_path / "b" / "model.zip").recipe.action_mode == "move"
    assert (
        ccpp(["train", "--action-mode", "move", "--gamma", "2", "--out", str(tmp_path / "c")]) == 2
    )


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal, so the progress bars show."""

    def isatty(self) -> bool:
        return True


def test_training_and_evaluation_show_progress_bars_on_a_terminal(tmp_path, monkeypatch):
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    recipe = default_recipe("move", **{**TINY, "episode_ticks": 200, "n_steps": 64,
                                       "total_timesteps": 768})  # fmt: skip
    path = train(recipe, tmp_path, progress=True)
    evaluate(EvalSpec(str(path), map="d", n_agents=3, seed=0, ticks=300), progress=True)
    shown = terminal.getvalue()
    assert "ccpp train" in shown and "768/768" in shown and "D/D_req" in shown
    assert f"{path.parent.name} map d seed 0:" in shown and "0/300 [" in shown
    monkeypatch.setattr(sys, "stderr", io.StringIO())  # not a terminal: no bars
    evaluate(EvalSpec(str(path), map="d", n_agents=3, seed=0, ticks=300), progress=True)
    assert sys.stderr.getvalue() == ""


def test_a_resumed_run_is_reproducible_from_its_checkpoint(tmp_path):
    import shutil

    import torch

    recipe = default_recipe("move", **TINY)  # 192 agent-steps, a checkpoint every 96
    half = Recipe.from_dict({**recipe.as_dict(), "total_timesteps": 96})
    train(half, tmp_path / "a")
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    resumed = [load_policy(train(recipe, tmp_path / run)).model for run in ("a", "b")]
    whole = load_policy(train(recipe, tmp_path / "whole")).model
    weights = [dict(model.policy.state_dict()) for model in (*resumed, whole)]
    for name, tensor in weights[0].items():
        assert torch.equal(tensor, weights[1][name]), name  # the same checkpoint, the same run
    # Not the uninterrupted run's: the resumed episodes start afresh (docs/learning.md).
    assert any(not torch.equal(tensor, weights[2][name]) for name, tensor in weights[0].items())
