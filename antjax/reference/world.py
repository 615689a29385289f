"""Reference world: a plain-NumPy, loop-by-loop implementation of SPEC §1 and §6.

This module is the *reference* against which the JAX simulator is checked cell by cell. It is
written for clarity, not speed: one robot and one behaviour at a time, with every rule of the
SPEC spelled out once in a small function that names it. It shares no code with the JAX
simulator: it imports only the configuration (``antjax.config``) of antjax, and paints its own
floor (:func:`paint_floor`), so comparing layouts compares two painters.

Conventions (SPEC §1.3, §6.1):

* grids are indexed ``[y, x]``; a cell is ``(x, y)``, x to the east, y to the south;
* a robot's pose is the north-west cell ``(x, y)`` of its 2 × 2 block and a heading
  ``h`` in {0: N, 1: E, 2: S, 3: W}; its centre is the grid vertex ``(x + 1, y + 1)``;
* a robot-local cell is named by ``(a, b)`` = (offset to the right, offset forward) of its centre
  from the robot's centre, each a half-integer. Here they are passed *doubled* (``2a``, ``2b``,
  odd integers) so that all geometry is exact integer arithmetic.

A world is a dict of constants (:func:`world_from_config`); a state is a dict with the field
names of ``antjax.world.state.WorldState`` (:func:`make_state`, :func:`reset`). :func:`step`
never mutates its input: it works on a copy, which the behaviour functions below update in
place.
"""

from __future__ import annotations

import math

import numpy as np

from antjax.config import N_INPUTS, WorldConfig

FLOOR, BLUE, RED, ORANGE = 0, 1, 2, 3  # floor colour codes, SPEC §1.1
NO_DROPPER = -1
NO_LOAD = -1  # load_from of a robot that carries nothing (or a load of unknown origin)
RELAY_MIN = 2  # a relay offer lies ≥ 2 cells nearer the dump than its origin
N_MEMORY = 4
LD_LEVELS = 10
ANGLE_TOLERANCE = 1e-4  # degrees, in favour of "inside" for |φ| ≤ limit comparisons
LIGHT_POSITIONS = ("L", "C", "R")

# Behaviour indices (0-based), SPEC §1.5.
DUMP, MOVE_FORWARD, TURN_RIGHT, TURN_LEFT = 0, 1, 2, 3
FIRST_MEMORY_BEHAVIOUR, LAST_MEMORY_BEHAVIOUR = 4, 11
SLIDE_LEFT, SLIDE_RIGHT = 12, 13
DIAGONAL_LEFT, DIAGONAL_RIGHT = 14, 15
PIVOT_LEFT_FRONT, PIVOT_RIGHT_FRONT, PIVOT_LEFT_REAR, PIVOT_RIGHT_REAR = 16, 17, 18, 19

# Motions that may pick up afterwards: behaviour -> (lateral step along r, forward step along f,
# quarter turns clockwise afterwards). SPEC §6.5: pivot-left-front = translate +f then turn
# left, pivot-right-front = +f then right, pivot-left-rear = −r then left, pivot-right-rear =
# +r then right.
MOTIONS = {
    MOVE_FORWARD: (0, 1, 0),
    SLIDE_LEFT: (-1, 0, 0),
    SLIDE_RIGHT: (1, 0, 0),
    DIAGONAL_LEFT: (-1, 1, 0),
    DIAGONAL_RIGHT: (1, 1, 0),
    PIVOT_LEFT_FRONT: (0, 1, -1),
    PIVOT_RIGHT_FRONT: (0, 1, 1),
    PIVOT_LEFT_REAR: (-1, 0, -1),
    PIVOT_RIGHT_REAR: (1, 0, 1),
}

COUNTERS = ("handoffs", "delivered", "removed", "attempted", "blocked", "relayed")


# --------------------------------------------------------------------------------------------
# World and state construction
# --------------------------------------------------------------------------------------------

def in_dumping_area(x: int, y: int, origin: tuple[int, int], size: int) -> bool:
    """Whether cell (x, y) is one of the ``size × size`` dumping-area cells, rings included."""
    ox, oy = origin
    return ox <= x < ox + size and oy <= y < oy + size


