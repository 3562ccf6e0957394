"""Board frames as uint8 RGB arrays (no matplotlib): zone, goals, trails, robots."""

from __future__ import annotations

import numpy as np

from ..kernels.grid import OWN_GOAL, ZONE

PX_PER_CM = 8
BODY_RADIUS_CM = 2.5
MARGIN_CM = 3     # room for a robot's body on the board edge
# One colour per robot (goal, trail and body), repeating after ten robots.
COLOURS = np.array([[31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40],
                    [148, 103, 189], [140, 86, 75], [227, 119, 194], [127, 127, 127],
                    [188, 189, 34], [23, 190, 207]], np.uint8)
BACKGROUND = np.array([250, 250, 245], np.uint8)
GRID = np.array([225, 225, 215], np.uint8)
ZONE_RGB = np.array([150, 150, 150], np.uint8)


def check_render_mode(render_mode: str | None, modes: list[str]) -> None:
    """An environment's render_mode: None or one of its metadata's ``modes``."""
    if render_mode not in (None, *modes):
        raise ValueError(f"render_mode = {render_mode!r}: expected None, 'human' or "
                         f"'rgb_array'")


class Canvas:
    """An RGB image of a board of ``size`` lattice points with a margin on each side."""

    def __init__(self, size: int):
        self.size = size
        self.side = (size - 1 + 2 * MARGIN_CM) * PX_PER_CM
        self.img = np.empty((self.side, self.side, 3), np.uint8)
        self.img[:] = BACKGROUND

    def _px(self, x: float, y: float) -> tuple[int, int]:
        """(row, column) of board point (x, y); +y points up."""
        return (int(round(self.side - 1 - (y + MARGIN_CM) * PX_PER_CM)),
                int(round((x + MARGIN_CM) * PX_PER_CM)))

    def rect(self, x0: float, y0: float, x1: float, y1: float, rgb) -> None:
        r1, c0 = self._px(x0, y0)
        r0, c1 = self._px(x1, y1)
        self.img[max(r0, 0):max(r1 + 1, 0), max(c0, 0):max(c1 + 1, 0)] = rgb

    def disc(self, x: float, y: float, radius: float, rgb, rim=None) -> None:
        r, c = self._px(x, y)
        rad = radius * PX_PER_CM
        lo_r, lo_c = max(int(r - rad), 0), max(int(c - rad), 0)
        rows, cols = np.ogrid[lo_r:min(int(r + rad) + 1, self.side),
                              lo_c:min(int(c + rad) + 1, self.side)]
        d2 = (rows - r) ** 2 + (cols - c) ** 2
        patch = self.img[lo_r:lo_r + d2.shape[0], lo_c:lo_c + d2.shape[1]]
        patch[d2 <= rad ** 2] = rgb
        if rim is not None:
            patch[(d2 <= rad ** 2) & (d2 >= (rad - 2) ** 2)] = rim

    def line(self, points: np.ndarray, rgb) -> None:
        """A 2-pixel polyline through board points (n, 2)."""
        for (ax, ay), (bx, by) in zip(points[:-1], points[1:]):
            for t in np.linspace(0.0, 1.0, 2 * PX_PER_CM):
                r, c = self._px(ax + t * (bx - ax), ay + t * (by - ay))
                self.img[max(r - 1, 0):r + 1, max(c - 1, 0):c + 1] = rgb


def frame(cell: np.ndarray, positions: np.ndarray, trails: list[list[tuple[float, float]]],
          parked: np.ndarray) -> np.ndarray:
    """An H x W x 3 uint8 picture of the board: grid every 5 cm, zone, goals, trails and
    robots as 5 cm discs in their goal's colour (paler once parked).

    cell: the World's (robots, size, size) cell codes; positions: (robots, 2) in cm,
    lattice points or the continuous centres of the physical motion models.
    """
    size = cell.shape[1]
    canvas = Canvas(size)
    for k in range(0, size, 5):
        canvas.rect(k - 0.06, 0, k + 0.06, size - 1, GRID)
        canvas.rect(0, k - 0.06, size - 1, k + 0.06, GRID)
    zone = np.argwhere(cell[0] == ZONE)
    if len(zone):
        (x0, y0), (x1, y1) = zone.min(axis=0), zone.max(axis=0)
        canvas.rect(x0 - 0.5, y0 - 0.5, x1 + 0.5, y1 + 0.5, ZONE_RGB)
    for i in range(cell.shape[0]):
        gx, gy = np.argwhere(cell[i] == OWN_GOAL)[0]
        canvas.rect(gx - 0.6, gy - 0.6, gx + 0.6, gy + 0.6, COLOURS[i % len(COLOURS)])
        if trails and len(trails[i]) > 1:
            canvas.line(np.asarray(trails[i], float), COLOURS[i % len(COLOURS)])
    for i, (x, y) in enumerate(positions):
        colour = COLOURS[i % len(COLOURS)].astype(float)
        if parked[i]:
            colour = 0.5 * colour + 0.5 * BACKGROUND
        canvas.disc(x, y, BODY_RADIUS_CM, colour.astype(np.uint8),
                    rim=(colour * 0.5).astype(np.uint8))
    return canvas.img


class Viewer:
    """A matplotlib window showing frames (render_mode 'human'), opened on first use."""

    def __init__(self):
        self.figure = self.image = None

    def show(self, img: np.ndarray, fps: float) -> None:
        import matplotlib.pyplot as plt

        if self.figure is None:
            self.figure = plt.figure("minibots")
            self.image = self.figure.gca().imshow(img)
            self.figure.gca().set_axis_off()
        self.image.set_data(img)
        plt.pause(1 / fps)

    def close(self) -> None:
        if self.figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self.figure)
            self.figure = self.image = None


def render_game(game, render_mode: str | None, viewer: Viewer, fps: float):
    """An environment's render(): the frame (rgb_array), or None after showing it (human)."""
    if render_mode is None:
        return None
    img = frame(game.world.cell, game.positions(), game.trails, game.parked)
    if render_mode == "rgb_array":
        return img
    viewer.show(img, fps)
    return None
