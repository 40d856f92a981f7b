"""Pictures of the floor: a dirt heat map with walls, the base and robots coloured by battery."""

from __future__ import annotations

import numpy as np

WALL = np.array([40, 40, 48], dtype=np.uint8)
BASE = np.array([60, 110, 230], dtype=np.uint8)
CLEAN = np.array([245, 245, 240], dtype=np.uint8)
DIRTY = np.array([120, 70, 20], dtype=np.uint8)


def rgb_frame(
    floor: np.ndarray,
    rc: np.ndarray,
    dirt: np.ndarray,
    base_rc: tuple[int, int],
    positions: np.ndarray,
    battery_fraction: np.ndarray,
    cell: int = 4,
) -> np.ndarray:
    """An (H * cell, W * cell, 3) uint8 image.

    Args:
        floor: (H, W) bool, True where a node exists.
        rc: (m, 2) row and column of each node.
        dirt: (m,) pieces of dirt L_t(v) per node (shaded up to 3 pieces, then saturated).
        base_rc: row and column of the base.
        positions: (n,) node of each robot.
        battery_fraction: (n,) b / B_max of each robot: red when empty, green when full.
        cell: pixels per grid cell.
    """
    height, width = floor.shape
    image = np.empty((height, width, 3), dtype=np.uint8)
    image[:] = WALL
    shade = np.minimum(np.asarray(dirt, dtype=np.float64) / 3.0, 1.0)[:, None]
    image[rc[:, 0], rc[:, 1]] = (CLEAN * (1 - shade) + DIRTY * shade).astype(np.uint8)
    image[base_rc] = BASE
    image = np.kron(image, np.ones((cell, cell, 1), dtype=np.uint8))
    inset = max(cell // 4, 0)
    for node, level in zip(positions, battery_fraction, strict=True):
        r, c = rc[node]
        colour = np.array([255 * (1 - level), 200 * level, 40], dtype=np.uint8)
        image[
            r * cell + inset : (r + 1) * cell - inset, c * cell + inset : (c + 1) * cell - inset
        ] = colour
    return image


def ansi_frame(
    floor: np.ndarray, rc: np.ndarray, dirt: np.ndarray, base_rc: tuple[int, int],
    positions: np.ndarray,
) -> str:  # fmt: skip
    """A text picture of the floor, one line per row.

    ``#`` wall, ``B`` base, ``.`` clean, ``:`` one or two pieces of dirt, ``*`` three or more,
    and robots as their count on the node (``9`` for nine or more).
    """
    height, width = floor.shape
    grid = np.full((height, width), "#", dtype="<U1")
    symbols = np.array([".", ":", ":", "*"])
    grid[rc[:, 0], rc[:, 1]] = symbols[np.minimum(np.asarray(dirt), 3)]
    grid[base_rc] = "B"
    counts = np.bincount(positions, minlength=len(rc))
    for node in np.flatnonzero(counts):
        grid[rc[node, 0], rc[node, 1]] = str(min(counts[node], 9))
    return "\n".join("".join(line) for line in grid)
