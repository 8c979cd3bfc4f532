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
MIN_REACH = 0.9  # share of the table below which the cell is called too small for the arm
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
    t = world.scene.table
    top = t.top_z + 0.08
    xs = np.arange(t.center[0] - t.size[0] / 2 + 0.03, t.center[0] + t.size[0] / 2 - 0.03 + 1e-9, 0.05)
    ys = np.arange(t.center[1] - t.size[1] / 2 + 0.03, t.center[1] + t.size[1] / 2 - 0.03 + 1e-9, 0.05)
    ok = np.array([[ik.solve(Pose.from_pos_mat(np.array([x, y, top]), DOWN), ready, rng, restarts=4).success
                    for y in ys] for x in xs])
    share = float(ok.mean())
    rep.numbers["table_reach"] = share
    near = [float(x) for x, row in zip(xs, ok) if not row.any()]
    rep.lines.append(f"reach: {100 * share:.0f} % of the table with the tool pointing down 8 cm over it "
                     f"({ok.size} points, 5 cm apart)" + (f"; none at x = {', '.join(f'{x:.2f}' for x in near)} m"
                                                          if near else ""))
    far = float(np.mean(ok[-1]))
    rep.lines.append(f"far edge (x = {xs[-1]:.2f} m): {100 * far:.0f} % reached")
    if share < MIN_REACH:
        rep.problems.append(f"the arm reaches {100 * share:.0f} % of the table from above (picks there fail "
                            "'unreachable'): move it (robot.base_pose, robot.mount_height) or use a mobile base")
    b = world.scene.bin
    if b is not None:
        over = Pose.from_pos_mat(np.array([*b.center, t.top_z + b.size[2] + 0.15]), DOWN)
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


def main(robot_file: str) -> int:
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
