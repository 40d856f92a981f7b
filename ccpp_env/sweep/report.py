"""Tables and Fig. 3-style figures from a results database (``ccpp report``)."""

from __future__ import annotations

import csv
import functools
import json
import math
from collections import defaultdict
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ccpp_env.bounds import EnergyBound, scored_bound
from ccpp_env.config import ModelConfig
from ccpp_env.extras import require
from ccpp_env.maps import MapSpec
from ccpp_env.sweep.store import ResultStore
from ccpp_env.trial import default_warmup, last_fifth, mean_se, measured_windows

#: Panels of a figure, in the paper's order plus the two readings of Return and ``both``.
PANELS = (("usual", "charge"), ("return", "charge"), ("return", "dock"), ("wait", "charge"),
          ("both", "charge"))  # fmt: skip
CSV_COLUMNS = ("map", "strategy", "regime", "return_mode", "seeds", "ticks", "warmup",
               "D_mean", "D_se", "met_share", "met_se", "C_mean", "C_se", "c_reference",
               "saving", "saving_se", "c_min", "bound_fraction", "bound_fraction_se", "D_tail",
               "C_tail")  # fmt: skip


def measures(row: dict[str, Any], warmup: int) -> dict[str, float]:
    """One stored trial's measures after ``warmup`` ticks (its D and C series stay whole)."""
    spec = json.loads(row["config"])
    config = ModelConfig.from_options(strategy=spec["strategy"], regime=spec["regime"],
                                      n_agents=spec["n_agents"], **spec["options"])  # fmt: skip
    measured = measured_windows(warmup, row["window"])
    d, c = row["D"][measured], row["C"][measured]
    tail = last_fifth(len(row["D"]))
    c_ref = config.c_reference
    return {
        "D": float(d.mean()), "C": float(c.mean()), "c_reference": c_ref,
        "saving": 1.0 - float(c.mean()) / c_ref,
        "met": float(np.mean(d <= row["d_req"])) if row["d_req"] else math.nan,
        "D_tail": float(row["D"][tail].mean()), "C_tail": float(row["C"][tail].mean()),
    }  # fmt: skip


def summarize(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Means and standard errors over seeds of D, the met share, C and the saving.

    ``c_min`` is the protocol's energy bound of the map (``ccpp_env.bounds.protocol_bound``,
    of the map the trials played: a paper map by name and layout options, a task's by its
    text) and ``bound_fraction`` the share of its possible saving the mean saving reaches (NaN
    where the mean D exceeds D_req: the bound holds only within it).

    One row per map (trials stored under one name on different maps stay apart), strategy,
    regime, Return reading, number of agents and trial length; every mean is over the
    windows after the package's burn-in (``default_warmup(ticks, window)``), and ``D_tail`` /
    ``C_tail`` are over the last fifth of the trial. ``both`` docks after a Return whatever
    the stored ``return_mode``, so its rows say ``dock``.
    """
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        mode = "dock" if row["regime"] == "both" else row["return_mode"]
        key = (row["map"], row["strategy"], row["regime"], mode, row["n_agents"],
               row["ticks"], _options(row), _map_definition(row))  # fmt: skip
        groups[key].append(row)
    table = []
    for key, members in sorted(groups.items()):
        m, strategy, regime, mode, agents, ticks, options, definition = key
        warmup = default_warmup(ticks, members[0]["window"])  # the window the trials used
        values = [measures(r, warmup) for r in members]
        d_mean, d_se = mean_se([v["D"] for v in values])
        met, met_se = mean_se([v["met"] for v in values])
        c_mean, c_se = mean_se([v["C"] for v in values])
        saving, saving_se = mean_se([v["saving"] for v in values])
        bound = _bound(definition, members[0]["d_req"], agents)
        reached = bound.reached_within(saving, saving_se, d_mean) if bound else None
        fraction, fraction_se = reached or (math.nan, math.nan)
        table.append(
            dict(
                map=m, strategy=strategy, regime=regime, return_mode=mode, n_agents=agents,
                seeds=len(members), ticks=ticks, warmup=warmup, D_mean=d_mean, D_se=d_se,
                met_share=met, met_se=met_se, C_mean=c_mean, C_se=c_se,
                c_reference=values[0]["c_reference"], saving=saving, saving_se=saving_se,
                c_min=bound.c_min if bound else math.nan,
                bound_fraction=fraction, bound_fraction_se=fraction_se,
                D_tail=float(np.mean([v["D_tail"] for v in values])),
                C_tail=float(np.mean([v["C_tail"] for v in values])),
                d_req=members[0]["d_req"], options=options,
            )
        )  # fmt: skip
    return table


def _map_definition(row: dict[str, Any]) -> str:
    """The trial's map as canonical JSON: ``MapSpec.as_dict`` of its stored fields."""
    spec = MapSpec.from_dict(json.loads(row["config"]))
    return json.dumps(spec.as_dict(), sort_keys=True)


