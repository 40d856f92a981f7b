"""The one tick loop, ``advance``: every tick of every controller is played here.

The controller plans through the registry's one dispatch (``plan_controller``), which numba
resolves when it compiles the loop, so each controller compiles the loop with its own plan.
``ccpp_env.simulation`` builds the episodes it plays (``build_static``, ``new_episode``);
``run_trial`` (through ``Simulation``) calls it from Python, the env and the vector env
from their one compiled step (``ccpp_env.envs.copies.run_copies``).
"""

from __future__ import annotations

import numpy as np

from ccpp_env.controllers.registry import plan_controller
from ccpp_env.core.dirt import REMAINING, arrive_dirt
from ccpp_env.core.jit import entry
from ccpp_env.core.metrics import accumulate_metrics
from ccpp_env.core.world import step_world
from ccpp_env.planning.codes import Gain
from ccpp_env.planning.decisions import record_tick
from ccpp_env.planning.episode import Episode, Static
from ccpp_env.planning.presence import update_presence
from ccpp_env.planning.rates import learn_rates


@entry
def advance(
    static: Static, episode: Episode, rng: np.random.Generator, max_ticks: int
) -> tuple[int, int]:
    """Play ticks until an agent awaits a choice or ``max_ticks`` ticks are complete.

    Each tick: dirt arrives (eq. 1), the controller plans (``plan_controller``), the world steps
    (eqs. 3-5), the planners book it, the window sums grow (eqs. 7-8), and each robot's
    ``Gain`` columns add up. A tick whose planning waits for choices stays open
    (``control.tick_open``): the next call plans the awaiting agents with
    ``control.choices`` and completes it.

    Returns:
        (ticks completed, agents awaiting a choice).
    """
    params, events = static.params, static.events
    world, dirt, order, fleet = episode.world, episode.dirt, episode.order, episode.fleet
    metrics, control, rates = episode.metrics, episode.control, episode.rates
    played = 0
    while True:
        t = world.clock[0] + 1
        if not control.tick_open[0]:
            if played >= max_ticks:
                return played, 0
            arrive_dirt(dirt, t, rng)
            if events.any:
                update_presence(t, events, world, fleet, rng)
            control.planned[:] = False
            control.tick_open[0] = True
        waiting = plan_controller(t, static, episode, rng)
        if waiting > 0:
            return played, waiting
        energy = step_world(world, dirt, order, control.kinds, control.nodes, t)
        record_tick(fleet, world, params)
        if not params.known_p:
            learn_rates(rates, world, t, params.rate_prior_ticks)
        accumulate_metrics(metrics, dirt.counters[REMAINING], energy)
        excess = max(0.0, dirt.counters[REMAINING] / params.d_req - 1.0)  # 0 for d_req = inf
        violated = 1.0 if excess > 0.0 else 0.0
        for i in range(world.agents.shape[0]):
            control.gains[i, Gain.DIRT] += world.agents[i].vacuumed
            control.gains[i, Gain.ENERGY] += world.agents[i].energy
            control.gains[i, Gain.EXCESS] += excess
            control.gains[i, Gain.VIOLATED] += violated
        control.tick_open[0] = False
        played += 1
