"""Pictures of the mining world (SPEC §1) in the style of the paper's Fig. 6.

Everything is drawn in continuous grid coordinates: cell ``(x, y)`` is the square
``[x, x+1] × [y, y+1]``, y grows to the south, so the y axis is inverted and ``(0, 0)`` is the
top-left (north-west) corner. A robot whose north-west cell is ``(x, y)`` covers
``[x, x+2] × [y, y+2]`` and its centre is the grid vertex ``(x+1, y+1)``; the beacon sits on a
grid vertex.

Only matplotlib's Agg canvas is used (figures are built with :class:`matplotlib.figure.Figure`,
never through pyplot), so nothing here opens a window or touches the global pyplot state.

* :func:`draw_state` — one state on a given Axes.
* :func:`render_png` — one state to a PNG file.
* :func:`render_gif` — an episode (a stacked trajectory) to an animated GIF.
* :func:`snapshot_grid` — a row of panels at chosen timesteps, each with the robots' paths.
"""

from __future__ import annotations

from pathlib import Path

import jax
import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap, to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle
from PIL import Image

from antjax.world import layout, metrics
from antjax.world.state import to_numpy

# Floor colours indexed by the layout codes FLOOR, BLUE, RED, ORANGE.
FLOOR_COLOURS = ("#ece6d6", "#3f6fd8", "#d64541", "#f39c34")
GRID_COLOUR = "#b9b09b"
UNIT_COLOUR = "#222222"  # resource units, on the floor and in a scoop
BEACON_ON = "#ffd700"
BEACON_OFF = "#9a9a9a"
MARK_COLOUR = "#ffffff"  # highlighted events (hand-offs) in snapshots
# Robot colours chosen to stand out from the blue / red / orange floor cues.
ROBOT_COLOURS = ("#2ca02c", "#9467bd", "#e377c2", "#17becf", "#8c564b", "#bcbd22", "#5a5a5a",
                 "#006d5b")
# Forward vectors (x, y) for headings 0 N, 1 E, 2 S, 3 W (y to the south).
FORWARD = np.array([(0, -1), (1, 0), (0, 1), (-1, 0)], dtype=float)

PANEL_INCHES = 5.5  # side of a square world's panel
DEFAULT_DPI = 110

assert len(FLOOR_COLOURS) == len(layout.COLOUR_NAMES)


def robot_colours(n: int) -> list[str | tuple]:
    """``n`` distinct robot colours (a fixed palette up to 8 robots, then evenly spaced hues)."""
    if n <= len(ROBOT_COLOURS):
        return list(ROBOT_COLOURS[:n])
    cmap = colormaps["hsv"]
    return [cmap(i / n) for i in range(n)]


def fitness(params, state) -> float:
    """Episode fitness of ``state`` (SPEC §1.7) as a Python float; 0 with no units."""
    return float(metrics.fitness(params, state))


def default_title(params, state) -> str:
    """``t = …   fitness …`` as used for snapshots and GIF frames."""
    in_dump = np.asarray(params.in_dump, bool)
    n_in = int(np.asarray(state.resources)[in_dump].sum())
    total = int(np.asarray(state.total_units))
    return (f"t = {int(np.asarray(state.t))}   fitness = {fitness(params, state):.2f}"
            f"   ({n_in}/{total} units in dump)")


def _luminance(colour) -> float:
    r, g, b = to_rgb(colour)
    return 0.299 * r + 0.587 * g + 0.114 * b


