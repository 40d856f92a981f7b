"""``ccpp train`` and ``ccpp evaluate``: the learning side of the command line.

Both import torch and SB3 only when they run, so ``ccpp run`` stays light.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

from ccpp_env.cli.args import add_dataclass_arguments
from ccpp_env.cli.options import parse_seeds
from ccpp_env.config import PAPER_STRATEGIES, REGIMES, RETURN_MODES, STRATEGIES
from ccpp_env.controllers.registry import unit_named
from ccpp_env.envs.config import ACTION_MODES, STARTS, EnvConfig
from ccpp_env.maps import MAP_NAMES
from ccpp_env.trial import default_warmup


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    """``--out``, ``--no-resume`` and one option per ``Recipe`` field and env field."""
    from baselines.recipes import RECIPE_ENV, RECIPE_ENV_FIELDS, Recipe

    parser.add_argument(
        "--out", type=Path, required=True, metavar="DIR",
        help="folder of the run: model.zip, checkpoints/, tensorboard/",
    )  # fmt: skip
    parser.add_argument(
        "--no-resume", action="store_true",
        help="start afresh even if DIR holds checkpoints of this recipe",
    )  # fmt: skip
    parser.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (0, 1)")
    parser.add_argument("--seeds", type=parse_seeds, default=None, metavar="SEEDS",
                        help="train once per seed (e.g. 0-4) into DIR/seed_<s>, through the "
                        "sweeps' runner (overrides --seed)")  # fmt: skip
    parser.add_argument("--workers", type=int, default=2,
                        help="with --seeds: runs side by side (default: 2)")  # fmt: skip
    parser.add_argument("--backend", choices=("local", "ray"), default="local",
                        help="with --seeds: worker processes here, or Ray tasks")  # fmt: skip
    from baselines.recipes import default_recipe

    # Each action mode has its own recipe: show both defaults where they differ.
    move, strategy = default_recipe("move"), default_recipe("strategy")
    recipe_defaults = _mode_defaults(dataclasses.asdict(move), dataclasses.asdict(strategy))
    env_defaults = _mode_defaults(dataclasses.asdict(move.env), dataclasses.asdict(strategy.env))
    env_defaults["action_mode"] = "move"
    add_dataclass_arguments(parser, Recipe, unset=True, skip=("env",), defaults=recipe_defaults)
    env_defaults = {**dataclasses.asdict(RECIPE_ENV), **env_defaults}
    add_dataclass_arguments(parser, EnvConfig, unset=True, only=RECIPE_ENV_FIELDS,
                            defaults=env_defaults)  # fmt: skip


def _mode_defaults(move: dict[str, Any], strategy: dict[str, Any]) -> dict[str, Any]:
    """Each field's default, as ``move X, strategy Y`` where the two recipes differ."""
    return {
        name: value if strategy[name] == value else f"move {value}, strategy {strategy[name]}"
        for name, value in move.items()
        if name != "env"
    }


def train_from_args(args: argparse.Namespace) -> Path:
    """Train the recipe the options describe; returns the path of ``model.zip``."""
    from baselines.learning import train
    from baselines.recipes import Recipe, default_recipe

    own = {"out", "no_resume", "verbose", "handler", "command", "seeds", "workers", "backend"}
    changes = {k: v for k, v in vars(args).items() if k not in own}
    mode = changes.pop("action_mode", "move")
    recipe: Recipe = default_recipe(mode, **changes)
    seeds = getattr(args, "seeds", None)
    if seeds:
        from baselines.learning import train_seeds

        print(f"training {recipe.algorithm} ({recipe.action_mode} mode) on map {recipe.map}, "
              f"seeds {seeds}, into {args.out}/seed_<s>", flush=True)  # fmt: skip
        paths = train_seeds(recipe, args.out, seeds, workers=args.workers, backend=args.backend)
        return Path(args.out) / f"seed_{min(paths)}" / "model.zip"
    print(f"training {recipe.algorithm} ({recipe.action_mode} mode) on map {recipe.map} for "
          f"{recipe.total_timesteps} agent-steps into {args.out}", flush=True)  # fmt: skip
    path = train(recipe, args.out, resume=not args.no_resume, verbose=args.verbose,
                 progress=True)  # fmt: skip
    print(f"wrote {path}")
    return path


