"""What a training run is: ``Recipe``, and the default recipe of each action mode.

``Recipe`` is a whole run (env, algorithm, budget) as one frozen config, validated on
construction; ``default_recipe(action_mode)`` gives the documented default of each mode:
SB3's PPO for ``move``, sb3-contrib's MaskablePPO for ``strategy`` (most robots may only NOOP
at most steps, and the mask says so). ``docs/learning.md`` has the measurements behind them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ccpp_env.checks import check_choice, check_int, check_number
from ccpp_env.envs.config import ACTION_MODES, ENV_FIELDS, EnvConfig
from ccpp_env.maps import MAP_NAMES

#: The algorithm of each action mode's default recipe.
ALGORITHMS = ("ppo", "maskable_ppo")
#: Recipe fields a resumed run may change (train longer, checkpoint more often).
RESUMABLE = ("total_timesteps", "checkpoint_every")
#: The ``EnvConfig`` fields a recipe chooses (the episode length is ``episode_ticks``; SB3
#: takes flat observations; training renders nothing).
RECIPE_ENV_FIELDS = (
    "action_mode", "reward", "energy_weight", "requirement_penalty", "team_reward",
    "obs_radius", "coarse_size", "sequential_decisions", "start", "warm_fleet", "warm_ticks",
)  # fmt: skip
#: The env of the recipes: a small window and coarse map, the fleet's mean reward. With its
#: own reward a robot's energy outweighs its share of the requirement penalty: on map d the
#: robots of such a run learned to stand still (C = 0, D = 8-9 D_req over 30,000 ticks).
#: Episodes start staggered (b^i(0) = B_max (n - i) / n), near the fleet's steady duty cycle.
RECIPE_ENV = EnvConfig(obs_radius=3, coarse_size=4, team_reward=True, start="staggered")


@dataclass(frozen=True)
class Recipe:
    """A shared-parameter PPO run. Agent-steps count one robot's step (slots x env steps)."""

    env: EnvConfig = RECIPE_ENV
    """The env's arguments (``ccpp_env.envs.EnvConfig``): the action mode, the reward and its
    weights, the observation's window and coarse map, where training episodes start. Its
    episode length is ``episode_ticks``."""
    algorithm: str = "ppo"
    """``ppo`` (SB3) or ``maskable_ppo`` (sb3-contrib, uses the action masks)."""
    map: str = "b"
    """Paper map the robots train on."""
    n_agents: int = 20
    """Robots per env copy."""
    num_envs: int = 4
    """Env copies stepped together (K); a rollout holds n_steps x num_envs x n_agents steps."""
    episode_ticks: int = 5_000
    """Simulated ticks per episode of a copy (truncation). Episodes start clean: on map d
    (sum P = 0.046 per tick) an untended floor exceeds D_req = 110 after about 2,400 ticks, so
    shorter episodes teach robots to rest, and much longer ones spend most samples in floors
    too dirty to save, where only the energy price still differs between actions."""
    total_timesteps: int = 5_000_000
    """Training budget in agent-steps."""
    learning_rate: float = 3e-4
    """Adam step size."""
    n_steps: int = 64
    """Env steps per slot in each rollout."""
    batch_size: int = 1_024
    """Minibatch size in agent-steps."""
    n_epochs: int = 4
    """Passes over each rollout."""
    gamma: float = 0.99
    """Discount per env step."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    clip_range: float = 0.2
    """PPO clipping."""
    ent_coef: float = 0.05
    """Entropy bonus."""
    vf_coef: float = 0.5
    """Value loss weight."""
    hidden: int = 128
    """Units per hidden layer of the policy and value networks."""
    layers: int = 2
    """Hidden layers."""
    normalize_reward: bool = False
    """Scale rewards by a running estimate of the return's spread (SB3's VecNormalize)."""
    sample_actions: bool = False
    """Whether the trained policy samples its actions when it acts (``load_policy``'s
    default): sampled strategy choices spread the robots over strategies, sampled moves
    jitter."""
    cost_budget: float | None = None
    """With ``reward="constrained"``: train a Lagrangian PPO that keeps the share of ticks
    with D_t > D_req (``infos[agent]["cost_indicator"]``) at most this budget (0.1: 90 % of
    the time within D_req); None trains on the reward alone."""
    multiplier_lr: float = 0.05
    """Step of the Lagrange multiplier mu per rollout: mu += multiplier_lr (cost - budget)."""
    multiplier_init: float = 1.0
    """mu at the start; each robot's reward is r - mu x cost_indicator."""
    checkpoint_every: int = 500_000
    """Agent-steps between checkpoints."""
    seed: int = 0
    """Seed of the networks, the sampling and the env copies."""

    def __post_init__(self) -> None:
        if not isinstance(self.env, EnvConfig):
            raise ValueError(f"env={self.env!r} is not valid; give a ccpp_env.envs.EnvConfig")
        choices = {
            "algorithm": ALGORITHMS, "map": MAP_NAMES,
        }  # fmt: skip
        for name, allowed in choices.items():
            check_choice(name, getattr(self, name), allowed)
        positive = (
            "n_agents", "num_envs", "episode_ticks", "total_timesteps", "n_steps", "batch_size",
            "n_epochs", "hidden", "layers", "checkpoint_every",
        )  # fmt: skip
        for name in positive:
            check_int(name, getattr(self, name))
        for name, low, high in (
            ("learning_rate", 0.0, None), ("gamma", 0.0, 1.0), ("gae_lambda", 0.0, 1.0),
            ("clip_range", 0.0, None), ("ent_coef", None, None), ("vf_coef", 0.0, None),
        ):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name}={value!r} is not valid; it must be a number")
            if (low is not None and not value > low) or (high is not None and value > high):
                bounds = f"> {low}" + (f" and <= {high}" if high is not None else "")
                raise ValueError(f"{name}={value!r} is not valid; it must be {bounds}")
        if self.ent_coef < 0:
            raise ValueError(f"ent_coef={self.ent_coef!r} is not valid; it must be >= 0")
        if self.action_mode == "strategy" and self.algorithm == "ppo":
            raise ValueError(
                "algorithm='ppo' is not valid with action_mode='strategy': most robots may only "
                "NOOP at most steps, which only maskable_ppo knows; use algorithm='maskable_ppo'"
            )
        if self.cost_budget is not None:
            if self.env.reward != "constrained":
                raise ValueError(
                    f"cost_budget={self.cost_budget!r} needs env.reward='constrained', not "
                    f"{self.env.reward!r}"
                )
            check_number("cost_budget", self.cost_budget, minimum=0, maximum=1)
        check_number("multiplier_lr", self.multiplier_lr, minimum=0)
        check_number("multiplier_init", self.multiplier_init, minimum=0)
        if self.batch_size > self.rollout_size:
            raise ValueError(
                f"batch_size={self.batch_size} is not valid; it must be at most the rollout "
                f"size n_steps x num_envs x n_agents = {self.rollout_size}"
            )

    @property
    def action_mode(self) -> str:
        """The env's action mode: ``move`` or ``strategy``."""
        return self.env.action_mode

    @property
    def rollout_size(self) -> int:
        """Agent-steps per rollout."""
        return self.n_steps * self.num_envs * self.n_agents

    def env_kwargs(self) -> dict[str, Any]:
        """Arguments of ``parallel_env`` / ``make_vec_env`` for this recipe's env."""
        length: dict[str, Any] = {"max_ticks": None}
        length.update(episode_length(self.action_mode, self.episode_ticks))
        return {
            "map_name": self.map, "n_agents": self.n_agents,
            "env_config": dataclasses.replace(self.env, **length),
        }  # fmt: skip

    def as_dict(self) -> dict[str, Any]:
        """The recipe as plain values (what ``recipe.json`` and the model hold)."""
        return dataclasses.asdict(self)

    def flat(self) -> dict[str, Any]:
        """``as_dict`` with the env's fields beside the others, as ``env.<field>``."""
        values = self.as_dict()
        env = values.pop("env")
        return {**values, **{f"env.{name}": value for name, value in env.items()}}

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Recipe:
        """The recipe of ``as_dict``; unknown keys are an error.

        The env's fields may also stand beside the others, as in recipes written before the
        recipe held an ``EnvConfig`` (the committed models carry such recipes), and their
        ``initial_battery`` is the env's ``start`` (``full``: ``paper``).
        """
        values = dict(values)
        env = dict(values.pop("env", None) or {})
        env.update({name: values.pop(name) for name in ENV_FIELDS if name in values})
        if "initial_battery" in values:
            battery = values.pop("initial_battery")
            check_choice("initial_battery", battery, ("staggered", "full"))
            env.setdefault("start", "paper" if battery == "full" else "staggered")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise ValueError(f"unknown recipe field(s) {', '.join(unknown)}")
        return cls(env=dataclasses.replace(RECIPE_ENV, **env), **values)