class _Scene:
    """All artists of one panel, created once and updated per state (cheap animation)."""

    def __init__(self, ax, params, n_robots: int):
        self.ax = ax
        self.width, self.height = int(params.width), int(params.height)
        self.in_dump = np.asarray(params.in_dump, bool)
        w, h = self.width, self.height
        colour = np.asarray(params.colour)

        ax.set_xlim(0, w)
        ax.set_ylim(h, 0)  # y grows to the south: (0, 0) top-left
        ax.set_aspect("equal")
        ax.apply_aspect()
        fig = ax.figure
        box = ax.get_position()
        # One cell's side in typographic points, to scale markers and text with the panel.
        self.cell_pt = box.width * fig.get_figwidth() * 72.0 / w
        cp = self.cell_pt

        ax.imshow(colour, cmap=ListedColormap(FLOOR_COLOURS), vmin=-0.5,
                  vmax=len(FLOOR_COLOURS) - 0.5, extent=(0, w, h, 0), origin="upper",
                  interpolation="nearest", zorder=0)
        segs = [[(x, 0), (x, h)] for x in range(w + 1)] + [[(0, y), (w, y)] for y in range(h + 1)]
        ax.add_collection(LineCollection(segs, colors=GRID_COLOUR, linewidths=0.4, zorder=1))
        step = 5 if max(w, h) <= 60 else 10 * max(1, max(w, h) // 100)
        ax.set_xticks(range(0, w + 1, step))
        ax.set_yticks(range(0, h + 1, step))
        ax.tick_params(labelsize=max(5.0, min(8.0, 0.45 * cp)), length=2, pad=1)
        ax.xaxis.tick_top()

        # Beacon: a star on its vertex, gold when on, hollow grey when off.
        bx, by = np.asarray(params.beacon, float)
        on = bool(np.asarray(params.beacon_on))
        ax.plot([bx], [by], marker="*", markersize=1.15 * cp,
                markerfacecolor=BEACON_ON if on else "none",
                markeredgecolor="#5c4a00" if on else BEACON_OFF,
                markeredgewidth=0.8 if on else 1.2, linestyle="none", zorder=1.5)

        # Resource piles: one dot per occupied cell, the count written on piles of more than 1.
        self.units = ax.scatter(np.empty(0), np.empty(0), s=np.empty(0), marker="o",
                                c=UNIT_COLOUR, linewidths=0, zorder=2)
        self.pile_texts: list = []
        self.pile_fontsize = max(4.0, 0.42 * cp)

        self.colours = robot_colours(n_robots)
        self.trails = [ax.plot([], [], color=c, lw=max(0.8, 0.09 * cp), alpha=0.75,
                               solid_capstyle="round", solid_joinstyle="round", zorder=3)[0]
                       for c in self.colours]
        self.trail_starts = [ax.plot([], [], marker="o", markersize=0.35 * cp, color=c,
                                     markeredgecolor="white", markeredgewidth=0.5,
                                     linestyle="none", zorder=3)[0] for c in self.colours]
        self.blocks, self.wedges, self.ids, self.loads = [], [], [], []
        for i, c in enumerate(self.colours):
            self.blocks.append(ax.add_patch(Rectangle(
                (0, 0), 2, 2, facecolor=c, alpha=0.9, edgecolor="black", linewidth=0.8,
                zorder=4)))
            self.wedges.append(ax.add_patch(Polygon(
                np.zeros((3, 2)), closed=True, facecolor="white", edgecolor="black",
                linewidth=0.8, zorder=5)))
            ink = "black" if _luminance(c) > 0.55 else "white"
            self.ids.append(ax.text(0, 0, str(i), ha="center", va="center", color=ink,
                                    fontsize=max(4.0, 0.55 * cp), fontweight="bold", zorder=5))
            self.loads.append(ax.text(0, 0, "", ha="center", va="center", color="white",
                                      fontsize=max(4.0, 0.4 * cp), fontweight="bold", zorder=5))
        self.title = None
        self.animated = False

    def dynamic_artists(self) -> list:
        """The artists that change between states, in drawing (z) order."""
        arts = [self.units, *self.pile_texts, *self.trails, *self.trail_starts, *self.blocks,
                *self.wedges, *self.ids, *self.loads, self.ax.title]
        return sorted(arts, key=lambda a: a.get_zorder())

    def animate(self):
        """Mark the dynamic artists animated: a full draw then paints only the static scene."""
        self.animated = True
        for a in self.dynamic_artists():
            a.set_animated(True)

    def update(self, state, trajectories=None, title=None):
        resources = np.asarray(state.resources)
        ys, xs = np.nonzero(resources > 0)
        counts = resources[ys, xs]
        cp = self.cell_pt
        self.units.set_offsets(np.column_stack([xs + 0.5, ys + 0.5]) if len(xs)
                               else np.empty((0, 2)))
        self.units.set_sizes(np.where(counts > 1, (0.78 * cp) ** 2, (0.42 * cp) ** 2))
        for t in self.pile_texts:
            t.remove()
        self.pile_texts = [
            self.ax.text(x + 0.5, y + 0.5, str(n), ha="center", va="center", color="white",
                         fontsize=self.pile_fontsize, fontweight="bold", zorder=2.5,
                         animated=self.animated)
            for x, y, n in zip(xs, ys, counts, strict=True) if n > 1]

        pos = np.asarray(state.pos).reshape(-1, 2)
        heading = np.asarray(state.heading).reshape(-1)
        carried = np.asarray(state.carried).reshape(-1)
        for i in range(len(self.colours)):
            x, y = pos[i]
            centre = np.array([x + 1.0, y + 1.0])
            f = FORWARD[int(heading[i]) % 4]
            r = np.array([-f[1], f[0]])  # f turned 90° clockwise (y to the south)
            self.blocks[i].set_xy((x, y))
            tip, base = centre + 0.85 * f, centre + 0.1 * f
            self.wedges[i].set_xy(np.array([tip, base + 0.5 * r, base - 0.5 * r]))
            loaded = carried[i] > 0
            self.wedges[i].set_facecolor(UNIT_COLOUR if loaded else "white")
            self.loads[i].set_position(centre + 0.36 * f)
            self.loads[i].set_text(str(int(carried[i])) if carried[i] > 1 else "")
            self.ids[i].set_position(centre - 0.5 * f)

        if trajectories is not None:
            tr = np.asarray(trajectories).reshape(-1, len(self.colours), 2)
        for i, (line, start) in enumerate(zip(self.trails, self.trail_starts, strict=True)):
            if trajectories is None or len(tr) == 0:
                line.set_data([], [])
                start.set_data([], [])
            else:
                line.set_data(tr[:, i, 0] + 1.0, tr[:, i, 1] + 1.0)
                start.set_data([tr[0, i, 0] + 1.0], [tr[0, i, 1] + 1.0])

        if title:
            if self.title is None:
                self.title = self.ax.set_title(title, fontsize=max(7.0, min(11.0, 0.6 * cp)),
                                               pad=14)
            else:
                self.title.set_text(title)
        elif self.title is not None:
            self.title.set_text("")


def draw_state(ax, params, state, trajectories=None, title=None):
    """Draw one world state on a matplotlib Axes (continuous grid coordinates, y inverted).

    Floor colours with a grid, resource piles as dots (the count written on piles of more
    than one unit), each robot as its 2 × 2 block in its own colour with its id on the rear
    half and a wedge pointing along its heading (black wedge = carrying, white = empty scoop;
    the count is written when a robot carries more than one), and the beacon as a star on
    its grid vertex (gold when on, hollow grey when off).

    ``trajectories``: optional int[T, N, 2] north-west cells over time, drawn as one line per
    robot through its block centres ``(x+1, y+1)``, with a dot at the start. ``title``: a
    string, or ``None`` for ``t = …  fitness = …``; pass ``""`` for none.
    Returns the Axes.
    """
    state = to_numpy(state)
    if np.ndim(state.pos) != 2:
        raise ValueError(f"draw_state needs one state, got pos of shape {np.shape(state.pos)}; "
                         "slice a trajectory or batch first")
    scene = _Scene(ax, to_numpy(params), np.shape(state.pos)[0])
    scene.update(state, trajectories, default_title(params, state) if title is None else title)
    return ax


def new_figure(params, ncols: int = 1, dpi: int = DEFAULT_DPI, panel_inches=PANEL_INCHES):
    """A headless (Agg) Figure with ``ncols`` panels sized to the grid's aspect ratio.

    Returns ``(fig, axes)`` with ``axes`` a list of length ``ncols``.
    """
    w, h = int(params.width), int(params.height)
    pw = panel_inches * w / max(w, h)
    ph = panel_inches * h / max(w, h)
    left, right, top, bottom, gap = 0.35, 0.15, 0.75, 0.15, 0.4
    fig_w = left + right + ncols * pw + (ncols - 1) * gap
    fig_h = top + bottom + ph
    fig = Figure(figsize=(fig_w, fig_h), dpi=dpi)
    FigureCanvasAgg(fig)
    axes = [fig.add_axes(((left + k * (pw + gap)) / fig_w, bottom / fig_h, pw / fig_w,
                          ph / fig_h)) for k in range(ncols)]
    return fig, axes


def figure_rgb(fig) -> np.ndarray:
    """Render a Figure on its Agg canvas; uint8[rows, cols, 3]."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def render_png(params, state, path, trajectories=None, title=None, dpi: int = DEFAULT_DPI):
    """Snapshot one state to a PNG file (see :func:`draw_state`). Returns the path."""
    fig, (ax,) = new_figure(params, dpi=dpi)
    draw_state(ax, params, state, trajectories=trajectories, title=title)
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


def _time_index(traj) -> np.ndarray:
    """Timestep of each frame: the states' ``t`` when it increases, else the frame index."""
    n = np.shape(traj.pos)[0]
    t = np.asarray(traj.t).reshape(-1)
    if t.shape == (n,) and (n < 2 or np.all(np.diff(t) > 0)):
        return t.astype(int)
    return np.arange(n)


def _frame(traj, i):
    return jax.tree_util.tree_map(lambda a: a[i], traj)


def _check_trajectory(traj):
    if np.ndim(traj.pos) != 3:
        raise ValueError("a trajectory needs a leading time axis: pos of shape [T+1, N, 2], "
                         f"got {np.shape(traj.pos)}")


def render_gif(params, trajectory, path, fps: float = 8, every: int = 1, trail: int | None = 40,
               dpi: int = 80):
    """Render an episode to an animated GIF. Returns the path.

    ``trajectory``: a WorldState whose array fields have a leading time axis ``[T+1, ...]``
    (the initial state, then one per step), JAX or NumPy. Frames are the states
    ``0, every, 2·every, …`` plus the last one, each titled with its timestep and current
    fitness. ``trail``: how many past steps of each robot's path to draw (``None``: all of it,
    ``0``: none). The figure's artists are created once and updated per frame, so a 300-step
    episode takes seconds.
    """
    traj = to_numpy(trajectory)
    _check_trajectory(traj)
    params = to_numpy(params)
    n_states = np.shape(traj.pos)[0]
    every = max(1, int(every))
    idx = list(range(0, n_states, every))
    if idx[-1] != n_states - 1:
        idx.append(n_states - 1)
    times = _time_index(traj)
    positions = np.asarray(traj.pos)

    def show(i):
        state = _frame(traj, i)
        lo = 0 if trail is None else max(0, i - trail)
        trails = positions[lo:i + 1] if trail != 0 else None
        title = (f"t = {times[i]}   fitness = {fitness(params, state):.2f}"
                 + ("" if bool(params.beacon_on) else "   (beacon off)"))
        scene.update(state, trails, title)

    fig, (ax,) = new_figure(params, dpi=dpi)
    scene = _Scene(ax, params, np.shape(traj.pos)[1])
    # Blitting: paint the static scene (floor, grid, axes, beacon) once, then per frame restore
    # it and draw only the robots, piles, trails and title on top.
    show(idx[0])
    scene.animate()
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    frames = []
    palette = None
    for i in idx:
        show(i)
        canvas.restore_region(background)
        for artist in scene.dynamic_artists():
            fig.draw_artist(artist)
        img = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy())
        # One palette for the whole animation (no colour flicker between frames).
        if palette is None:
            palette = img.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
        frames.append(img.quantize(palette=palette, dither=Image.Dither.NONE))
    path = Path(path)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=1000.0 / fps,
                   loop=0, optimize=False, disposal=1)
    return path


