"""Rendering (antjax.world.render): files are written and what is drawn is where it belongs."""

from __future__ import annotations

import dataclasses

import jax
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

from antjax.config import WorldConfig
from antjax.world import layout, render
from antjax.world.state import WorldParams, state_from_arrays

W = H = 20
FORWARD = [(0, -1), (1, 0), (0, 1), (-1, 0)]


def _rgb255(colour) -> np.ndarray:
    return np.round(np.array(to_rgb(colour)) * 255).astype(int)


def _state(pos=((2, 2), (15, 3), (3, 15), (15, 15)), heading=(0, 1, 2, 3), carried=(0, 1, 0, 2),
           piles=None, t=0):
    resources = np.zeros((H, W), np.int32)
    piles = {(5, 5): 1, (16, 10): 4, (9, 8): 1} if piles is None else piles
    for (x, y), n in piles.items():
        resources[y, x] = n
    s = state_from_arrays(resources, np.array(pos), np.array(heading), carried=np.array(carried))
    return dataclasses.replace(s, t=np.int32(t))


def _trajectory(n_steps=6):
    """A hand-made episode: robots 0 and 1 walk east, 2 and 3 walk north, one cell a step."""
    states = []
    for t in range(n_steps + 1):
        pos = [(2 + t, 2), (4 + t, 16), (3, 14 - t), (15, 15 - t)]
        states.append(_state(pos=pos, heading=(1, 1, 0, 0), carried=(t % 2, 0, 1, 0), t=t))
    return jax.tree_util.tree_map(lambda *xs: np.stack(xs), *states)


@pytest.fixture(scope="module")
def params():
    return WorldParams.from_config(WorldConfig())


class Picture:
    """A rendered panel and a map from grid coordinates to its pixels."""

    def __init__(self, params, state, **kw):
        fig, (ax,) = render.new_figure(params, dpi=100)
        render.draw_state(ax, params, state, **kw)
        self.rgb = render.figure_rgb(fig).astype(int)
        self.ax = ax

    def px(self, x, y) -> tuple[int, int]:
        """(row, col) of the pixel at continuous grid point (x, y)."""
        dx, dy = self.ax.transData.transform((x, y))
        return int(round(self.rgb.shape[0] - dy)), int(round(dx))

    def at(self, x, y) -> np.ndarray:
        return self.rgb[self.px(x, y)]

    @property
    def cell_px(self) -> float:
        return abs(self.px(1, 0)[1] - self.px(0, 0)[1])


def _close(a, b, tol=6) -> bool:
    return bool(np.all(np.abs(np.asarray(a) - np.asarray(b)) <= tol))


def _far(a, b, dist=60) -> bool:
    return int(np.abs(np.asarray(a) - np.asarray(b)).sum()) > dist


@pytest.fixture(scope="module")
def picture(params):
    return Picture(params, _state())


def test_floor_colours_and_orientation(picture):
    floor, blue, red, orange = (_rgb255(c) for c in render.FLOOR_COLOURS)
    assert _close(picture.at(0.5, 5.5), orange) and _close(picture.at(10.5, 19.5), orange)
    assert _close(picture.at(7.5, 10.5), blue)  # outer ring of the dumping area
    assert _close(picture.at(8.5, 10.5), red)
    assert _close(picture.at(9.2, 10.8), floor)  # dump interior (cells 9, 10)
    assert _close(picture.at(11.5, 11.5), red)
    assert _close(picture.at(4.5, 12.5), floor)
    # North (y = 0) is at the top of the image and west (x = 0) at the left.
    r0, c0 = picture.px(0, 0)
    r1, c1 = picture.px(W, H)
    assert r0 < r1 and c0 < c1


def test_resources_robots_and_pile_counts(picture):
    floor = _rgb255(render.FLOOR_COLOURS[layout.FLOOR])
    unit = _rgb255(render.UNIT_COLOUR)
    assert _close(picture.at(5.5, 5.5), unit, tol=20)  # a single unit
    assert _close(picture.at(4.5, 5.5), floor)
    # A pile of 4 has its count written in white in the middle of a bigger dot.
    r, c = picture.px(16.5, 10.5)
    patch = picture.rgb[r - 4:r + 5, c - 4:c + 5]
    assert (patch.min(axis=-1) > 200).any() and _close(picture.at(16.5, 10.25 - 0.05), unit, 30)
    # Each robot's block centre is painted, not floor.
    for x, y in ((2, 2), (15, 3), (3, 15), (15, 15)):
        assert _far(picture.at(x + 1, y + 1), floor)
        assert _far(picture.at(x + 0.25, y + 0.25), floor)  # block corner region


