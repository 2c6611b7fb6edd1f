"""Time the robot core's hot paths: Pinocchio FK and Jacobian, a mink QP step, IK solves, a control step.

Each figure is the median over ``--repeats`` repeats of the mean time of ``--calls`` calls, so one
slow repeat (a context switch) does not move it. Run: ``python benchmarks/bench_kinematics.py [--json]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from collections.abc import Callable

import mink
import numpy as np
import pinocchio as pin

from skillforge.robot import Robot
from skillforge.robots.iiwa14 import IIWA14


def median_call_time(fn: Callable[[], object], calls: int, repeats: int) -> float:
    """Median over repeats of the mean seconds per call."""
    fn()  # warm caches and lazy imports
    means = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        means.append((time.perf_counter() - start) / calls)
    return statistics.median(means)


def run(calls: int, repeats: int, seed: int) -> dict[str, float]:
    robot = Robot(IIWA14)
    kin, ik = robot.kinematics, robot.ik
    rng = np.random.default_rng(seed)
    q = kin.full_configuration(rng.uniform(kin.lower_limits, kin.upper_limits))
    frame = kin.tool_frame_id

    def fk() -> None:
        pin.forwardKinematics(kin.model, kin.data, q)
        pin.updateFramePlacement(kin.model, kin.data, frame)

    def jacobian() -> None:
        pin.computeFrameJacobian(kin.model, kin.data, q, frame, pin.LOCAL_WORLD_ALIGNED)

    # One QP step toward a reachable target, from a fixed configuration.
    targets = [ik.forward(rng.uniform(ik.lower, ik.upper)) for _ in range(64)]
    ik.frame_task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(targets[0][1]), targets[0][0]))
    ik.configuration.update(ik.full_q(robot.home_qpos))
    tasks = [ik.frame_task, ik.posture_task]

    def qp_step() -> None:
        mink.solve_ik(ik.configuration, tasks, ik.step_time, solver="daqp", damping=robot.config.ik_damping,
                      limits=ik.limits, constraints=ik.constraints)

    cycle = iter(range(10**12))

    def full_solve() -> None:
        pos, rot = targets[next(cycle) % len(targets)]
        ik.solve(robot.home_qpos, pos, rot)

    # One controller command: a 1 cm step from where the arm is, warm-started, no restarts.
    controller = robot.controller()
    step = np.array([0.01, 0.0, 0.0])

    def command() -> None:
        controller.reset(robot.home_qpos)
        controller.command(robot.home_qpos, step, 0.0)

    iterations, converged = [], 0
    for pos, rot in targets:
        result = ik.solve(robot.home_qpos, pos, rot)
        iterations.append(result.iterations)
        converged += result.converged

    return {
        "pinocchio_fk_us": median_call_time(fk, calls, repeats) * 1e6,
        "pinocchio_frame_jacobian_us": median_call_time(jacobian, calls, repeats) * 1e6,
        "kinematics_tool_pose_us": median_call_time(lambda: kin.tool_pose(q[kin.arm_q_idx]), calls, repeats) * 1e6,
        "mink_solve_ik_us": median_call_time(qp_step, max(1, calls // 10), repeats) * 1e6,
        "ik_solve_random_target_ms": median_call_time(full_solve, max(1, calls // 100), repeats) * 1e3,
        "controller_command_us": median_call_time(command, max(1, calls // 10), repeats) * 1e6,
        "ik_median_iterations": float(np.median(iterations)),
        "ik_converged_fraction": converged / len(targets),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=10_000, help="calls per repeat (IK uses fewer)")
    parser.add_argument("--repeats", type=int, default=7, help="repeats; the median is reported")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args()
    results = run(args.calls, args.repeats, args.seed)
    if args.json:
        print(json.dumps({"machine": platform.processor() or platform.machine(), **results}, indent=2))
        return
    print(f"{'measure':32s} {'median':>10s}")
    for name, value in results.items():
        print(f"{name:32s} {value:10.3f}")


if __name__ == "__main__":
    main()