def snapshot_grid(params, trajectory, timesteps, path, dpi: int = DEFAULT_DPI,
                  panel_inches: float = 4.0, marks=()):
    """The paper's Fig. 6 layout: a row of panels at the given timesteps (frame indices into
    ``trajectory``, negative counting from the end), each showing the robots' paths from the
    start up to that time. ``marks``: hand-off events ``(t, x, y)`` to highlight (see
    :func:`antjax.world.events.handoff_events`); each panel shows those up to its time as
    stars on their cells, with the simulator's exact hand-off count so far in its legend.
    Returns the path of the written image (PNG unless the suffix says otherwise)."""
    traj = to_numpy(trajectory)
    _check_trajectory(traj)
    params = to_numpy(params)
    n_states = np.shape(traj.pos)[0]
    steps = [int(k) for k in np.atleast_1d(timesteps)]
    for k in steps:
        if not -n_states <= k < n_states:
            raise ValueError(f"timestep {k} is outside the trajectory's {n_states} states")
    steps = [k % n_states for k in steps]
    times = _time_index(traj)
    fig, axes = new_figure(params, ncols=len(steps), dpi=dpi, panel_inches=panel_inches)
    for ax, k in zip(axes, steps, strict=True):
        state = _frame(traj, k)
        title = f"t = {times[k]}   fitness = {fitness(params, state):.2f}"
        draw_state(ax, params, state, trajectories=traj.pos[:k + 1], title=title)
        shown = [(x + 0.5, y + 0.5) for t, x, y in marks if t <= times[k] and x >= 0]
        if shown:
            ax.scatter(*zip(*shown, strict=True), marker="*", s=140, color=MARK_COLOUR,
                       edgecolors="black", linewidths=0.8, zorder=10,
                       label=f"hand-offs so far: {int(state.handoffs)}")
            ax.legend(loc="lower right", fontsize=7)
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path