@pytest.mark.parametrize("heading", [0, 1, 2, 3])
@pytest.mark.parametrize("carried", [0, 1])
def test_heading_wedge_points_forward_and_shows_load(params, heading, carried):
    x, y = 8, 14
    pic = Picture(params, _state(pos=[(x, y)], heading=[heading], carried=[carried], piles={}))
    r, c = pic.px(x + 1, y + 1)
    fx, fy = FORWARD[heading]  # on screen, image rows grow to the south like y

    def pixel(fwd, right):  # offsets in cells along the heading and to its right
        dc, dr = fwd * fx - right * fy, fwd * fy + right * fx
        return pic.rgb[int(round(r + dr * pic.cell_px)), int(round(c + dc * pic.cell_px))]

    robot = _rgb255(render.robot_colours(1)[0])
    wedge = _rgb255(render.UNIT_COLOUR) if carried else np.array([255, 255, 255])
    assert _close(pixel(0.55, 0), wedge, tol=25), (pixel(0.55, 0), wedge)
    assert not _close(pixel(-0.3, 0), wedge, tol=25)
    # Beside the wedge and behind it the block shows the robot's own colour.
    for side in (pixel(-0.3, 0.6), pixel(-0.3, -0.6), pixel(0.6, 0.7)):
        assert int(np.abs(side - robot).sum()) < 90, (side, robot)


def test_robots_get_distinct_colours():
    for n in (1, 4, 8, 16):
        cols = render.robot_colours(n)
        assert len({tuple(np.round(to_rgb(c), 3)) for c in cols}) == n


def test_beacon_on_differs_from_off():
    state = _state()
    on = Picture(WorldParams.from_config(WorldConfig()), state)
    off = Picture(WorldParams.from_config(WorldConfig(beacon_on=False)), state)
    gold = _rgb255(render.BEACON_ON)
    bx, by = 10, 10
    assert _close(on.at(bx, by), gold, tol=20)
    assert not _close(off.at(bx, by), gold, tol=60)
    assert (np.abs(on.rgb - off.rgb).sum(axis=-1) > 60).sum() > 20


@pytest.mark.parametrize("partitions", [4, 16])
def test_partition_lines_render(partitions):
    params = WorldParams.from_config(WorldConfig(partitions=partitions))
    pic = Picture(params, _state(pos=[(3, 3)], heading=[0], carried=[0], piles={}))
    blue = _rgb255(render.FLOOR_COLOURS[layout.BLUE])
    cols, rows = layout.partition_lines(W, H, partitions)
    for c in cols:
        assert _close(pic.at(c + 0.5, 17.5), blue)
    for r in rows:
        assert _close(pic.at(17.5, r + 0.5), blue)
    assert not _close(pic.at(cols[0] + 1.5, 17.5), blue)


def test_trajectories_drawn_through_block_centres(params):
    traj = _trajectory()
    last = jax.tree_util.tree_map(lambda a: a[-1], traj)
    floor = _rgb255(render.FLOOR_COLOURS[layout.FLOOR])
    plain = Picture(params, last)
    lined = Picture(params, last, trajectories=traj.pos)
    # Robot 0 walked from NW (2, 2) to (8, 2): its path runs along y = 3 through x = 3 .. 9.
    assert _far(lined.at(4.5, 3), floor)
    assert _far(lined.at(4.5, 3), plain.at(4.5, 3), dist=40)
    # Robot 2 walked north from (3, 14) to (3, 8): a vertical line along x = 4.
    assert _far(lined.at(4, 12.5), plain.at(4, 12.5), dist=40)


def test_render_png_writes_image(params, tmp_path):
    path = render.render_png(params, _state(), tmp_path / "snap.png", title="hello")
    assert path.stat().st_size > 1000
    with Image.open(path) as im:
        assert im.format == "PNG"
        fig, _ = render.new_figure(params, dpi=render.DEFAULT_DPI)
        w, h = fig.canvas.get_width_height()
        assert im.size == (w, h)
        rgb = np.asarray(im.convert("RGB")).reshape(-1, 3).astype(int)
    orange = _rgb255(render.FLOOR_COLOURS[layout.ORANGE])
    assert (np.abs(rgb - orange).sum(axis=1) <= 6).sum() > 1000


