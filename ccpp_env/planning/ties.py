"""Argmax with ties broken uniformly at random, one candidate at a time (reservoir sampling).

Every "the largest ..., ties at random" of the paper's agents (GPG, RS, BNPS, AMTDS's greedy
choice) runs through ``offer``, so they all spend random numbers the same way: one draw per
candidate that ties the best so far, none otherwise.
"""

from __future__ import annotations

import numpy as np

from ccpp_env.core.jit import inline_kernel


@inline_kernel
def offer(
    score: float, best: float, ties: int, rng: np.random.Generator
) -> tuple[bool, float, int]:
    """Offer a candidate with ``score`` to a running argmax.

    Args:
        score: the candidate's score.
        best: the best score so far (ignored while ``ties`` is 0).
        ties: how many candidates hold ``best``; 0 before the first candidate.
        rng: the random generator.

    Returns:
        Whether the candidate becomes the choice, and the new ``best`` and ``ties``. After n
        offers each candidate that holds the maximum is the choice with probability 1 / k,
        k being how many hold it.
    """
    if ties == 0 or score > best:
        return True, score, 1
    if score == best:
        ties += 1
        return rng.random() * ties < 1.0, best, ties
    return False, best, ties