@functools.cache
def _bound(definition: str, d_req: float | None, n_agents: int) -> EnergyBound | None:
    """``protocol_bound`` of the map of ``_map_definition`` under ``d_req`` (None without)."""
    return scored_bound(MapSpec.from_dict(json.loads(definition)), d_req, n_agents)


def _options(row: dict[str, Any]) -> str:
    """The trial's model options other than ``return_mode``, as ``name=value`` text."""
    return options_text(json.loads(row["config"])["options"])


def options_text(options: dict[str, Any]) -> str:
    """Model options other than ``return_mode`` as the report's ``options`` column says them."""
    return ", ".join(f"{k}={v}" for k, v in sorted(options.items()) if k != "return_mode")


def _series(rows: list[dict[str, Any]], name: str, bins: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean over seeds of a per-window series, averaged into ``bins`` points (tick, value)."""
    length = min(len(r[name]) for r in rows)
    mean = np.mean([r[name][:length] for r in rows], axis=0)
    edges = np.linspace(0, length, min(bins, length) + 1).astype(int)
    values = np.array([mean[a:b].mean() for a, b in zip(edges[:-1], edges[1:], strict=True)])
    window = rows[0]["window"]
    ticks = (edges[:-1] + edges[1:]) / 2 * window
    return ticks, values


def write_figures(rows: list[dict[str, Any]], out: Path, n_agents: int = 20) -> list[Path]:
    """One PNG per map: D (top) and C (bottom) against time, a panel per regime."""
    require("matplotlib", "plot", "the report's figures")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_map: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        if row["n_agents"] == n_agents and not _options(row):
            by_map[row["map"]].append(row)
    paths = []
    for m, members in sorted(by_map.items()):
        panels = [p for p in PANELS if any((r["regime"], r["return_mode"]) == p for r in members)]
        figure, axes = plt.subplots(2, len(panels), figsize=(3.6 * len(panels), 6),
                                    sharex=True, squeeze=False)  # fmt: skip
        for column, (regime, mode) in enumerate(panels):
            cell = [r for r in members if (r["regime"], r["return_mode"]) == (regime, mode)]
            for strategy in sorted({r["strategy"] for r in cell}):
                runs = [r for r in cell if r["strategy"] == strategy]
                for row_index, name in ((0, "D"), (1, "C")):
                    ticks, values = _series(runs, name, bins=100)
                    axes[row_index, column].plot(ticks, values, label=strategy, linewidth=1)
            d_req = members[0]["d_req"]
            if d_req:
                axes[0, column].axhline(d_req, color="red", linestyle="--", linewidth=1)
            c_ref = measures(members[0], 0)["c_reference"]
            axes[1, column].axhline(c_ref, color="red", linestyle="--", linewidth=1)
            title = regime if regime != "return" else f"return ({mode})"
            axes[0, column].set_title(title)
            axes[1, column].set_xlabel("tick")
        axes[0, 0].set_ylabel("D (dirt, eq. 7)")
        axes[1, 0].set_ylabel("C (energy per tick, eq. 8)")
        axes[0, -1].legend(fontsize=7)
        figure.suptitle(f"map ({m}), {n_agents} agents; dashed: D_req and C_ref")
        figure.tight_layout()
        path = out / f"fig3_map_{m}.png"
        figure.savefig(path, dpi=80)
        plt.close(figure)
        paths.append(path)
    return paths


def _fmt(value: float, digits: int) -> str:
    return (
        "-"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else (f"{value:.{digits}f}")
    )


def write_tables(table: list[dict[str, Any]], out: Path, n_agents: int = 20) -> list[Path]:
    """Write the tables of the report.

    ``paper_fig3.csv`` and ``summary.md`` hold ``n_agents`` with the paper's parameters,
    ``scaling.md`` every number of agents, ``options.md`` the runs with other model options.
    """
    main = [row for row in table if row["n_agents"] == n_agents and not row["options"]]
    csv_path = out / "paper_fig3.csv"
    with csv_path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, CSV_COLUMNS, extrasaction="ignore")
        writer.writeheader()
        for row in main:
            writer.writerow({k: (round(v, 4) if isinstance(v, float) else v)
                             for k, v in row.items()})  # fmt: skip
    summary = out / "summary.md"
    _markdown(summary, main, ("map", "strategy", "regime", "return_mode", "seeds"), full=True)
    scaling = out / "scaling.md"
    counts = {row["n_agents"] for row in table}
    scaled = [row for row in table if len(counts) > 1 and not row["options"]]
    _markdown(scaling, scaled, ("map", "strategy", "regime", "return_mode", "n_agents", "seeds"))
    options = out / "options.md"
    varied = [row for row in table if row["options"]]
    _markdown(options, varied, ("options", "map", "strategy", "regime", "return_mode", "seeds"))
    return [csv_path, summary, scaling, options]


def _markdown(
    path: Path, rows: list[dict[str, Any]], keys: tuple[str, ...], full: bool = False
) -> None:
    """A Markdown table of ``rows`` under a line stating the burn-in.

    Columns: the ``keys``, D (with ``full``), D/D_req, the met share, C, the saving, the
    share of the protocol bound's possible saving it reaches, and the
    last fifth's D/D_req and C.
    """
    head = [*keys, "D/D_req", "met", "C", "saving", "of bound", "tail D/D_req", "tail C"]
    if full:
        head.insert(len(keys), "D")
    burn_ins = sorted({(row["ticks"], row["warmup"]) for row in rows})
    stated = ", ".join(f"{w} ticks of {t}" for t, w in burn_ins) or "none"
    lines = [f"Means over seeds (+- standard error) after a burn-in of {stated}.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]  # fmt: skip
    for row in rows:
        d_req = row["d_req"] or math.nan
        values = [str(row[key]) for key in keys]
        if full:
            values.append(f"{_fmt(row['D_mean'], 1)} +- {_fmt(row['D_se'], 1)}")
        values += [
            _fmt(row["D_mean"] / d_req, 3),
            f"{_fmt(row['met_share'], 2)} +- {_fmt(row['met_se'], 2)}",
            f"{_fmt(row['C_mean'], 2)} +- {_fmt(row['C_se'], 2)}",
            f"{_fmt(100 * row['saving'], 1)}% +- {_fmt(100 * row['saving_se'], 1)}",
            f"{_fmt(100 * row['bound_fraction'], 1)}%",
            _fmt(row["D_tail"] / d_req, 3),
            _fmt(row["C_tail"], 2),
        ]  # fmt: skip
        lines.append("| " + " | ".join(values) + " |")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def report(db: str | Path, out: str | Path) -> list[Path]:
    """Write the figures and tables of the results in ``db`` into the folder ``out``."""
    with ResultStore(db, create=False) as store:  # a report reads; a typo makes nothing
        if store.count() == 0:
            raise ValueError(f"db={str(db)!r} holds no trials: run a sweep first")
        rows = list(store.rows())
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    table = summarize(rows)
    return write_tables(table, out) + write_figures(rows, out)
