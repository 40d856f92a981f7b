"""A plain reference of the dirt process, eq. (1), in numpy without numba.

:class:`BernoulliDirt` is the textbook reading of eq. (1): every tick every node v draws its
own Bernoulli(P_v) and gains one piece of dirt on success; a visit sets L_t(v) = 0. It costs
one random number per node per tick, which is what the fast core (:mod:`ccpp_env.core.dirt`)
avoids by sampling, per class of equal P_v, the next tick at which dirt arrives. The two are
equal in distribution; the statistical tests compare them, and ``benchmarks/speed.py`` times
them (with :meth:`BernoulliDirt.step_python`, a loop over nodes, to show what plain Python
costs).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import numpy.typing as npt


class BernoulliDirt:
    """Dirt on m nodes, one Bernoulli(P_v) draw per node per tick.

    Args:
        p: (m,) P_v per node, each in [0, 1].
        rng: the only source of randomness.

    Attributes:
        p: (m,) float64 P_v (read-only).
        amount: (m,) int64 L_t(v), the pieces of dirt now on each node.
        arrived: pieces that appeared so far.
        vacuumed: pieces cleaned so far.
        t: the last completed tick.

    Raises:
        ValueError: if ``p`` is not one-dimensional or a value lies outside [0, 1].
    """

    def __init__(self, p: npt.ArrayLike, rng: np.random.Generator) -> None:
        probabilities = np.array(p, dtype=np.float64)
        if probabilities.ndim != 1:
            raise ValueError(f"p must be one-dimensional, got shape {probabilities.shape}")
        if not np.all((probabilities >= 0.0) & (probabilities <= 1.0)):
            raise ValueError("p must hold probabilities in [0, 1]")
        probabilities.flags.writeable = False
        self.p = probabilities
        self.rng = rng
        self.amount = np.zeros(len(probabilities), dtype=np.int64)
        self.arrived = 0
        self.vacuumed = 0
        self.t = 0
        self._p_list: list[float] = probabilities.tolist()

    @property
    def remaining(self) -> int:
        """Pieces on the floor now, sum_v L_t(v) (= arrived - vacuumed)."""
        return self.arrived - self.vacuumed

    def totals(self) -> dict[str, int]:
        """The counters ``arrived``, ``vacuumed`` and ``remaining``."""
        return {"arrived": self.arrived, "vacuumed": self.vacuumed, "remaining": self.remaining}

    def step(self) -> int:
        """Play one tick, eq. (1) second case, vectorised; return the pieces that appeared."""
        gained = self.rng.random(len(self.p)) < self.p
        self.amount += gained
        count = int(np.count_nonzero(gained))
        self.arrived += count
        self.t += 1
        return count

    def step_python(self) -> int:
        """Play one tick like :meth:`step`, but with a Python loop and one draw per node."""
        draw = self.rng.random
        amount = self.amount
        count = 0
        for v, p_v in enumerate(self._p_list):
            if draw() < p_v:
                amount[v] += 1
                count += 1
        self.arrived += count
        self.t += 1
        return count

    def run(self, ticks: int, *, python: bool = False) -> int:
        """Play ``ticks`` ticks with :meth:`step` (or :meth:`step_python`); return the arrivals."""
        step = self.step_python if python else self.step
        return sum(step() for _ in range(ticks))

    def clean(self, nodes: int | Iterable[int]) -> int:
        """Vacuum ``nodes`` (eq. 1 first case: L_t(v) = 0); return the pieces removed.

        Args:
            nodes: a node index or indices; a repeated node is cleaned once.
        """
        if not isinstance(nodes, (int, np.integer, np.ndarray)):
            nodes = list(nodes)
        index = np.unique(np.asarray(nodes, dtype=np.int64))
        pieces = int(self.amount[index].sum())
        self.amount[index] = 0
        self.vacuumed += pieces
        return pieces


__all__ = ["BernoulliDirt"]
