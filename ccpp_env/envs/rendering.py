"""Pictures of the floor: a dirt heat map with walls, the base and robots coloured by battery.

``rgb_frame`` without a ``status`` draws the floor alone, (H * cell, W * cell, 3). With a
:class:`FrameStatus` it draws the frame of ``render_mode="rgb_array"``, top to bottom: a status
strip (tick, the last closed window's D and C, D_req, and a gauge of D against D_req), the
floor, the base bay (one slot per robot: those at the base first, filled in their battery
colour, then the others as empty outlines) and a legend. Words are drawn with Pillow's default
bitmap font when Pillow is importable; without it the same layout is drawn without words (the
gauge, the bay, the swatches and the scales remain). The shape depends only on the map,
``cell`` and the number of robots (:func:`frame_shape`), never on the tick.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ccpp_env.extras import DependencyNotInstalled

WALL = np.array([40, 40, 48], dtype=np.uint8)
BASE = np.array([60, 110, 230], dtype=np.uint8)
CLEAN = np.array([245, 245, 240], dtype=np.uint8)
DIRTY = np.array([120, 70, 20], dtype=np.uint8)
PANEL = np.array([18, 18, 22], dtype=np.uint8)
INK = (235, 235, 235)
ALERT = (240, 90, 70)
DIM = np.array([90, 90, 100], dtype=np.uint8)

PAD, LINE, CHAR, GAUGE = 4, 12, 6, 4  # margins, text line, bitmap font glyph width, gauge
MIN_WIDTH = 52 * CHAR  # room for the status line and the legend
SLOT, SLOT_STEP, LABEL = 6, 8, 14 * CHAR  # base bay: slot side, slot pitch, "base 12/20" width
STRIP = PAD + LINE + 2 + GAUGE + PAD
LEGEND = 2 * LINE + PAD


@dataclass(frozen=True)
class FrameStatus:
    """What the frame says besides the floor.

    Attributes:
        tick: ticks played.
        D: the last closed window's D (eq. 7; 0.0 before the first).
        C: the last closed window's C (eq. 8; 0.0 before the first).
        d_req: the requirement D_req (None: none).
    """

    tick: int
    D: float
    C: float
    d_req: float | None = None

    @property
    def over(self) -> bool:
        """Whether D exceeds D_req."""
        return self.d_req is not None and self.D > self.d_req

    def line(self) -> str:
        """``t 500  D 12.3  D_req 600  C 4.56``."""
        d_req = "none" if self.d_req is None else f"{self.d_req:g}"
        return f"t {self.tick}  D {self.D:.1f}  D_req {d_req}  C {self.C:.2f}"


def battery_colours(level: np.ndarray) -> np.ndarray:
    """(n, 3) uint8: red for an empty battery (level 0) through to green for a full one (1)."""
    level = np.asarray(level, dtype=np.float64)
    return np.stack([255 * (1 - level), 200 * level, np.full_like(level, 40)], -1).astype(np.uint8)


def _bay_rows(content: int, n_agents: int) -> tuple[int, int]:
    per_row = max((content - LABEL) // SLOT_STEP, 1)
    return per_row, -(-n_agents // per_row)


def frame_shape(height: int, width: int, n_agents: int, cell: int = 4) -> tuple[int, int, int]:
    """The shape of every annotated frame of an H x W map with ``n_agents`` robots."""
    content = max(width * cell, MIN_WIDTH)
    rows = _bay_rows(content, n_agents)[1]
    bay = max(LINE, rows * SLOT_STEP) + PAD
    return STRIP + height * cell + PAD + bay + LEGEND, content + 2 * PAD, 3


def rgb_frame(
    floor: np.ndarray,
    rc: np.ndarray,
    dirt: np.ndarray,
    base_rc: tuple[int, int] | tuple[tuple[int, int], ...],
    positions: np.ndarray,
    battery_fraction: np.ndarray,
    cell: int = 4,
    *,
    status: FrameStatus | None = None,
    text: bool | None = None,
) -> np.ndarray:
    """The floor, (H * cell, W * cell, 3) uint8, or with ``status`` the annotated frame.

    Args:
        floor: (H, W) bool, True where a node exists.
        rc: (m, 2) row and column of each node.
        dirt: (m,) pieces of dirt L_t(v) per node (shaded up to 3 pieces, then saturated).
        base_rc: row and column of the base, or of every base.
        positions: (n,) node of each robot.
        battery_fraction: (n,) b / B_max of each robot: red when empty, green when full.
        cell: pixels per grid cell.
        status: draw the status strip, the base bay and the legend (shape: ``frame_shape``).
        text: words in the annotated frame: None if Pillow is importable, True (needs Pillow)
            or False.

    Raises:
        DependencyNotInstalled: for ``text=True`` without Pillow.
    """
    height, width = floor.shape
    image = np.empty((height, width, 3), dtype=np.uint8)
    image[:] = WALL
    shade = np.minimum(np.asarray(dirt, dtype=np.float64) / 3.0, 1.0)[:, None]
    image[rc[:, 0], rc[:, 1]] = (CLEAN * (1 - shade) + DIRTY * shade).astype(np.uint8)
    for base in _cells(base_rc):
        image[base] = BASE
    image = np.kron(image, np.ones((cell, cell, 1), dtype=np.uint8))
    inset = max(cell // 4, 0)
    battery_fraction = np.asarray(battery_fraction, dtype=np.float64)
    for node, colour in zip(positions, battery_colours(battery_fraction), strict=True):
        r, c = rc[node]
        image[
            r * cell + inset : (r + 1) * cell - inset, c * cell + inset : (c + 1) * cell - inset
        ] = colour
    if status is None:
        return image
    words: list[tuple[int, int, str, tuple[int, int, int]]] = []
    frame = np.empty(frame_shape(height, width, len(positions), cell), dtype=np.uint8)
    frame[:] = PANEL
    content = frame.shape[1] - 2 * PAD
    _status_strip(frame, status, words)
    left = PAD + (content - width * cell) // 2
    frame[STRIP : STRIP + height * cell, left : left + width * cell] = image
    at_base = np.isin(np.asarray(positions), _base_nodes(rc, base_rc))
    y = STRIP + height * cell + PAD
    y = _base_bay(frame, y, at_base, battery_fraction, words)
    _legend(frame, y, words)
    use_text = _pillow() is not None if text is None else text
    return _draw_words(frame, words) if use_text else frame


def _cells(base_rc: tuple[int, int] | tuple[tuple[int, int], ...]) -> list[tuple[int, int]]:
    """One base's (row, col), or several, as a list of cells."""
    if len(base_rc) and isinstance(base_rc[0], (int, np.integer)):
        return [(int(base_rc[0]), int(base_rc[1]))]
    return [(int(r), int(c)) for r, c in base_rc]  # type: ignore[misc]


