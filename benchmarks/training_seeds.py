"""The constrained learned policy over training seeds: ``results/training_seeds_<map>.csv``.

``constrained_recipe`` is trained once per training seed (``--train-seeds``, default 0-2)
into ``RUNS/seed_<s>`` through the sweeps' runner (``baselines.learning.train_seeds``;
resumable, ``--workers`` side by side), and each model is scored under the protocol on the
scoring seeds (``--seeds``, default 3-7: the paper's start, 500,000 ticks, means after
50,000 ticks) through the same runner, into a SQLite store (a rerun plays only what is
missing). The table gives each training seed's means over the scoring seeds, then the mean
and standard error over training seeds: how much of a learned row is the learner, not one
lucky run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from baselines.commands import write_csv
from baselines.evaluation import EvalSpec, evaluate_all
from baselines.learning import train_seeds
from baselines.recipes import constrained_recipe
from ccpp_env.cli.args import parse_args
from ccpp_env.cli.options import parse_seeds
from ccpp_env.maps import get_map
from ccpp_env.trial import default_warmup, mean_se

RESULTS = Path(__file__).resolve().parent / "results"


@dataclass(frozen=True)
class Args:
    """Options of the experiment."""

    map: str = "d"
    """Paper map."""
    train_seeds: str = "0-2"
    """Training seeds."""
    seeds: str = "3-7"
    """Scoring seeds of every model."""
    ticks: int = 500_000
    """Ticks per scored episode."""
    workers: int = 2
    """Runs (training, then scoring) side by side."""
    runs: str = "runs/constrained_seeds"
    """Folder of the training runs (``<runs>_<map>/seed_<s>``)."""
    store: str = str(RESULTS / "training_seeds.sqlite")
    """SQLite store of the scores (not committed)."""
    out: str | None = None
    """The table (default: ``results/training_seeds_<map>.csv``)."""


def main() -> None:
    args = parse_args(Args, description=__doc__ or "")
    recipe = constrained_recipe(map=args.map)
    models = train_seeds(recipe, f"{args.runs}_{args.map}", parse_seeds(args.train_seeds),
                         workers=args.workers)  # fmt: skip
    warmup = default_warmup(args.ticks)
    specs = {s: [EvalSpec(str(path), map=args.map, seed=seed, ticks=args.ticks, warmup=warmup)
                 for seed in parse_seeds(args.seeds)] for s, path in models.items()}  # fmt: skip
    scores = evaluate_all([spec for group in specs.values() for spec in group], args.store,
                          progress=True, workers=args.workers)  # fmt: skip
    by_key = {score["key"]: score for score in scores}
    d_req = get_map(args.map).d_req or math.nan
    rows = []
    for seed, group in specs.items():
        played = [by_key[spec.key] for spec in group]
        c_ref = played[0]["c_reference"]
        rows.append({
            "map": args.map, "training_seed": seed, "scoring_seeds": args.seeds,
            "D_over_D_req": float(np.mean([s["D_mean"] for s in played])) / d_req,
            "met_share": float(np.mean([s["met_share"] for s in played])),
            "C_mean": float(np.mean([s["C_mean"] for s in played])),
            "saving": 1.0 - float(np.mean([s["C_mean"] for s in played])) / c_ref,
        })  # fmt: skip
    columns = ("D_over_D_req", "met_share", "C_mean", "saving")
    for row in rows:
        row.update({column + "_se": None for column in columns})
    summary: dict[str, object] = {"map": args.map, "training_seed": "mean",
                                  "scoring_seeds": args.seeds}  # fmt: skip
    for column in columns:
        summary[column], summary[column + "_se"] = mean_se([row[column] for row in rows])
    out = Path(args.out) if args.out else RESULTS / f"training_seeds_{args.map}.csv"
    write_csv([*rows, summary], out)
    for row in [*rows, summary]:
        print(row)


if __name__ == "__main__":
    main()
