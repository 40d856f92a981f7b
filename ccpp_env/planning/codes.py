"""The planning layer's vocabulary: one IntEnum per kind of code, used inside the kernels too.

numba compiles IntEnum members as integer constants, so the kernels, the env and the
policies all spell a code the same way (``Mode.TRAVEL``, never a bare 0).
"""

from __future__ import annotations

from enum import IntEnum


class Strategy(IntEnum):
    """Target decision strategies (Sec. 3.3.1), in the order of the AMTDS Q-table."""

    R = 0  #: a uniformly random node
    PGS = 1  #: probabilistic greedy selection
    RS = 2  #: repulsive selection, eq. (6)
    BNPS = 3  #: balanced neighbour-preferential selection


N_STRATEGIES = len(Strategy)


class Controller(IntEnum):
    """Who plans the fleet: a fixed strategy (R..BNPS), a meta-strategy, or the env's caller."""

    R = 0
    PGS = 1
    RS = 2
    BNPS = 3
    AMTDS = 4  #: Q-learning over the four strategies, reward dirt per tick ([2], [recon])
    AMTDS_ESC = 5  #: AMTDS/ESC, reward eq. (14): dirt per energy per tick
    EXTERNAL = 6  #: decisions come from outside (``Choice``, the env's strategy mode)
    MOVES = 7  #: one move per robot and tick comes from outside (``Action``, move mode)
    OWN = 8  #: a controller of its own plan (``ccpp_env.controllers``), none of the above


class Choice(IntEnum):
    """The actions of ``action_mode="strategy"``: the paper's decisions, taken outside."""

    NOOP = 0  #: not deciding; at a checkpoint: keep going to the current target
    R = 1  #: random target (Sec. 3.3.1)
    PGS = 2  #: probabilistic greedy selection
    RS = 3  #: repulsive selection, eq. (6)
    BNPS = 4  #: balanced neighbour-preferential selection
    RETURN = 5  #: go home (cleaning on the way) and charge to full
    WAIT = 6  #: rest T_wait ticks at the base


#: The strategy of Choice.R + s is Strategy s.
CHOICE_OF_STRATEGY = Choice.R
#: "No choice given yet" in the control arrays (not an action of the env).
NO_CHOICE = -1


class Action(IntEnum):
    """The actions of ``action_mode="move"``; moves follow the graph's neighbour slots."""

    STAY = 0  #: stay and clean the node (free)
    NORTH = 1  #: one edge (B_cons)
    SOUTH = 2
    WEST = 3
    EAST = 4
    RETURN = 5  #: the env drives the robot home along a GPG path, then charges it to full
    WAIT = 6  #: rest at the base this tick: no cleaning, no energy


#: Action.NORTH + k moves to neighbour slot k of the graph.
FIRST_MOVE = Action.NORTH


class Mode(IntEnum):
    """What a robot is doing (``Fleet.planners["mode"]``), in every controller."""

    TRAVEL = 0  #: moving along a GPG path to ``target``
    CHARGING = 1  #: at the base, charging to full
    RESTING = 2  #: at the base, neither moving nor charging nor cleaning (Wait, docking)
    DECIDE = 3  #: must choose a target (or, in move mode, a move) this tick


class Trip(IntEnum):
    """Why a robot travels (``trip_kind``)."""

    PATROL = 0  #: to a target chosen by a strategy (its arrival updates Q)
    HOME_BATTERY = 1  #: to the base because the battery check failed
    HOME_RETURN = 2  #: to the base by the Return action


class Check(IntEnum):
    """Energy-saving checks pending at the next decision, and the kind of a running rest."""

    NONE = 0
    WAIT = 1  #: Wait: rest T_wait ticks with probability P_act
    DOCK = 2  #: Return with return_mode="dock": stay docked another T_check ticks
    DOCK_NOW = 3  #: a Return's charge just ended (return_mode="dock"): dock T_check, no test
    RETURN = 4  #: the Return test at a checkpoint (the kind of a recorded check)


class Stat(IntEnum):
    """Columns of ``Fleet.stats``: per-robot counters."""

    TRIPS = 0  #: trips begun to a strategy's target
    FORCED_HOME = 1  #: trips home forced by the battery check
    RETURNS = 2  #: Return actions taken
    WAITS = 3  #: Wait actions taken (rest periods of T_wait)
    DOCKS = 4  #: docking periods begun (T_check each)
    REST_TICKS = 5  #: ticks spent resting (Wait or docked)
    CHARGES = 6  #: full charges completed


N_STATS = len(Stat)


class Gain(IntEnum):
    """Columns of ``Control.gains``: per robot, summed over the ticks of a step."""

    DIRT = 0  #: dirt vacuumed, sum_t L_t(i)
    ENERGY = 1  #: energy used, sum_t E_t(i)
    EXCESS = 2  #: the fleet's excess, sum_t max(0, D_t / D_req - 1)
    VIOLATED = 3  #: ticks with D_t > D_req (the excess's indicator)


N_GAINS = len(Gain)


class PathRule(IntEnum):
    """How a robot steps towards its target (option ``path_rule``)."""

    GPG = 0  #: the dirtiest shortest-path neighbour (default)
    SHORTEST = 1  #: a uniformly random shortest-path neighbour (plain shortest paths)