def distance_to_dumping_area(x: int, y: int, origin: tuple[int, int], size: int) -> int:
    """How many cells (x, y) lies outside the dumping area, counting diagonal steps as one:
    0 inside, 1 on the ring of cells around it, 2 on the ring around that, ..."""
    ox, oy = origin
    beyond_x = max(ox - x, 0, x - (ox + size - 1))
    beyond_y = max(oy - y, 0, y - (oy + size - 1))
    return max(beyond_x, beyond_y)


def on_perimeter(x: int, y: int, width: int, height: int) -> bool:
    """Whether cell (x, y) lies on the outermost ring of the grid."""
    return x in (0, width - 1) or y in (0, height - 1)


def line_positions(length: int, partitions: int) -> list[int]:
    """Indices ``floor(k·length/n)``, k = 1..n−1, of the template lines along one axis, with
    n × n = ``partitions`` (SPEC §1.1, §6.1)."""
    n = math.isqrt(partitions)
    if n * n != partitions:
        raise ValueError(f"partitions = {partitions} is not a square number")
    return [k * length // n for k in range(1, n)]


def cell_colour(x: int, y: int, width: int, height: int, origin: tuple[int, int], size: int,
                partitions: int) -> int:
    """Floor colour of one cell. SPEC §6.1 paints lines, then the perimeter, then the dumping
    area, each over the previous, so the last layer that covers the cell decides."""
    if in_dumping_area(x, y, origin, size):
        ox, oy = origin
        ring = min(x - ox, y - oy, ox + size - 1 - x, oy + size - 1 - y)  # distance to edge
        return BLUE if ring == 0 else RED if ring == 1 else FLOOR
    if on_perimeter(x, y, width, height):
        return ORANGE
    if x in line_positions(width, partitions) or y in line_positions(height, partitions):
        return BLUE
    return FLOOR


def paint_floor(width: int, height: int, origin: tuple[int, int], size: int,
                partitions: int) -> np.ndarray:
    """int8[height, width] floor colours of SPEC §1.1 / §6.1, one cell at a time."""
    return np.array([[cell_colour(x, y, width, height, origin, size, partitions)
                      for x in range(width)] for y in range(height)], np.int8)


def dumping_area(width: int, height: int, origin: tuple[int, int], size: int) -> np.ndarray:
    """bool[height, width]: the dumping-area cells (painting, fitness, hand-offs, delivered
    and antagonism all use this one set, SPEC §6.1)."""
    return np.array([[in_dumping_area(x, y, origin, size) for x in range(width)]
                     for y in range(height)], bool)


def world_from_config(cfg: WorldConfig) -> dict:
    """The constants of a world (floor layout, beacon, sensor and scoop parameters, whether
    hand-offs are allowed)."""
    return {
        "width": cfg.width,
        "height": cfg.height,
        "colour": paint_floor(cfg.width, cfg.height, cfg.dump_origin, cfg.dump_size,
                              cfg.partitions),
        "in_dump": dumping_area(cfg.width, cfg.height, cfg.dump_origin, cfg.dump_size),
        "dump_distance": np.array([[distance_to_dumping_area(x, y, cfg.dump_origin,
                                                             cfg.dump_size)
                                    for x in range(cfg.width)] for y in range(cfg.height)]),
        "handoffs_on": bool(cfg.handoffs),
        "relays_on": bool(cfg.relays),
        "relay_ring": int(cfg.relay_ring),
        "beacon": (int(cfg.beacon_vertex[0]), int(cfg.beacon_vertex[1])),
        "beacon_on": bool(cfg.beacon_on),
        "beacon_reach2": int(cfg.beacon_reach2),
        "fov": float(cfg.fov),
        "center_halfwidth": float(cfg.center_halfwidth),
        "sonar_range": int(cfg.sonar_range),
        "capacity": int(cfg.capacity),
        "n_behaviours": int(cfg.n_behaviours),
    }


def make_state(resources, pos, heading, carried=None, memory=None, last_dropper=None,
               offered=None, load_from=None, relay_load=None) -> dict:
    """A state built from explicit arrays; counters start at 0, ``t`` at 0.

    ``resources`` int[H, W], ``pos`` int[N, 2] as (x, y), ``heading`` int[N]; ``carried``
    defaults to zeros, ``memory`` to all-False bool[N, 4], ``last_dropper`` to -1 everywhere.
    Relay tracking (docs/decisions.md): ``offered`` bool[H, W] (the cell's last drop was a
    relay offer) defaults to False, ``load_from`` int[N] (the least dump distance of the cells
    a robot's load came from) to ``NO_LOAD`` (unknown: no offers), ``relay_load`` int[N] (units
    of the load taken from offers) to zeros. ``total_units`` (the fitness denominator) is
    floor plus carried units.
    """
    resources = np.array(resources, dtype=np.int64)
    pos = np.array(pos, dtype=np.int64).reshape(-1, 2)
    n = pos.shape[0]
    carried = np.zeros(n, np.int64) if carried is None else np.array(carried, np.int64)
    memory = np.zeros((n, N_MEMORY), bool) if memory is None else np.array(memory, bool)
    if last_dropper is None:
        last_dropper = np.full(resources.shape, NO_DROPPER, np.int64)
    offered = np.zeros(resources.shape, bool) if offered is None else np.array(offered, bool)
    load_from = np.full(n, NO_LOAD, np.int64) if load_from is None else np.array(load_from,
                                                                                np.int64)
    relay_load = np.zeros(n, np.int64) if relay_load is None else np.array(relay_load, np.int64)
    state = {
        "resources": resources,
        "last_dropper": np.array(last_dropper, np.int64),
        "offered": offered,
        "pos": pos,
        "heading": np.array(heading, np.int64).reshape(n),
        "carried": carried.reshape(n),
        "load_from": load_from.reshape(n),
        "relay_load": relay_load.reshape(n),
        "memory": memory.reshape(n, N_MEMORY),
        "t": 0,
        "total_units": int(resources.sum() + carried.sum()),
    }
    state.update({name: 0 for name in COUNTERS})
    return state


def copy_state(state: dict) -> dict:
    """A deep copy of a state (arrays copied, scalars as Python ints)."""
    return {k: (v.copy() if isinstance(v, np.ndarray) else int(v)) for k, v in state.items()}


def robot_cells_allowed_at_reset(world: dict, x: int, y: int) -> bool:
    """Whether a block with north-west cell (x, y) lies inside the perimeter ring and outside
    the dumping area (SPEC §6.1 reset rule, ignoring other robots)."""
    w, h = world["width"], world["height"]
    if not (1 <= x and x + 1 <= w - 2 and 1 <= y and y + 1 <= h - 2):
        return False
    return not any(world["in_dump"][cy, cx] for cx, cy in block_cells((x, y)))


def reset(world: dict, n_robots: int, n_resources: int, rng: np.random.Generator) -> dict:
    """A random initial state (SPEC §1.2, §1.3, §6.1).

    Robots are placed one after another, each uniformly among the north-west cells whose block
    lies inside the perimeter ring, outside the dumping area and off the robots placed so far;
    headings are uniform. Then ``n_resources`` distinct cells, uniform among those not on the
    perimeter ring, not in the dumping area and not under a robot, get one unit each.
    """
    w, h = world["width"], world["height"]
    positions: list[tuple[int, int]] = []
    for _ in range(n_robots):
        candidates = [(x, y) for y in range(h) for x in range(w)
                      if robot_cells_allowed_at_reset(world, x, y)
                      and not any(blocks_overlap((x, y), p) for p in positions)]
        positions.append(candidates[rng.integers(len(candidates))])
    headings = rng.integers(0, 4, size=n_robots)
    occupied = {c for p in positions for c in block_cells(p)}
    free_cells = [(x, y) for y in range(1, h - 1) for x in range(1, w - 1)
                  if not world["in_dump"][y, x] and (x, y) not in occupied]
    resources = np.zeros((h, w), np.int64)
    for index in rng.choice(len(free_cells), size=n_resources, replace=False):
        x, y = free_cells[index]
        resources[y, x] = 1
    return make_state(resources, np.array(positions, np.int64).reshape(n_robots, 2), headings)


# --------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------

def forward_vector(heading: int) -> tuple[int, int]:
    """f for a heading: N (0, −1), E (1, 0), S (0, 1), W (−1, 0)."""
    return [(0, -1), (1, 0), (0, 1), (-1, 0)][heading]


def right_vector(heading: int) -> tuple[int, int]:
    """r = f turned 90° clockwise (with y to the south): N → E, E → S, S → W, W → N."""
    return forward_vector((heading + 1) % 4)


def local_cell(pos, heading: int, a2: int, b2: int) -> tuple[int, int]:
    """The grid cell whose centre is at local (a, b) = (a2/2, b2/2) from the robot's centre.

    The centre is the vertex (x + 1, y + 1); the cell centre is centre + a·r + b·f, and a cell
    with centre (cx, cy) is (cx − ½, cy − ½). In doubled units this is exact integer arithmetic.
    """
    x, y = int(pos[0]), int(pos[1])
    fx, fy = forward_vector(heading)
    rx, ry = right_vector(heading)
    return (x + (1 + a2 * rx + b2 * fx) // 2, y + (1 + a2 * ry + b2 * fy) // 2)


def front_left_cell(pos, heading: int) -> tuple[int, int]:
    """The block's front-left cell, local (−½, +½)."""
    return local_cell(pos, heading, -1, 1)


def front_right_cell(pos, heading: int) -> tuple[int, int]:
    """The block's front-right cell, local (+½, +½)."""
    return local_cell(pos, heading, 1, 1)


def block_cells(pos) -> list[tuple[int, int]]:
    """The four cells of a block whose north-west cell is ``pos`` (independent of heading)."""
    x, y = int(pos[0]), int(pos[1])
    return [(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)]


def blocks_overlap(p, q) -> bool:
    """Whether two 2 × 2 blocks with north-west cells p and q share a cell."""
    return abs(int(p[0]) - int(q[0])) < 2 and abs(int(p[1]) - int(q[1])) < 2


def inside_grid(world: dict, cell) -> bool:
    """Whether a cell lies in the grid (everything outside is wall)."""
    return 0 <= cell[0] < world["width"] and 0 <= cell[1] < world["height"]


def cell_in_other_robot(state: dict, robot: int, cell) -> bool:
    """Whether ``cell`` belongs to the block of a robot other than ``robot``, as it is now."""
    return any(tuple(cell) in block_cells(state["pos"][j])
               for j in range(len(state["pos"])) if j != robot)


def is_obstacle(world: dict, state: dict, robot: int, cell) -> bool:
    """Wall (outside the grid) or another robot's block. Units and perimeter are not."""
    return not inside_grid(world, cell) or cell_in_other_robot(state, robot, cell)


def destination_free(world: dict, state: dict, robot: int, pos) -> bool:
    """Whether ``robot`` may occupy the block at ``pos``: inside the grid and off every other
    robot's block as the blocks are now (SPEC §6.5)."""
    return all(not is_obstacle(world, state, robot, c) for c in block_cells(pos))


# --------------------------------------------------------------------------------------------
# Sensors (SPEC §1.4, §6.2, §6.3)
# --------------------------------------------------------------------------------------------

def view_cells(pos, heading: int) -> list[tuple[int, int]]:
    """The 4 cells of the row ahead, local b = 3/2, a = −3/2, −½, +½, +3/2 (left to right)."""
    return [local_cell(pos, heading, a2, 3) for a2 in (-3, -1, 1, 3)]


def sonar_cells(pos, heading: int, sonar_range: int, a2: int) -> list[tuple[int, int]]:
    """Cells of column a = a2/2 at b = ½ + k, k = 1..sonar_range."""
    return [local_cell(pos, heading, a2, 1 + 2 * k) for k in range(1, sonar_range + 1)]


def read_view(world: dict, state: dict, robot: int) -> tuple[list[int], list[int]]:
    """V1..V4 (units > 0) and C1..C4 (floor colour); outside the grid V = 0, C = ORANGE."""
    v, c = [], []
    for cell in view_cells(state["pos"][robot], int(state["heading"][robot])):
        if inside_grid(world, cell):
            v.append(int(state["resources"][cell[1], cell[0]] > 0))
            c.append(int(world["colour"][cell[1], cell[0]]))
        else:
            v.append(0)
            c.append(ORANGE)
    return v, c


def read_sonar(world: dict, state: dict, robot: int) -> list[int]:
    """S1 (column a = −½) and S2 (a = +½): an obstacle within ``sonar_range`` cells ahead."""
    pos, heading = state["pos"][robot], int(state["heading"][robot])
    return [int(any(is_obstacle(world, state, robot, cell)
                    for cell in sonar_cells(pos, heading, world["sonar_range"], a2)))
            for a2 in (-1, 1)]


def light_distance_level(world: dict, d2: int) -> int:
    """LD for squared distance d2: the smallest k in 1..10 with 100·d² ≤ k²·(W² + H²), else 10."""
    diag2 = world["width"] ** 2 + world["height"] ** 2
    for k in range(1, LD_LEVELS + 1):
        if 100 * d2 <= k * k * diag2:
            return k
    return LD_LEVELS


def read_light(world: dict, state: dict, robot: int) -> tuple[str, int]:
    """LP ('L', 'C', 'R') and LD (0..10) of the beacon (SPEC §6.3)."""
    x, y = int(state["pos"][robot][0]), int(state["pos"][robot][1])
    heading = int(state["heading"][robot])
    vx, vy = world["beacon"][0] - (x + 1), world["beacon"][1] - (y + 1)
    fx, fy = forward_vector(heading)
    rx, ry = right_vector(heading)
    phi = math.degrees(math.atan2(vx * rx + vy * ry, vx * fx + vy * fy))
    reach2 = world["beacon_reach2"]
    in_reach = reach2 < 0 or vx * vx + vy * vy <= reach2
    visible = world["beacon_on"] and abs(phi) <= world["fov"] / 2 + ANGLE_TOLERANCE and in_reach
    if not visible:
        return "C", 0
    if abs(phi) <= world["center_halfwidth"] + ANGLE_TOLERANCE:
        position = "C"
    else:
        position = "R" if phi > 0 else "L"
    return position, light_distance_level(world, vx * vx + vy * vy)


def read_sensors(world: dict, state: dict, robot: int) -> dict:
    """The raw readings of one robot: V, C, S, LP, LD, M."""
    v, c = read_view(world, state, robot)
    lp, ld = read_light(world, state, robot)
    return {"V": v, "C": c, "S": read_sonar(world, state, robot), "LP": lp, "LD": ld,
            "M": [int(b) for b in state["memory"][robot]]}


def sensors(world: dict, state: dict) -> list[dict]:
    """Raw readings of every robot, all from the same state (synchronous perception)."""
    return [read_sensors(world, state, i) for i in range(len(state["pos"]))]


def encode(reading: dict) -> np.ndarray:
    """The 41 input bits of SPEC §6.4 for one robot's readings.

    V 0–3, C 4–19 (one-hot per cell in the order FLOOR, BLUE, RED, ORANGE), S 20–21,
    LP 22–24 (Left, Center, Right), LD 25–35 (bit j for LD = j), M 36–39, bias 40.
    """
    bits = np.zeros(N_INPUTS, np.uint8)
    bits[0:4] = reading["V"]
    for j, colour in enumerate(reading["C"]):
        bits[4 + 4 * j + colour] = 1
    bits[20:22] = reading["S"]
    bits[22 + LIGHT_POSITIONS.index(reading["LP"])] = 1
    bits[25 + reading["LD"]] = 1
    bits[36:40] = reading["M"]
    bits[40] = 1
    return bits


def observe(world: dict, state: dict) -> np.ndarray:
    """uint8[N, 41]: every robot's input bits at the start of the step."""
    return np.stack([encode(r) for r in sensors(world, state)]).astype(np.uint8)


# --------------------------------------------------------------------------------------------
# Behaviours (SPEC §1.5, §6.5); each updates the step's working copy of the state in place
# --------------------------------------------------------------------------------------------

def turn(state: dict, robot: int, quarter_turns: int) -> None:
    """Rotate in place by quarter turns clockwise (negative: counter-clockwise)."""
    state["heading"][robot] = (int(state["heading"][robot]) + quarter_turns) % 4


def translate(world: dict, state: dict, robot: int, lateral: int, forward: int) -> bool:
    """Attempt to move the block by lateral·r + forward·f; count the attempt and, if the
    destination is not free, the block. Returns whether the robot moved."""
    heading = int(state["heading"][robot])
    fx, fy = forward_vector(heading)
    rx, ry = right_vector(heading)
    x, y = int(state["pos"][robot][0]), int(state["pos"][robot][1])
    destination = (x + lateral * rx + forward * fx, y + lateral * ry + forward * fy)
    state["attempted"] += 1
    if not destination_free(world, state, robot, destination):
        state["blocked"] += 1
        return False
    state["pos"][robot] = destination
    return True


def dropped_by_another(world: dict, state: dict, robot: int, x: int, y: int) -> bool:
    """Whether cell (x, y) lies outside the dumping area and another robot dropped on it last:
    a pickup from it is a hand-off (SPEC §1.7)."""
    return not world["in_dump"][y, x] and int(state["last_dropper"][y, x]) not in (NO_DROPPER,
                                                                                   robot)


def pick_up_from(world: dict, state: dict, robot: int, cell) -> None:
    """Take units from one cell until the scoop is full; count removals and hand-offs, and
    track where the load came from and how much of it came through relay offers. With
    hand-offs off (the ablation of issue 13) another robot's drop outside the dump is left;
    with relays off (issue 26's) only another robot's relay offer is."""
    x, y = cell
    handed = dropped_by_another(world, state, robot, x, y)
    if handed and not (world["handoffs_on"]
                       and (world["relays_on"] or not state["offered"][y, x])):
        return
    free = max(0, world["capacity"] - int(state["carried"][robot]))
    taken = min(free, int(state["resources"][y, x]))
    if taken == 0:
        return
    distance = int(world["dump_distance"][y, x])
    if state["carried"][robot] == 0:
        state["load_from"][robot] = distance
    else:
        state["load_from"][robot] = min(int(state["load_from"][robot]), distance)
    state["resources"][y, x] -= taken
    state["carried"][robot] += taken
    if world["in_dump"][y, x]:
        state["removed"] += taken
    elif handed:
        state["handoffs"] += taken
        if state["offered"][y, x]:
            state["relay_load"][robot] += taken


def pick_up(world: dict, state: dict, robot: int) -> None:
    """Pickup after a successful motion: front-left cell first, then front-right."""
    pos, heading = state["pos"][robot], int(state["heading"][robot])
    pick_up_from(world, state, robot, front_left_cell(pos, heading))
    pick_up_from(world, state, robot, front_right_cell(pos, heading))


def motion(world: dict, state: dict, robot: int, behaviour: int) -> None:
    """Move forward, slide, diagonal or pivot; a blocked motion neither moves nor turns;
    a successful one is followed by pickup."""
    lateral, forward, quarter_turns = MOTIONS[behaviour]
    if translate(world, state, robot, lateral, forward):
        turn(state, robot, quarter_turns)
        pick_up(world, state, robot)


def is_relay_offer(world: dict, state: dict, robot: int, x: int, y: int) -> bool:
    """Whether ``robot`` dropping its load on (x, y) offers it for a relay: the cell lies at
    least ``relay_ring`` cells (2 unless configured) outside the dumping area and at least 2
    cells nearer to it than the nearest cell the load was picked up from."""
    distance = int(world["dump_distance"][y, x])
    return (not world["in_dump"][y, x] and distance >= world["relay_ring"]
            and int(state["load_from"][robot]) - distance >= RELAY_MIN)


def dump(world: dict, state: dict, robot: int) -> None:
    """Drop every carried unit on the front row (unit u to front-left if u is even, else
    front-right), then move back (no pickup, may be blocked), then turn left regardless.

    Each drop marks its cell offered or not (``is_relay_offer``). Of the relayed units in the
    load, those beyond the units that landed outside the dumping area count as relayed
    deliveries (conservative: the relayed ones are taken to be the ones left outside)."""
    pos, heading = state["pos"][robot], int(state["heading"][robot])
    targets = (front_left_cell(pos, heading), front_right_cell(pos, heading))
    load = int(state["carried"][robot])
    outside = 0
    for unit in range(load):
        x, y = targets[unit % 2]
        state["resources"][y, x] += 1
        state["last_dropper"][y, x] = robot
        state["offered"][y, x] = is_relay_offer(world, state, robot, x, y)
        if world["in_dump"][y, x]:
            state["delivered"] += 1
        else:
            outside += 1
    if load > 0:
        state["relayed"] += max(0, int(state["relay_load"][robot]) - outside)
        state["load_from"][robot] = NO_LOAD
        state["relay_load"][robot] = 0
    state["carried"][robot] = 0
    translate(world, state, robot, 0, -1)
    turn(state, robot, -1)


def set_memory(state: dict, robot: int, behaviour: int) -> None:
    """Behaviours 4..11: set bit i (even offset) or clear bit i (odd offset), i = offset // 2."""
    offset = behaviour - FIRST_MEMORY_BEHAVIOUR
    state["memory"][robot, offset // 2] = offset % 2 == 0


def run_behaviour(world: dict, state: dict, robot: int, behaviour: int) -> None:
    """Execute one behaviour of one robot."""
    if behaviour == DUMP:
        dump(world, state, robot)
    elif behaviour == TURN_RIGHT:
        turn(state, robot, 1)
    elif behaviour == TURN_LEFT:
        turn(state, robot, -1)
    elif FIRST_MEMORY_BEHAVIOUR <= behaviour <= LAST_MEMORY_BEHAVIOUR:
        set_memory(state, robot, behaviour)
    elif behaviour in MOTIONS:
        motion(world, state, robot, behaviour)
    else:
        raise ValueError(f"unknown behaviour {behaviour}")


# --------------------------------------------------------------------------------------------
# Timestep, metrics, rollout
# --------------------------------------------------------------------------------------------

def step(world: dict, state: dict, bits, robot_order, behaviour_order) -> dict:
    """One timestep (SPEC §1.6, §6.5) with explicit behaviour bits and orders.

    ``bits`` bool[N, K]; ``robot_order[j]`` is the j-th robot to act; ``behaviour_order`` is
    the execution order, a permutation of 0..K−1. Each robot runs all its triggered behaviours
    in that order before the next robot acts. Returns a new state with ``t`` incremented.
    """
    bits = np.asarray(bits, bool)
    n, k = len(state["pos"]), world["n_behaviours"]
    if bits.shape != (n, k):
        raise ValueError(f"bits must have shape {(n, k)}, got {bits.shape}")
    if sorted(int(b) for b in behaviour_order) != list(range(k)):
        raise ValueError(f"behaviour_order must be a permutation of 0..{k - 1}")
    if sorted(int(r) for r in robot_order) != list(range(n)):
        raise ValueError(f"robot_order must be a permutation of 0..{n - 1}")
    new = copy_state(state)
    for robot in robot_order:
        for behaviour in behaviour_order:
            if bits[int(robot), int(behaviour)]:
                run_behaviour(world, new, int(robot), int(behaviour))
    new["t"] += 1
    return new


def metrics(state: dict, world: dict) -> dict:
    """Episode metrics of SPEC §1.7 / §6.6 for a state.

    ``world`` is needed for the dumping area: fitness = floor units on dumping-area cells /
    ``total_units`` (0 when the world holds no units); brigade ratio = hand-offs /
    max(1, delivered); blocked ratio = blocked / max(1, attempted); relay share = relayed
    deliveries / max(1, delivered).
    """
    in_dump_units = int(state["resources"][world["in_dump"]].sum())
    return {
        "fitness": in_dump_units / max(1, state["total_units"]),
        "handoffs": state["handoffs"],
        "delivered": state["delivered"],
        "removed": state["removed"],
        "brigade_ratio": state["handoffs"] / max(1, state["delivered"]),
        "blocked_ratio": state["blocked"] / max(1, state["attempted"]),
        "attempted": state["attempted"],
        "blocked": state["blocked"],
        "relayed": state["relayed"],
        "relay_share": state["relayed"] / max(1, state["delivered"]),
    }


def rollout(world: dict, state: dict, policy, rng: np.random.Generator,
            timesteps: int) -> tuple[dict, list[dict]]:
    """Run ``timesteps`` steps: each step ``bits = policy(observe(...), rng)``, then the robot
    order ``rng.permutation(N)``; behaviours in order 0..K−1. Returns the final state and the
    list of states, the initial one first (``timesteps + 1`` entries)."""
    states = [state]
    behaviour_order = list(range(world["n_behaviours"]))
    for _ in range(timesteps):
        bits = policy(observe(world, state), rng)
        robot_order = rng.permutation(len(state["pos"]))
        state = step(world, state, bits, robot_order, behaviour_order)
        states.append(state)
    return state, states
