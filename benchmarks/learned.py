"""Score the trained default recipes beside the paper's agents: ``results/learned.csv``.

The models are ``--models/<mode>_<map>.zip`` (committed: ``benchmarks/results/models``): PPO
in move mode and MaskablePPO in strategy mode (the default recipes), and the constrained
learned policy (``constrained_recipe``: Lagrangian MaskablePPO on ``reward="constrained"``).
A model that is missing, or every model with ``--retrain``, is trained first:
``baselines.learning.train`` runs the mode's default recipe into ``RUNS/<mode>_<map>``
(resuming what an earlier run left) and copies the model there. Then every policy plays the
same seeds for the same ticks from the same start (``--start``, for every policy whatever
its recipe says; ``baselines.evaluation``): the trained models, R and PGS, and AMTDS/ESC
under every regime (usual, Return charge, Return dock, Wait, both). The recipes were
chosen on seeds 0-2, so the scores are on seeds 3-7; every mean is after the package's
burn-in (``default_warmup``: 50,000 of 500,000 ticks). Scores go to a SQLite store
(``--store``; a rerun plays only what is missing, so an interrupted run loses no finished
episode), the summary to ``--out``, with each model's budget (agent-steps) and training
wall time.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from baselines.commands import write_csv
from baselines.evaluation import EvalSpec, evaluate_all, summarise
from baselines.learning import load_policy, train
from baselines.recipes import constrained_recipe, default_recipe
from ccpp_env.cli.args import parse_args
from ccpp_env.cli.options import parse_seeds
from ccpp_env.trial import default_warmup

#: The paper's agents beside the models: R and PGS, and AMTDS/ESC under every regime.
SCRIPTED = [("r", "usual", "charge"), ("pgs", "usual", "charge"),
            ("amtds-esc", "usual", "charge"), ("amtds-esc", "return", "charge"),
            ("amtds-esc", "return", "dock"), ("amtds-esc", "wait", "charge"),
            ("amtds-esc", "both", "charge")]  # fmt: skip
LABELS = {"move": "ppo-move", "strategy": "maskable-ppo-strategy",
          "constrained": "lagrangian-ppo-strategy"}  # fmt: skip
#: The recipe of each model: the action modes' defaults, and the constrained learned policy.
RECIPES = {"move": lambda **c: default_recipe("move", **c),
           "strategy": lambda **c: default_recipe("strategy", **c),
           "constrained": constrained_recipe}  # fmt: skip


@dataclass(frozen=True)
class Args:
    """Arguments of the experiment."""

    maps: str = "b,d"
    """Maps, comma-separated."""
    modes: str = "move,strategy,constrained"
    """Models to score (and train where missing): ``move``, ``strategy`` (the default recipes)
    and ``constrained`` (``constrained_recipe``: Lagrangian MaskablePPO), comma-separated."""
    seeds: str = "3-7"
    """Seeds of every scored episode (FIRST-LAST or a,b,c); the recipes were chosen on 0-2."""
    ticks: int = 500_000
    """Ticks per scored episode."""
    warmup: int | None = None
    """Ticks left out of the means (default: the package's burn-in for ``ticks``)."""
    start: str = "paper"
    """Where every scored episode starts: ``paper``, ``staggered`` or ``warm``."""
    retrain: bool = False
    """Train every model again (resuming ``runs``), not only the missing ones."""
    runs: str = "runs"
    """Folder of the training runs."""
    store: str = "benchmarks/results/learned.sqlite"
    """SQLite store of the scores."""
    out: str = "benchmarks/results/learned.csv"
    """The summary."""
    per_seed: str = "benchmarks/results/learned_seeds.csv"
    """Every episode's score (what ``tests/test_reproduction.py`` replays one of)."""
    models: str = "benchmarks/results/models"
    """Where the trained models are copied and scored from."""


def main() -> None:
    args = parse_args(Args, description=__doc__ or "")
    maps = args.maps.split(",")
    modes = args.modes.split(",")
    import torch

    torch.set_num_threads(1)  # one robot batch per step: threads cost more than they give
    models: dict[tuple[str, str], Path] = {}
    for map_name in maps:
        for mode in modes:
            models[mode, map_name] = Path(args.models) / f"{mode}_{map_name}.zip"
            if models[mode, map_name].is_file() and not args.retrain:
                continue
            start = time.perf_counter()
            trained = train(RECIPES[mode](map=map_name), Path(args.runs) / f"{mode}_{map_name}")
            models[mode, map_name].parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(trained, models[mode, map_name])
            print(f"trained {mode} on map {map_name} ({time.perf_counter() - start:.0f} s)")
    warmup = default_warmup(args.ticks) if args.warmup is None else args.warmup
    specs = []
    labels = {}
    for map_name in maps:
        for seed in parse_seeds(args.seeds):
            common = dict(map=map_name, seed=seed, ticks=args.ticks, warmup=warmup,
                          start=args.start)  # fmt: skip
            for strategy, regime, return_mode in SCRIPTED:
                specs.append(EvalSpec(strategy, regime=regime, return_mode=return_mode, **common))
            for mode in modes:
                spec = EvalSpec(str(models[mode, map_name]), **common)
                labels[spec.key] = LABELS[mode]
                specs.append(spec)
    scores = evaluate_all(specs, args.store, progress=True)
    for score in scores:
        score["policy"] = labels.get(score["key"], score["policy"])
    columns = ("policy", "map", "seed", "ticks", "warmup", "D_mean", "met_share", "C_mean",
               "reward_per_tick")  # fmt: skip
    write_csv([{c: score[c] for c in columns} for score in scores], Path(args.per_seed))
    rows = summarise(scores)
    for row in rows:
        mode = next((m for m, label in LABELS.items() if label == row["policy"]), None)
        model = load_policy(models[mode, row["map"]]).model if mode else None
        row["train_agent_steps"] = model.num_timesteps if model else None
        row["train_seconds"] = round(model.ccpp_training_seconds, 1) if model else None
    write_csv(rows, Path(args.out))
    print(f"means after {warmup} ticks, then over seeds {args.seeds}")
    for row in rows:
        print(
            f"{row['map']} {row['policy']:<24} D {row['D_mean']:9.2f} met {row['met_share']:.3f}"
            f" C {row['C_mean']:7.3f} saving {row['saving']:6.1%} D tail {row['D_tail']:9.2f}"
            f" reward/tick {row['reward_per_tick']:10.3f}"
        )


if __name__ == "__main__":
    main()