def episode_length(action_mode: str, ticks: int) -> dict[str, int]:
    """``parallel_env`` arguments for episodes of ``ticks`` ticks in ``action_mode``.

    A move step is a tick (``max_cycles``); a strategy step plays to the next decision, so
    the episode is cut by ``max_ticks``.
    """
    if action_mode == "move":
        return {"max_cycles": ticks}
    return {"max_ticks": ticks, "max_cycles": 2**62}


def default_recipe(action_mode: str = "move", **changes: Any) -> Recipe:
    """The documented default recipe of ``action_mode``, with ``changes``.

    Both: 4 copies x 20 robots, episodes of 5,000 ticks, rollouts of 64 steps (5,120
    agent-steps), minibatches of 1,024, 4 epochs, gamma 0.99. ``move``: PPO, each robot's own
    reward scaled by SB3's VecNormalize, entropy 0.01, 5 M agent-steps, the most likely action
    when acting. ``strategy``: MaskablePPO, the team reward unscaled, entropy 0.1, 3 M
    agent-steps, sampled choices when acting. ``changes`` may name ``EnvConfig`` fields
    (``obs_radius=5``): they change the recipe's ``env``.
    ``docs/learning.md`` gives the measurements behind each choice.
    """
    check_choice("action_mode", action_mode, ACTION_MODES)
    env: dict[str, Any] = {"action_mode": action_mode}
    base: dict[str, Any] = {}
    if action_mode == "strategy":
        base.update(algorithm="maskable_ppo", total_timesteps=3_000_000, sample_actions=True,
                    ent_coef=0.1)  # fmt: skip
    else:
        env.update(team_reward=False)
        base.update(ent_coef=0.01, normalize_reward=True)
    env.update({name: changes.pop(name) for name in ENV_FIELDS if name in changes})
    return Recipe(env=dataclasses.replace(RECIPE_ENV, **env), **{**base, **changes})


def constrained_recipe(**changes: Any) -> Recipe:
    """The constrained learned policy's recipe (Lagrangian MaskablePPO, strategy mode).

    The default strategy recipe, trained on ``reward="constrained"`` from ``warm`` starts with
    a Lagrange multiplier that keeps the ticks over D_req at 10 % (``cost_budget=0.1``), moved
    by 0.05 x the violation per rollout from mu = 1 (a step of 0.5 oscillated between resting
    and working to the end of a run on map d).
    ``docs/learning.md`` gives its budget, seeds and learning curve.
    """
    chosen = {"reward": "constrained", "start": "warm", "cost_budget": 0.1,
              "multiplier_lr": 0.05, "multiplier_init": 1.0}  # fmt: skip
    return default_recipe("strategy", **{**chosen, **changes})
