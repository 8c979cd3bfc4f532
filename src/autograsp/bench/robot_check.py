"""``autograsp robot check FILE.yaml``: what the stack makes of a robot file, in lines a
person can act on: the arm's joints and limits, its wrist sensor, its home and ready
poses, how much of the table it reaches with the tool pointing down (IK on a 5 cm grid, 8
cm over the top), whether it reaches over the bin and the table's far edge, and how much
of the head camera's view of the table the arm at home hides. Problems are listed last,
each with what to change; the exit status is 1 when there are any."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from autograsp.spatial import Pose

DOWN = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])
MIN_REACH = 0.98  # share of the table below which the cell is called too small for the arm
# The tool's tilts from straight down tried at each point, in the vertical plane through
# the arm's base, the hand on either side: the pick's grasps tilt up to 35 deg
# (``PickConfig.max_tilt``; a box's and a cylinder's top grasps are pitched 20 and 35 deg).
TILTS = np.radians([0.0, 20.0, -20.0, 35.0, -35.0])
HEIGHTS = (0.02, 0.08, 0.23)  # [m] over the table's top: a low and a tall grasp's tcp, a lift's end
# The mounts ``place`` tries: the arm's base moved along x (towards the table) and up or
# down from the table's height [m].
PLACE_DX = (-0.1, -0.05, 0.0, 0.05)
PLACE_DZ = (-0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4)
MAX_HIDDEN = 0.05  # share of the table the arm at home may hide from the head camera


@dataclass
class Report:
    lines: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    numbers: dict = field(default_factory=dict)


def check(robot_file: str) -> Report:
    from autograsp.kinematics.ik import IKSolver
    from autograsp.planning.collision import CollisionChecker
    from autograsp.world.build import build_world
    from autograsp.world.scene import SceneSpec, load_robot

    spec = load_robot(robot_file)
    world = build_world(SceneSpec(objects=[], robot=spec))
    rep = Report()
    cfg, m = world.robot, world.model
    ext = spec.external_arm
    rep.lines.append(f"arm: {ext.mjcf if ext else 'built-in ' + spec.arm}, {len(cfg.arm_joints)} joints; "
                     f"hand: {spec.hand}; base: {spec.base}")
    for k, j in enumerate(cfg.arm_joints):
        jid = m.joint(j).id
        lo, hi = m.jnt_range[jid]
        tau = float(np.abs(m.actuator_ctrlrange[m.actuator(cfg.arm_actuators[k]).id]).max())
        rep.lines.append(f"  {j.removeprefix('arm/')}: range [{lo:.3f}, {hi:.3f}] rad, torque {tau:g} N m, "
                         f"speed {cfg.max_vel[k]:g} rad/s, acceleration {cfg.max_acc[k]:g} rad/s^2")
    own = ext is None or ext.ft_force is not None
    rep.lines.append(f"wrist F/T: {'the arm' + chr(39) + 's own' if own else 'mounted by autograsp at the flange'} "
                     f"({cfg.ft_force.removeprefix('arm/') if cfg.ft_force else 'none'})")
    ik = IKSolver(world)
    furniture = CollisionChecker(world)
    home = np.array(cfg.home)
    hit = furniture.collision(home)
    rep.lines.append(f"home: tcp at {np.round(ik.fk(home).pos, 3).tolist()}" + (f"; in collision: {hit}" if hit else ""))
    if hit:
        rep.problems.append(f"home is in collision ({hit}): give robot.external_arm.home a configuration clear of "
                            "the table, the head and the bin")
    ready = ik.ready_q()
    found = cfg.ready is not None or not np.allclose(ready, home)
    rep.lines.append(f"ready (the grasps' IK seed): {'given' if cfg.ready is not None else 'found by IK'}, tcp at "
                     f"{np.round(ik.fk(ready).pos, 3).tolist()}" if found else "ready: no IK solution over the table")
    if not found:
        rep.problems.append("no configuration points the tool down 25 cm over the table: give robot.external_arm.ready")
    rng = np.random.default_rng(0)
    reach = table_reach(world, ik, furniture, ready, rng)
    rep.numbers["table_reach_down"] = reach.down_share
    rep.numbers["table_reach"] = reach.share
    rep.lines.append(f"reach: {100 * reach.share:.0f} % of the table with the tool within "
                     f"{np.degrees(np.abs(TILTS).max()):.0f} deg of straight down "
                     f"{', '.join(f'{100 * h:.0f}' for h in HEIGHTS)} cm over it, "
                     f"{100 * reach.down_share:.0f} % straight down ({reach.ok.size} points, 5 cm apart)"
                     + (f"; none at x = {', '.join(f'{x:.2f}' for x in reach.empty_rows)} m" if reach.empty_rows else ""))
    rep.lines.append(f"far edge (x = {reach.xs[-1]:.2f} m): {100 * reach.far_share:.0f} % reached")
    if reach.share < MIN_REACH:
        rep.problems.append(f"the arm reaches {100 * reach.share:.0f} % of the table from above (picks there fail "
                            "'unreachable'): move it (robot.base_pose, robot.mount_height; `autograsp robot check "
                            "FILE --place` searches for a mount) or use a mobile base")
    b = world.scene.bin
    if b is not None:
        over = Pose.from_pos_mat(np.array([*b.center, world.scene.table.top_z + b.size[2] + 0.15]), DOWN)
        r = ik.solve(over, ready, rng, restarts=8)
        rep.lines.append(f"bin: {'reached' if r.success else 'not reached'} 15 cm over its middle")
        if not r.success:
            rep.problems.append("the arm cannot reach over the bin: move the bin (bin.center) or the arm")
    if world.robot.head_camera:
        hidden = _hidden_share(world)
        rep.numbers["hidden_at_home"] = hidden
        rep.lines.append(f"head camera: the arm at home hides {100 * hidden:.1f} % of the table")
        if hidden > MAX_HIDDEN:
            rep.problems.append(f"the arm at home hides {100 * hidden:.0f} % of the table from the head camera: tuck "
                                "robot.external_arm.home out of its view")
    else:
        rep.problems.append("no head camera (robot.head: false): the autonomous pick needs one")
    return rep


@dataclass
class TableReach:
    xs: np.ndarray
    ys: np.ndarray
    ok: np.ndarray  # (nx, ny): reached with some tilt of ``TILTS``
    down: np.ndarray  # (nx, ny): reached straight down

    @property
    def share(self) -> float:
        return float(self.ok.mean())

    @property
    def down_share(self) -> float:
        return float(self.down.mean())

    @property
    def far_share(self) -> float:
        return float(self.ok[-1].mean())

    @property
    def empty_rows(self) -> list[float]:
        return [float(x) for x, row in zip(self.xs, self.ok) if not row.any()]


def table_reach(world, ik, furniture, ready: np.ndarray, rng: np.random.Generator, step: float = 0.05,
                heights: tuple[float, ...] = HEIGHTS) -> TableReach:
    """IK at points ``step`` apart over the table, at each of ``heights`` over its top
    (where a grasp is and where its lift ends), with the tool straight down and then tilted
    by each of ``TILTS`` in the vertical plane through the arm's base; a point counts when
    it is reached at every height, and a solution when the arm is clear of the cell there
    (``furniture``, a ``CollisionChecker``: an arm mounted low must not reach through the
    table)."""
    t = world.scene.table
    base = ik.chain.base_p
    xs = np.arange(t.center[0] - t.size[0] / 2 + 0.03, t.center[0] + t.size[0] / 2 - 0.03 + 1e-9, step)
    ys = np.arange(t.center[1] - t.size[1] / 2 + 0.03, t.center[1] + t.size[1] / 2 - 0.03 + 1e-9, step)
    ok = np.ones((len(xs), len(ys)), dtype=bool)
    down = np.ones_like(ok)
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            az = np.arctan2(y - base[1], x - base[0])
            axis = np.array([-np.sin(az), np.cos(az), 0.0])  # across the line from the base
            for h in heights:
                p = np.array([x, y, t.top_z + h])
                reached = False
                for tilt in TILTS:
                    r = ik.solve(Pose.from_pos_mat(p, _rotation(axis, tilt) @ DOWN), ready, rng, restarts=4)
                    if r.success and not _arm_hits(furniture, r.q):
                        reached = True
                        down[i, j] &= tilt == 0.0
                        break
                if not reached:
                    ok[i, j] = down[i, j] = False
                    break
    return TableReach(xs, ys, ok, down)


def _arm_hits(furniture, q: np.ndarray) -> bool:
    """Whether a link of the arm (not the hand: its opening, here, is not a grasp's) is in
    collision at ``q``."""
    if furniture.collision(q) is None:
        return False
    m, d = furniture.model, furniture.data
    for i in range(d.ncon):
        c = d.contact[i]
        if c.dist < furniture.margin:
            names = (m.body(int(m.geom_bodyid[c.geom1])).name, m.body(int(m.geom_bodyid[c.geom2])).name)
            if any(n.startswith("arm/") for n in names):
                return True
    return False


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


@dataclass
class Mount:
    base_pose: tuple[float, float, float]
    mount_height: float
    reach: float
    down: float
    far: float
    bin: bool
    hidden: float  # share of the table the arm at home hides from the head camera


def place(robot_file: str) -> list[Mount]:
    """Mounts of the arm (its base moved by ``PLACE_DX`` along x and by ``PLACE_DZ`` up or
    down from where the file puts it), best first: most of the table reached within the
    pick's tilts, then straight down, then at the far edge; the bin reached and the head
    camera's view of the table clear of the arm at home first; the home pose clear of the
    cell (mounts where it is not are left out)."""
    from dataclasses import replace

    from autograsp.kinematics.ik import IKSolver
    from autograsp.planning.collision import CollisionChecker
    from autograsp.world.build import build_world
    from autograsp.world.scene import SceneSpec, load_robot

    spec = load_robot(robot_file)
    z0 = spec.mount_height if spec.mount_height is not None else SceneSpec(objects=[]).table.height
    bx, by, byaw = spec.base_pose
    out = []
    for dx in PLACE_DX:
        for dz in PLACE_DZ:
            z = round(z0 + dz, 3)
            s = replace(spec, base_pose=(round(bx + dx, 3), by, byaw), mount_height=z)
            world = build_world(SceneSpec(objects=[], robot=s))
            ik, furniture = IKSolver(world), CollisionChecker(world)
            if furniture.collision(np.array(world.robot.home)):
                continue
            ready = ik.ready_q()
            rng = np.random.default_rng(0)
            r = table_reach(world, ik, furniture, ready, rng)
            b = world.scene.bin
            reached_bin = b is None or ik.solve(Pose.from_pos_mat(
                np.array([*b.center, world.scene.table.top_z + b.size[2] + 0.15]), DOWN), ready, rng, restarts=8).success
            hidden = _hidden_share(world) if world.robot.head_camera else 0.0
            out.append(Mount(s.base_pose, z, r.share, r.down_share, r.far_share, reached_bin,
                             hidden))
    return sorted(out, key=lambda m: (-m.bin, m.hidden > MAX_HIDDEN, -round(m.reach, 2), -round(m.down, 2), -m.far,
                                      abs(m.base_pose[0] - bx) + abs(m.mount_height - z0)))


def _hidden_share(world) -> float:
    """Share of the head camera's table pixels covered by the robot's arm or hand."""
    from autograsp.sim.simulator import Simulator

    sim = Simulator(world)
    try:
        r = mujoco.Renderer(world.model, 240, 320)
        r.enable_segmentation_rendering()
        r.update_scene(sim.data, world.robot.head_camera)
        seg = r.render()
        r.close()
    finally:
        sim.close()
    geom = seg[..., 0]
    is_geom = seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
    body = np.where(is_geom, world.model.geom_bodyid[np.clip(geom, 0, world.model.ngeom - 1)], -1)
    names = [world.model.body(i).name for i in range(world.model.nbody)]
    robot = np.array([n.startswith(("arm/", "hand/")) for n in names])
    table = np.array([n == "table" for n in names])
    on_robot = is_geom & robot[np.clip(body, 0, None)] & (body >= 0)
    on_table = is_geom & table[np.clip(body, 0, None)] & (body >= 0)
    # The robot's pixels that would be table behind it: those inside the table's image rows
    # and columns span (a box round the table pixels).
    if not on_table.any():
        return 1.0
    rows, cols = np.nonzero(on_table)
    box = np.zeros_like(on_table)
    box[rows.min():rows.max() + 1, cols.min():cols.max() + 1] = True
    covered = on_robot & box
    return float(covered.sum() / max(1, (on_table | covered).sum()))


def main(robot_file: str, search: bool = False) -> int:
    if search:
        mounts = place(robot_file)
        if not mounts:
            print("no mount tried keeps the arm's home pose clear of the cell: change robot.external_arm.home")
            return 1
        print(f"{'base_pose':>22} {'mount_height':>12} {'reach':>6} {'down':>6} {'far edge':>8} {'bin':>4} "
              f"{'hidden':>6}")
        for m in mounts[:5]:
            print(f"{str(list(m.base_pose)):>22} {m.mount_height:>12.2f} {100 * m.reach:>5.0f}% {100 * m.down:>5.0f}% "
                  f"{100 * m.far:>7.0f}% {'yes' if m.bin else 'no':>4} {100 * m.hidden:>5.0f}%")
        best = mounts[0]
        print(f"best: set robot.base_pose: {list(best.base_pose)} and robot.mount_height: {best.mount_height:g} "
              f"(the table {100 * best.reach:.0f} % in reach)")
        return 0
    rep = check(robot_file)
    for line in rep.lines:
        print(line)
    if rep.problems:
        print(f"{len(rep.problems)} problem(s):")
        for p in rep.problems:
            print(f"  - {p}")
        return 1
    print("ok: the autonomous pick can run with this robot")
    return 0