def test_render_png_from_jax_arrays_default_title(params, tmp_path):
    state = _state()  # JAX arrays from state_from_arrays, t replaced by a NumPy scalar
    state = dataclasses.replace(state, t=jax.numpy.int32(7))
    assert render.default_title(params, state).startswith("t = 7   fitness = 0.11   (1/9 units")
    path = render.render_png(params, state, tmp_path / "snap.png", dpi=60)
    with Image.open(path) as im:
        im.load()


@pytest.mark.parametrize("every, n_frames", [(1, 7), (2, 4), (4, 3), (10, 2)])
def test_render_gif_frames(params, tmp_path, every, n_frames):
    traj = _trajectory(6)  # 7 states
    path = render.render_gif(params, traj, tmp_path / "ep.gif", fps=5, every=every)
    assert path.stat().st_size > 1000
    fig, _ = render.new_figure(params, dpi=80)
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert im.n_frames == n_frames
        assert im.size == fig.canvas.get_width_height()
        assert im.info["duration"] == 200
        im.seek(n_frames - 1)
        last = np.asarray(im.convert("RGB")).astype(int)
        im.seek(0)
        first = np.asarray(im.convert("RGB")).astype(int)
    assert (np.abs(first - last).sum(axis=-1) > 60).sum() > 100  # the robots moved


def test_gif_frame_matches_a_static_render(params, tmp_path):
    """Blitted GIF frames show the same picture as a full draw of that state."""
    traj = _trajectory(3)
    path = render.render_gif(params, traj, tmp_path / "ep.gif", trail=None)
    state = jax.tree_util.tree_map(lambda a: a[2], traj)
    fig, (ax,) = render.new_figure(params, dpi=80)
    render.draw_state(ax, params, state, trajectories=traj.pos[:3],
                      title="t = 2   fitness = 0.03")
    full = render.figure_rgb(fig).astype(int)
    with Image.open(path) as im:
        im.seek(2)
        frame = np.asarray(im.convert("RGB")).astype(int)
    assert frame.shape == full.shape
    assert np.mean(np.abs(frame - full).sum(axis=-1) > 60) < 0.01


def test_gif_from_jax_trajectory(params, tmp_path):
    traj = jax.tree_util.tree_map(jax.numpy.asarray, _trajectory(2))
    path = render.render_gif(params, traj, tmp_path / "ep.gif", trail=0)
    with Image.open(path) as im:
        assert im.n_frames == 3


def test_snapshot_grid(params, tmp_path):
    traj = _trajectory(6)
    path = render.snapshot_grid(params, traj, [0, 3, -1], tmp_path / "grid.png", dpi=60)
    with Image.open(path) as im:
        w, h = im.size
    assert w > 2.5 * h
    with pytest.raises(ValueError, match="outside"):
        render.snapshot_grid(params, traj, [9], tmp_path / "bad.png")


def test_snapshot_marks_appear_from_their_time_on(params, tmp_path):
    # A hand-off marked at t = 4 in cell (2, 17): absent from the t = 0 panel, drawn (white
    # star) in the t = 6 panel, at the cell's centre.
    traj = _trajectory(6)
    plain = render.snapshot_grid(params, traj, [0, -1], tmp_path / "plain.png", dpi=60)
    marked = render.snapshot_grid(params, traj, [0, -1], tmp_path / "marked.png", dpi=60,
                                  marks=[(4, 2, 17)])
    with Image.open(plain) as a, Image.open(marked) as b:
        diff = np.any(np.asarray(a.convert("RGB")) != np.asarray(b.convert("RGB")), axis=2)
    cols = np.flatnonzero(diff.any(0))
    assert cols.size and cols.min() > diff.shape[1] / 2  # only the right-hand panel changed


def test_bad_shapes_are_rejected(params, tmp_path):
    traj = _trajectory(2)
    fig, (ax,) = render.new_figure(params)
    with pytest.raises(ValueError, match="one state"):
        render.draw_state(ax, params, traj)
    with pytest.raises(ValueError, match="time axis"):
        render.render_gif(params, _state(), tmp_path / "x.gif")


def test_fitness_counts_floor_units_in_dump(params):
    s = _state(piles={(8, 8): 2, (12, 12): 1, (3, 3): 3}, carried=(1, 0, 0, 0))
    assert render.fitness(params, s) == pytest.approx(3 / 7)
    empty = _state(piles={}, carried=(0, 0, 0, 0))
    assert render.fitness(params, empty) == 0.0
