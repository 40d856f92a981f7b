"""Patrol a map of your own: an ASCII floor plan with walls, two dirt classes and a base.

Shows the three things a new map needs: the layout (``#`` wall, ``B`` base, other symbols dirt
classes), a legend giving each symbol its P_v, and a requirement D_req for the regimes that
save energy. Prints D and C of AMTDS/ESC under each regime.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import ccpp_env
from ccpp_env.cli.args import parse_args

#: Two rooms joined by a door; the kitchen (k) gets dirty ten times faster than the hall (h).
FLAT = """
###############
#kkkkk#hhhhhhh#
#kkkkk#hhhhhhh#
#kkkkk.hhhBhhh#
#kkkkk#hhhhhhh#
###############
"""


@dataclass(frozen=True)
class Args:
    """Arguments of the example."""

    ticks: int = 100_000
    """Ticks per trial."""
    agents: int = 3
    """Number of robots."""
    seed: int = 0
    """Seed of every trial."""
    d_req: float = 4.0
    """The requirement D_req: the dirt the owner tolerates on the whole floor."""


def main(argv: Sequence[str] | None = None) -> None:
    """Run AMTDS/ESC under every regime on the flat and print D and C."""
    args = parse_args(Args, argv, description=__doc__ or "")
    flat = ccpp_env.parse_map(FLAT, legend={"k": 0.002, "h": 0.0002}, d_req=args.d_req)
    print(f"{flat.n_nodes} nodes, sum of P_v {flat.p.sum():.4f} pieces per tick")
    for regime in ccpp_env.REGIMES:
        result = ccpp_env.run_trial(
            flat,
            "amtds-esc",
            regime,
            ticks=args.ticks,
            seed=args.seed,
            n_agents=args.agents,
            b_max=300.0,  # small robots for a small flat: 100 moves per charge
            n_range=20,  # the requirement estimate samples 20 of the nodes a robot visited
            t_check=20,  # a Return check every 20 ticks of moving
        )
        print(
            f"{regime:<7} D {result.D_mean:6.2f} (D/D_req {result.D_mean / args.d_req:.2f})  "
            f"C {result.C_mean:5.2f}  rest ticks {result.actions['rest_ticks']}"
        )


if __name__ == "__main__":
    main()
