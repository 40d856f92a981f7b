"""Controllers against the energy bound: ``results/controllers.csv`` and ``controllers.png``.

Per paper map, under the scoring protocol (the paper's start, 500,000 ticks, means over the
windows after 50,000 ticks, then over seeds 3-7 with standard errors): AMTDS/ESC under the
paper's five regimes, the ``release`` fleets and the centralised planner ``tours``
(``docs/controllers.md``), and the trained models of ``results/learned.csv`` (the same
protocol and seeds, scored by ``benchmarks/learned.py``). Each row gives D/D_req, the met share,
C, the saving and the share of the protocol bound's possible saving. The margins were chosen on
seeds 10-11: ``MARGINS`` (release) the largest saving with a met share of at least 0.9 there,
else the highest met share; ``TOURS_MARGINS`` the largest saving with a met share of at least
0.9 on each of the two seeds. The trials go through the sweep runner into ``--db`` (resumable:
a rerun plays only what is missing); the plot is saving against D/D_req, one panel per map.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ccpp_env.bounds import scored_bound
from ccpp_env.cli.args import parse_args
from ccpp_env.cli.options import parse_seeds
from ccpp_env.maps import MAP_NAMES, MapSpec, get_map
from ccpp_env.sweep import ResultStore, RunSpec, run_sweep
from ccpp_env.sweep.report import options_text, summarize

RESULTS = Path(__file__).resolve().parent / "results"
#: release_margin per map, chosen on seeds 10-11 (docs/controllers.md gives the tuning runs).
MARGINS = {"a": 0.15, "b": 0.2, "c": 0.3, "d": 0.1}
#: tours_margin per map, chosen on seeds 10-11 (docs/controllers.md gives the tuning runs).
TOURS_MARGINS = {"a": 0.15, "b": 0.05, "c": 0.1, "d": 0.1}
#: The paper's regimes of AMTDS/ESC: label -> (strategy, regime, options).
PAPER = {
    "amtds-esc/usual": ("amtds-esc", "usual", {}),
    "amtds-esc/return": ("amtds-esc", "return", {}),
    "amtds-esc/return-dock": ("amtds-esc", "return", {"return_mode": "dock"}),
    "amtds-esc/wait": ("amtds-esc", "wait", {}),
    "amtds-esc/both": ("amtds-esc", "both", {}),
}


def controllers(map_name: str) -> dict[str, tuple[str, str, dict[str, Any]]]:
    """Label -> (strategy, regime, options) of every scripted controller on ``map_name``."""
    release = {"release_margin": MARGINS[map_name]}
    return {
        **PAPER,
        "release (visit times)": ("amtds-esc", "release", {**release}),
        "release (visit times, sqrt P)": (
            "amtds-esc", "release", {**release, "pgs_weight": "sqrt_p"}
        ),
        "release (true D, sqrt P)": (
            "amtds-esc", "release",
            {**release, "pgs_weight": "sqrt_p", "release_estimate": "true"},
        ),
        "tours": ("tours", "usual", {"tours_margin": TOURS_MARGINS[map_name]}),
    }  # fmt: skip


@dataclass(frozen=True)
class Args:
    """Options of the benchmark."""

    seeds: str = "3-7"
    """Seeds of every trial (the margins were chosen on 10-11)."""
    ticks: int = 500_000
    """Ticks per trial."""
    workers: int = 2
    """Worker processes of the sweep runner."""
    db: str = str(RESULTS / "controllers.sqlite")
    """The sweep's results file (not committed)."""
    out: str = str(RESULTS / "controllers.csv")
    """The table."""
    plot: str = str(RESULTS / "controllers.png")
    """The figure (needs matplotlib; skipped without it)."""


def main() -> None:
    args = parse_args(Args, description=__doc__ or "")
    specs: list[RunSpec] = []
    labels: dict[tuple[str, str, str, str, str], str] = {}
    for map_name in MAP_NAMES:
        for label, (strategy, regime, options) in controllers(map_name).items():
            options_key = options_text(options)
            mode = options.get("return_mode", "charge") if regime == "return" else None
            labels[map_name, strategy, regime, mode or "", options_key] = label
            for seed in parse_seeds(args.seeds):
                specs.append(RunSpec(MapSpec(map_name), strategy, regime, seed,
                                       ticks=args.ticks,
                                       options=tuple(sorted(options.items()))))  # fmt: skip
    summary = run_sweep(specs, args.db, workers=args.workers, progress=True)
    print(f"{summary.ran} trials run, {summary.already_stored} already stored")
    keys = {spec.key for spec in specs}
    with ResultStore(args.db) as store:
        rows = [row for row in store.rows() if row["key"] in keys]
    table = []
    for row in summarize(rows):
        mode = row["return_mode"] if row["regime"] == "return" else ""
        name = labels.get((row["map"], row["strategy"], row["regime"], mode, row["options"]))
        if name is not None:
            table.append({"controller": name, **_columns(row)})
    table += _learned()
    table += _training_seeds()
    table.sort(key=lambda r: (r["map"], r["controller"]))
    _write(table, Path(args.out))
    _plot(table, Path(args.plot))
    for r in table:
        print(f"{r['map']} {r['controller']:<32} D/D_req {r['D_over_D_req']:.3f} met "
              f"{r['met_share']:.2f} C {r['C_mean']:6.2f} saving {r['saving']:6.1%} of bound "
              f"{_fraction(r)}")  # fmt: skip


