"""How close the shipped controllers come to the energy bounds: ``results/bounds.md``.

Per paper map: D_req, C_ref and the lower bounds of ``ccpp_env.bounds`` (``docs/bounds.md``):
the visit-rate relaxation, the tighter one with the battery trips, and the protocol's
yardstick (agents may stand still), each with the most it lets any controller save. Beside
them the best shipped controller: of every row of ``results/paper_fig3.csv`` (the paper's
agents, every regime, seeds 0-4) and ``results/controllers.csv`` (the release fleets and the
trained models, seeds 3-7, the same protocol) whose mean D stays within D_req, the one with the
largest saving, with its met share and the share of the possible saving it reaches. Reads
only committed files; takes a second.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

from ccpp_env import MAP_NAMES, get_map
from ccpp_env.bounds import energy_lower_bound, protocol_bound
from ccpp_env.cli.args import parse_args

RESULTS = Path(__file__).resolve().parent / "results"


@dataclass(frozen=True)
class Args:
    """Options of the table."""

    out: str = str(RESULTS / "bounds.md")
    """Where the Markdown table goes."""


def controllers() -> list[dict[str, str]]:
    """Every committed score row, named ``strategy/regime[-dock]`` or as in controllers.csv."""
    rows = []
    with (RESULTS / "paper_fig3.csv").open(encoding="utf-8") as handle:
        for row in csv.DictReader(handle):
            dock = "-dock" if row["return_mode"] == "dock" and row["regime"] == "return" else ""
            rows.append({**row, "policy": f"{row['strategy']}/{row['regime']}{dock}"})
    with (RESULTS / "controllers.csv").open(encoding="utf-8") as handle:
        for row in csv.DictReader(handle):
            if row["controller"].startswith("amtds-esc/"):
                continue  # the paper's agents: paper_fig3.csv has them
            d_req = get_map(row["map"]).d_req or float("nan")
            rows.append({**row, "policy": row["controller"],
                         "D_mean": str(float(row["D_over_D_req"]) * d_req)})  # fmt: skip
    return rows


def best_within(rows: list[dict[str, str]], map_name: str, d_req: float) -> dict[str, str]:
    """The row of ``map_name`` with the largest saving whose mean D is at most D_req."""
    meeting = [r for r in rows if r["map"] == map_name and float(r["D_mean"]) <= d_req]
    return max(meeting, key=lambda r: float(r["saving"]))


def table() -> list[str]:
    """The Markdown lines of the table."""
    rows = controllers()
    lines = [
        "| map | D_req | C_ref | C_min visit rate | C_min base trips | C_min protocol "
        "(max saving) | best shipped controller (mean D <= D_req) | its saving | met share "
        "| of the possible saving |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in MAP_NAMES:
        d_req = get_map(name).d_req
        assert d_req is not None
        loose, tight = energy_lower_bound(name), energy_lower_bound(name, kind="base_trips")
        yardstick = protocol_bound(name)
        best = best_within(rows, name, d_req)
        saving, se = float(best["saving"]), float(best["saving_se"])
        lines.append(
            f"| {name} | {d_req:g} | {yardstick.c_reference:g} | {loose.c_min:.3f} | "
            f"{tight.c_min:.3f} | {yardstick.c_min:.3f} ({yardstick.max_saving:.1%}) | "
            f"{best['policy']} | {saving:.1%} +- {se:.1%} | {float(best['met_share']):.2f} | "
            f"{yardstick.fraction_reached(saving):.1%} |"
        )
    return lines


def main() -> None:
    args = parse_args(Args, description=__doc__ or "")
    lines = table()
    Path(args.out).write_text(
        "Energy bounds (`ccpp_env.bounds`, `docs/bounds.md`) and the best shipped controller per "
        "map, from `paper_fig3.csv` and `controllers.csv` (500,000-tick runs, means after "
        "50,000 ticks, 5 seeds). Regenerate with `python benchmarks/bounds.py`.\n\n"
        + "\n".join(lines)
        + "\n",
        encoding="utf-8",
    )
    print("\n".join(lines))


if __name__ == "__main__":
    main()