def add_train(commands: argparse._SubParsersAction) -> None:
    """``ccpp train``: shared-parameter PPO with the default recipe of an action mode."""
    parser = commands.add_parser(
        "train",
        help="train shared-parameter PPO (MaskablePPO in strategy mode)",
        description="Train one network for every robot (baselines.learning). Options not "
        "given take the default recipe of the action mode; a run resumes from its latest "
        "checkpoint in --out.",
    )
    add_train_arguments(parser)
    parser.set_defaults(handler=lambda args: (train_from_args(args), 0)[1])


def add_evaluate(commands: argparse._SubParsersAction) -> None:
    """``ccpp evaluate``: score policies on D, C, D <= D_req and the reward."""
    parser = commands.add_parser(
        "evaluate",
        help="score scripted agents or trained models on the same maps and seeds",
        description="Score policies (baselines.evaluation) under one protocol: every policy "
        "starts from the same state (--start) and is measured over the same windows after "
        "--warmup: D, the share of windows with D <= D_req, C, the saving against C_ref and "
        "the share of the energy bound's possible saving it reaches, and the fleet's reward.",
    )
    parser.add_argument(
        "--policy", action="append", required=True, metavar="POLICY",
        help=f"a strategy ({', '.join(STRATEGIES)}), optionally with a regime as "
        "STRATEGY/REGIME (e.g. amtds-esc/return, amtds-esc/return-dock, pgs/both; "
        "STRATEGY/all: every regime), or the path of a model.zip (repeatable)",
    )  # fmt: skip
    parser.add_argument("--map", action="append", choices=MAP_NAMES, default=None,
                        help="paper map (repeatable; default: b)")  # fmt: skip
    parser.add_argument("--task", action="append", default=None, metavar="NAME[,NAME...]",
                        help="a named task instead of --map (repeatable; ccpp tasks lists "
                        "them): its map, robots and model options")  # fmt: skip
    parser.add_argument("--seeds", type=parse_seeds, default=[0], help="e.g. 0-4 (default: 0)")
    parser.add_argument("--ticks", type=int, default=50_000, help="ticks per episode")
    parser.add_argument("--warmup", type=int, default=None,
                        help="ticks left out of the means (default: 50000, or a tenth of "
                             "shorter episodes)")  # fmt: skip
    parser.add_argument("--return-mode", choices=RETURN_MODES, default="charge",
                        help="Return of scripted agents: charge or dock")  # fmt: skip
    parser.add_argument("--agents", type=int, default=None,
                        help="robots (default: 20, or the task's)")  # fmt: skip
    parser.add_argument("--start", choices=STARTS, default="paper",
                        help="where every policy's episodes start, whatever its recipe says "
                        "(default: paper, all full at the base)")  # fmt: skip
    parser.add_argument("--warm-fleet", choices=PAPER_STRATEGIES, default="amtds-esc",
                        help="--start warm: the scripted fleet that warms up")  # fmt: skip
    parser.add_argument("--warm-ticks", type=int, default=50_000,
                        help="--start warm: ticks of the warm-up (default: 50000)")  # fmt: skip
    acting = parser.add_mutually_exclusive_group()
    acting.add_argument(
        "--deterministic", dest="deterministic", action="store_const", const=True,
        help="learned policies take their most likely action",
    )  # fmt: skip
    acting.add_argument(
        "--sample", dest="deterministic", action="store_const", const=False,
        help="learned policies sample (default: as the model's recipe says)",
    )  # fmt: skip
    parser.add_argument("--store", type=Path, default=None, metavar="PATH",
                        help="SQLite results store (the sweeps' format); known scores are "
                        "not played again")  # fmt: skip
    parser.add_argument("--csv", type=Path, default=None, metavar="PATH",
                        help="write the summary (means over seeds) as CSV")  # fmt: skip
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(handler=evaluate_command)


#: What ``STRATEGY/all`` stands for: the paper's regimes, Return in both readings.
ALL_REGIMES = (("usual", "charge"), ("return", "charge"), ("return", "dock"),
               ("wait", "charge"), ("both", "charge"))  # fmt: skip


