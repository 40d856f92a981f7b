"""Train the default recipes and score them beside the paper's agents: ``results/learned.csv``.

For each map (b and d) and action mode, ``baselines.learning.train`` runs the mode's default
recipe into ``RUNS/<mode>_<map>`` (resuming what an earlier run left) and copies the model to
``--models`` (committed: ``benchmarks/results/models/<mode>_<map>.zip``); then every policy
plays the same seeds for the same ticks (``baselines.evaluation``): the trained models and
R, PGS and AMTDS/ESC with the usual and the Return behaviour. Scores go to a SQLite store
(``--store``; a rerun plays only what is missing), the summary to ``--out``, with each
model's budget (agent-steps) and training wall time.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from baselines.commands import write_csv
from baselines.evaluation import EvalSpec, evaluate_all, summarise
from baselines.learning import default_recipe, load_policy, train
from ccpp_env.cli_args import parse_args

SCRIPTED = [("r", "usual"), ("pgs", "usual"), ("amtds-esc", "usual"), ("amtds-esc", "return")]
LABELS = {"move": "ppo-move", "strategy": "maskable-ppo-strategy"}


@dataclass(frozen=True)
class Args:
    """Arguments of the experiment."""

    maps: str = "b,d"
    """Maps, comma-separated."""
    modes: str = "move,strategy"
    """Action modes to train, comma-separated."""
    seeds: int = 3
    """Seeds 0..seeds-1 of every scored episode."""
    ticks: int = 50_000
    """Ticks per scored episode."""
    warmup: int = 10_000
    """Ticks left out of the means."""
    runs: str = "runs"
    """Folder of the training runs."""
    store: str = "benchmarks/results/learned.sqlite"
    """SQLite store of the scores."""
    out: str = "benchmarks/results/learned.csv"
    """The summary."""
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
            start = time.perf_counter()
            trained = train(
                default_recipe(mode, map=map_name), Path(args.runs) / f"{mode}_{map_name}"
            )
            models[mode, map_name] = Path(args.models) / f"{mode}_{map_name}.zip"
            models[mode, map_name].parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(trained, models[mode, map_name])
            print(f"trained {mode} on map {map_name} ({time.perf_counter() - start:.0f} s)")
    specs = []
    labels = {}
    for map_name in maps:
        for seed in range(args.seeds):
            common = dict(map=map_name, seed=seed, ticks=args.ticks, warmup=args.warmup)
            for strategy, regime in SCRIPTED:
                specs.append(EvalSpec(strategy, regime=regime, **common))
            for mode in modes:
                spec = EvalSpec(str(models[mode, map_name]), **common)
                labels[spec.key] = LABELS[mode]
                specs.append(spec)
    scores = evaluate_all(specs, args.store, progress=True)
    for score in scores:
        score["policy"] = labels.get(score["key"], score["policy"])
    rows = summarise(scores)
    for row in rows:
        mode = next((m for m, label in LABELS.items() if label == row["policy"]), None)
        model = load_policy(models[mode, row["map"]]).model if mode else None
        row["train_agent_steps"] = model.num_timesteps if model else None
        row["train_seconds"] = round(model.ccpp_training_seconds, 1) if model else None
    write_csv(rows, Path(args.out))
    for row in rows:
        print(
            f"{row['map']} {row['policy']:<24} D {row['D_mean']:9.2f} C {row['C_mean']:7.3f} "
            f"met {row['fraction_met']:.3f} reward/tick {row['reward_per_tick']:10.3f}"
        )


if __name__ == "__main__":
    main()