COLUMNS = ("map", "controller", "seeds", "ticks", "warmup", "D_over_D_req", "D_se_over_D_req",
           "met_share", "met_se", "C_mean", "C_se", "saving", "saving_se", "c_min",
           "bound_fraction", "bound_fraction_se", "C_tail", "c_reference")  # fmt: skip


def _columns(row: dict[str, Any]) -> dict[str, Any]:
    d_req = float(row["d_req"])
    return {
        "map": row["map"], "seeds": int(row["seeds"]), "ticks": int(row["ticks"]),
        "warmup": int(row["warmup"]), "c_reference": row["c_reference"],
        "D_over_D_req": row["D_mean"] / d_req, "D_se_over_D_req": row["D_se"] / d_req,
        "met_share": row["met_share"], "met_se": row["met_se"], "C_mean": row["C_mean"],
        "C_se": row["C_se"], "saving": row["saving"], "saving_se": row["saving_se"],
        "c_min": row["c_min"], "bound_fraction": row["bound_fraction"],
        "bound_fraction_se": row["bound_fraction_se"], "C_tail": row["C_tail"],
    }  # fmt: skip


def _learned() -> list[dict[str, Any]]:
    """The trained models' rows of ``learned.csv`` (the same protocol and seeds)."""
    rows = []
    with (RESULTS / "learned.csv").open(encoding="utf-8") as handle:
        for row in csv.DictReader(handle):
            if "ppo" not in row["policy"]:
                continue
            values: dict[str, Any] = {k: (float(v) if v not in ("", None) else float("nan"))
                                      for k, v in row.items()
                                      if k not in ("policy", "map", "start")}  # fmt: skip
            values.update(map=row["map"], controller=row["policy"])
            rows.append({"controller": row["policy"], **_columns(values)})
    return rows


def _training_seeds() -> list[dict[str, Any]]:
    """The constrained policy over its training seeds (``results/training_seeds_<map>.csv``).

    The row's standard errors are over the training seeds (each seed's score is its mean over
    the scoring seeds 3-7), so it says how much of the learned row is the learner.
    """
    rows = []
    for path in sorted(RESULTS.glob("training_seeds_*.csv")):
        with path.open(encoding="utf-8") as handle:
            seeds = list(csv.DictReader(handle))
        mean = next(row for row in seeds if row["training_seed"] == "mean")
        map_name, d_req = mean["map"], get_map(mean["map"]).d_req or math.nan
        value = {k: float(v) if v else math.nan for k, v in mean.items()
                 if k not in ("map", "training_seed", "scoring_seeds")}  # fmt: skip
        bound = scored_bound(map_name, d_req, 20)
        assert bound is not None
        reached = bound.reached_within(value["saving"], value["saving_se"],
                                       value["D_over_D_req"] * d_req)  # fmt: skip
        label = f"lagrangian-ppo-strategy ({len(seeds) - 1} training seeds)"
        rows.append({"controller": label, **_columns({
            "map": map_name, "seeds": len(seeds) - 1, "ticks": 500_000, "warmup": 50_000,
            "c_reference": bound.c_reference, "d_req": d_req,
            "D_mean": value["D_over_D_req"] * d_req, "D_se": value["D_over_D_req_se"] * d_req,
            "met_share": value["met_share"], "met_se": value["met_share_se"],
            "C_mean": value["C_mean"], "C_se": value["C_mean_se"], "saving": value["saving"],
            "saving_se": value["saving_se"], "c_min": bound.c_min,
            "bound_fraction": reached[0] if reached else math.nan,
            "bound_fraction_se": reached[1] if reached else math.nan, "C_tail": math.nan,
        })})  # fmt: skip
    return rows


def _fraction(row: dict[str, Any]) -> str:
    value = row["bound_fraction"]
    return "-" if value != value else f"{value:.1%}"  # NaN: the mean D exceeds D_req


def _write(table: list[dict[str, Any]], path: Path) -> None:
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, COLUMNS)
        writer.writeheader()
        for row in table:
            writer.writerow({k: (round(v, 4) if isinstance(v, float) else v)
                             for k, v in row.items()})  # fmt: skip


def _plot(table: list[dict[str, Any]], path: Path) -> None:
    try:
        import matplotlib
    except ImportError:
        print("matplotlib is not installed: no plot")
        return
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, len(MAP_NAMES), figsize=(4.2 * len(MAP_NAMES), 4.2))
    for axis, map_name in zip(axes, MAP_NAMES, strict=True):
        rows = [r for r in table if r["map"] == map_name and r["D_over_D_req"] < 3]
        for r in rows:
            name = r["controller"]
            marker = ("s" if "release" in name else "^" if "ppo" in name
                      else "D" if "tours" in name else "o")  # fmt: skip
            axis.errorbar(r["D_over_D_req"], 100 * r["saving"], xerr=r["D_se_over_D_req"],
                          yerr=100 * r["saving_se"], fmt=marker, label=r["controller"])  # fmt: skip
        if rows:
            best = 1 - rows[0]["c_min"] / rows[0]["c_reference"]
            axis.axhline(100 * best, color="red", linestyle="--", linewidth=1)
        axis.axvline(1.0, color="grey", linestyle=":", linewidth=1)
        axis.set_title(f"map ({map_name}); dashed: the bound's saving")
        axis.set_xlabel("D / D_req")
        axis.set_ylabel("saving (%)")
    axes[-1].legend(fontsize=6)
    figure.tight_layout()
    figure.savefig(path, dpi=80)
    plt.close(figure)


if __name__ == "__main__":
    main()