def _spec_arguments(policy: str, return_mode: str = "charge") -> list[dict[str, Any]]:
    """The EvalSpec arguments ``--policy`` names (``STRATEGY/all``: one per regime)."""
    if policy.endswith(".zip") or "/" in policy and Path(policy).exists():
        return [{"policy": policy}]
    strategy, _, regime = policy.partition("/")
    if regime == "all":
        runs = unit_named(strategy).regimes  # None: every regime
        regimes = [(r, m) for r, m in ALL_REGIMES if runs is None or r in runs]
        return [{"policy": strategy, "regime": r, "return_mode": m} for r, m in regimes]
    if regime == "return-dock":
        return [{"policy": strategy, "regime": "return", "return_mode": "dock"}]
    if regime and regime not in REGIMES:
        raise ValueError(
            f"policy={policy!r} is not valid; the regime after / must be one of "
            f"{', '.join(REGIMES)}, return-dock or all"
        )
    return [{"policy": strategy, "regime": regime or "usual", "return_mode": return_mode}]


def _places(args: argparse.Namespace) -> list[dict[str, Any]]:
    """``{"map": ...}`` per ``--map`` or ``{"task": ...}`` per ``--task`` (not both)."""
    if args.task is None:
        return [{"map": map_name} for map_name in args.map or ["b"]]
    if args.map is not None:
        raise ValueError(
            f"give --task or --map, not both: the task sets the map (--task "
            f"{','.join(args.task)}, --map {','.join(args.map)})"
        )
    return [{"task": name} for item in args.task for name in item.split(",")]


def evaluate_command(args: argparse.Namespace) -> int:
    """Score every policy x map x seed; print (and write) the summary."""
    from baselines.evaluation import EvalSpec, evaluate_all, summarise

    chosen = [arguments for policy in args.policy
              for arguments in _spec_arguments(policy, args.return_mode)]  # fmt: skip
    if any(arguments["policy"] not in STRATEGIES for arguments in chosen):
        import torch

        torch.set_num_threads(1)  # one batch of robots per step: threads cost more than they give
    specs = [
        EvalSpec(**arguments, **where, seed=seed, ticks=args.ticks,
                 warmup=default_warmup(args.ticks) if args.warmup is None else args.warmup,
                 n_agents=args.agents, deterministic=args.deterministic, start=args.start,
                 warm_fleet=args.warm_fleet, warm_ticks=args.warm_ticks)
        for arguments in chosen for where in _places(args) for seed in args.seeds
    ]  # fmt: skip
    scores = evaluate_all(specs, args.store, progress=not args.json)
    rows = summarise(scores)
    if args.csv is not None:
        write_csv(rows, args.csv)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    warmups = sorted({row["warmup"] for row in rows})
    print(
        f"start {args.start}; means after a burn-in of {', '.join(map(str, warmups))} ticks, "
        "then over seeds (+- standard error); of bound: the share of the energy bound's "
        "possible saving (ccpp_env.bounds.protocol_bound); tail: the last fifth"
    )
    width = max([3, *(len(row["map"]) for row in rows)])  # a task's id is longer than a map's
    print(f"{'policy':<22} {'map':>{width}} {'seeds':>5} {'D/Dreq':>7} {'+- se':>6} {'D<=Dreq':>8} "
          f"{'C':>7} {'saving':>7} {'of bound':>8} {'D tail':>7} {'C tail':>7} "
          f"{'reward/tick':>12}")  # fmt: skip
    for row in rows:
        d_req = row["d_req"] or float("nan")
        print(
            f"{row['policy']:<22} {row['map']:>{width}} {row['seeds']:>5} "
            f"{row['D_mean'] / d_req:>7.3f} {row['D_se'] / d_req:>6.3f} "
            f"{_percent(row['met_share'], 'f', 3):>8} {row['C_mean']:>7.3f} "
            f"{_percent(row['saving']):>7} {_percent(row['bound_fraction']):>8} "
            f"{row['D_tail'] / d_req:>7.3f} {row['C_tail']:>7.3f} {row['reward_per_tick']:>12.3f}"
        )
    return 0


def _percent(value: float | None, kind: str = "%", digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}{kind}}"


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    """The summary rows as CSV (one row per policy and map)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()})


def train_main(argv: list[str] | None = None) -> int:
    """``examples/train_ppo.py``: the options of ``ccpp train``."""
    parser = argparse.ArgumentParser(description="Train shared-parameter PPO on ccpp_env.")
    add_train_arguments(parser)
    args = parser.parse_args(argv)
    try:
        train_from_args(args)
    except ValueError as error:
        print(f"train_ppo: error: {error}", file=sys.stderr)
        return 2
    return 0


__all__ = ["ACTION_MODES", "add_evaluate", "add_train", "train_main"]