def _base_nodes(
    rc: np.ndarray, base_rc: tuple[int, int] | tuple[tuple[int, int], ...]
) -> list[int]:
    return [int(np.flatnonzero((rc[:, 0] == r) & (rc[:, 1] == c))[0]) for r, c in _cells(base_rc)]


def _status_strip(frame: np.ndarray, status: FrameStatus, words: list) -> None:
    """The status line and the gauge of D: full at 2 D_req, marked at D_req, red above it."""
    words.append((PAD, PAD, status.line(), ALERT if status.over else INK))
    top, right = PAD + LINE + 2, frame.shape[1] - PAD
    frame[top : top + GAUGE, PAD:right] = DIM
    if status.d_req is None or status.d_req <= 0:
        return
    share = min(status.D / (2 * status.d_req), 1.0)
    filled = PAD + round(share * (right - PAD))
    frame[top : top + GAUGE, PAD:filled] = ALERT if status.over else BASE
    middle = (PAD + right) // 2
    frame[top - 1 : top + GAUGE + 1, middle] = INK


def _base_bay(
    frame: np.ndarray, y: int, at_base: np.ndarray, battery: np.ndarray, words: list
) -> int:
    """``base k/n`` and one slot per robot; returns the y below the bay."""
    n = len(at_base)
    words.append((PAD, y, f"base {int(at_base.sum())}/{n}", INK))
    per_row, rows = _bay_rows(frame.shape[1] - 2 * PAD, n)
    order = np.concatenate([np.flatnonzero(at_base), np.flatnonzero(~at_base)])
    colours = battery_colours(battery)
    for k, robot in enumerate(order):
        top = y + 2 + (k // per_row) * SLOT_STEP
        left = PAD + LABEL + (k % per_row) * SLOT_STEP
        slot = frame[top : top + SLOT, left : left + SLOT]
        if at_base[robot]:
            slot[:] = colours[robot]
        else:
            slot[:] = DIM
            slot[1:-1, 1:-1] = PANEL
    return y + max(LINE, rows * SLOT_STEP) + PAD


def _legend(frame: np.ndarray, y: int, words: list) -> None:
    """Wall, base, the dirt scale (0..3+ pieces) and the battery scale (empty..full)."""
    dirt = [CLEAN * (1 - s) + DIRTY * s for s in np.linspace(0, 1, 4)]
    rows = [
        [([WALL], "wall"), ([BASE], "base"), (dirt, "dirt 0..3+ pieces")],
        [(list(battery_colours(np.linspace(0, 1, 5))), "battery empty..full"),
         ([None], "away from the base")],
    ]  # fmt: skip
    for line, items in enumerate(rows):
        top, x = y + line * LINE + 2, PAD
        for swatches, label in items:
            for colour in swatches:
                box = frame[top : top + 8, x : x + 8]
                if colour is None:  # an empty bay slot
                    box[:] = DIM
                    box[1:-1, 1:-1] = PANEL
                else:
                    box[:] = np.asarray(colour, dtype=np.uint8)
                x += 8
            words.append((x + 3, top - 2, label, INK))
            x += 3 + CHAR * len(label) + 10


@functools.cache
def _pillow() -> Any:
    """(ImageDraw module, the default bitmap font, Image module), or None without Pillow."""
    try:
        from PIL import Image, ImageDraw, ImageFont
    except ImportError:
        return None
    bitmap = getattr(ImageFont, "load_default_imagefont", ImageFont.load_default)
    return ImageDraw, bitmap(), Image


def _draw_words(frame: np.ndarray, words: list) -> np.ndarray:
    pillow = _pillow()
    if pillow is None:
        raise DependencyNotInstalled(
            "text in frames needs Pillow: pip install 'ccpp-env[plot]' (or render with text=False)"
        )
    image_draw, font, image_module = pillow
    picture = image_module.fromarray(frame)
    draw = image_draw.Draw(picture)
    for x, y, word, colour in words:
        draw.text((x, y), word, fill=colour, font=font)
    return np.array(picture)


def ansi_frame(
    floor: np.ndarray, rc: np.ndarray, dirt: np.ndarray,
    base_rc: tuple[int, int] | tuple[tuple[int, int], ...],
    positions: np.ndarray, status: FrameStatus | None = None,
) -> str:  # fmt: skip
    """A text picture of the floor, one line per row, after a header line with ``status``.

    ``#`` wall, ``B`` base, ``.`` clean, ``:`` one or two pieces of dirt, ``*`` three or more,
    and robots as their count on the node (``9`` for nine or more). The header reads
    ``tick 0  D 0.0  C 0.00  D_req none  at base 2/2``.
    """
    height, width = floor.shape
    grid = np.full((height, width), "#", dtype="<U1")
    symbols = np.array([".", ":", ":", "*"])
    grid[rc[:, 0], rc[:, 1]] = symbols[np.minimum(np.asarray(dirt), 3)]
    for base in _cells(base_rc):
        grid[base] = "B"
    counts = np.bincount(positions, minlength=len(rc))
    for node in np.flatnonzero(counts):
        grid[rc[node, 0], rc[node, 1]] = str(min(counts[node], 9))
    lines = ["".join(line) for line in grid]
    if status is not None:
        d_req = "none" if status.d_req is None else f"{status.d_req:g}"
        home = int(counts[_base_nodes(rc, base_rc)].sum())
        lines.insert(0, f"tick {status.tick}  D {status.D:.1f}  C {status.C:.2f}  "
                        f"D_req {d_req}  at base {home}/{len(positions)}")  # fmt: skip
    return "\n".join(lines)
