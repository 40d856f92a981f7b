"""Lagrangian PPO on the constrained objective: the reward minus mu times the cost.

With ``reward="constrained"`` every robot's reward is minus its energy over C_ref, and
``infos[agent]["cost_indicator"]`` counts the step's ticks with D_t > D_req. A recipe with a
``cost_budget`` b trains on r - mu x cost_indicator, and after every rollout moves the
multiplier by the measured violation: mu <- max(0, mu + multiplier_lr (c - b)), c the
rollout's share of ticks over D_req. So the learner is not told what the requirement is worth:
mu rises while the fleet breaks it more often than the budget allows and falls while it
keeps it, which is the constrained problem's dual ascent (PPO-Lagrangian). mu is saved with
the model (``ccpp_multiplier``), and ``out/learning_curve.csv`` gets one row per rollout:
agent-steps, the fleet's saving and met share over the rollout's closed windows, c and mu.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

CURVE_COLUMNS = ("agent_steps", "C", "saving", "D_over_D_req", "met_share", "cost", "multiplier")


def lagrangian_env(venv: Any, n_agents: int, multiplier: float) -> Any:
    """``venv`` with rewards r - mu x cost_indicator (mu: ``.multiplier``, set by the callback)."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class LagrangianReward(VecEnvWrapper):
        """Subtracts mu x the step's ticks over D_req; counts them for the multiplier."""

        def __init__(self) -> None:
            super().__init__(venv)
            self.multiplier = multiplier
            self.cost_ticks = 0.0
            self.ticks = 0.0

        def reset(self) -> Any:
            return self.venv.reset()

        def step_wait(self) -> Any:
            observations, rewards, dones, infos = self.venv.step_wait()
            costs = np.array([info["cost_indicator"] for info in infos], dtype=np.float32)
            for info in infos[::n_agents]:  # the fleet's: robot 0 of each copy
                self.cost_ticks += info["cost_indicator"]
                self.ticks += info["ticks"]
            return observations, rewards - self.multiplier * costs, dones, infos

    return LagrangianReward()


def multiplier_callback(
    wrapper: Any,
    progress: Any,
    budget: float,
    step: float,
    c_reference: float,
    d_req: float,
    curve: Path,
) -> Any:
    """The dual ascent of mu after every rollout, logged and written to ``curve``.

    ``progress`` is the training's progress callback, called before this one: its
    ``rollout_windows`` are the rollout's closed (D, C) windows.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class Multiplier(BaseCallback):
        def _on_training_start(self) -> None:
            wrapper.multiplier = getattr(self.model, "ccpp_multiplier", wrapper.multiplier)
            if not curve.exists():
                with curve.open("w", newline="") as handle:
                    csv.writer(handle).writerow(CURVE_COLUMNS)

        def _on_rollout_start(self) -> None:
            wrapper.cost_ticks = wrapper.ticks = 0.0

        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            cost = wrapper.cost_ticks / max(wrapper.ticks, 1.0)
            wrapper.multiplier = max(0.0, wrapper.multiplier + step * (cost - budget))
            self.model.ccpp_multiplier = wrapper.multiplier  # type: ignore[attr-defined]
            self.logger.record("ccpp/cost", cost)
            self.logger.record("ccpp/lagrange_multiplier", wrapper.multiplier)
            if not progress.rollout_windows:
                return
            d, c = np.array(progress.rollout_windows).T
            met = float(np.mean(d <= d_req))
            row = (self.model.num_timesteps, c.mean(), 1 - c.mean() / c_reference,
                   d.mean() / d_req, met, cost, wrapper.multiplier)  # fmt: skip
            with curve.open("a", newline="") as handle:
                csv.writer(handle).writerow([round(float(v), 5) for v in row])

    return Multiplier()
