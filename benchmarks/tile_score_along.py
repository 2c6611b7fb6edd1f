"""How far along the demonstrations the learned reward says the robot is, at each share of the expert's way in.

The learned reward with ``reward.timing=nearest`` scores a frame by how far along the translated demonstrations its
nearest goal frames lie (0: the window's first frame, 1: its last). A reward PPO can learn the segment from rises
along the whole way. This teleports the held tile to shares 0, 0.05, .., 1 of the scripted expert's learned segment
(``start_under_cell``) in validation contexts (seeds 30000+, both views), renders the episode's camera and prints
the score (soft-nearest, as the reward computes it), the nearest goal frame's share and how many pixels of the held
tile the camera sees, per context and on average.

``--robot`` says what the scored frame shows of the arm: ``shown`` (as the env renders it), ``hidden`` (its geoms
not drawn, the scene behind them shows) or ``masked`` (its pixels painted one flat grey, as a mask computed from
the arm's kinematics and the camera's calibration could on a real robot). The context's first frame, which the
goals are translated from, is always as rendered.

    MUJOCO_GL=egl python benchmarks/tile_score_along.py --seeds 30000:30004 [--robot shown|hidden|masked]
    MUJOCO_GL=egl python benchmarks/tile_score_along.py --translator RUN task.grid.open_beyond=true
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np
import torch

from skillforge.plugins.learners.context_translation.images import frames_to_tensor
from skillforge.plugins.rewards.lfd.config import TrackingRewardConfig
from skillforge.plugins.rewards.lfd.reward import TrackingReward
from skillforge.tasks.tile.scene import TILE
from skillforge.tasks.tile.start import start_under_cell
from skillforge.testing import make_env

SEGMENT = ["reward=tile_oracle", "task.start=under_cell", "task.release=seat", "task.seat.when=inside",
           "task.seat.miss=hold", "task.seat.max_yaw_deg=10", "task.suction.max_force=1e9", "task.max_steps=80",
           "task.actions.move_scale=0.035", "task.actions.turn_scale=0.1", "task.actions.frame=tool"]
SHARE_STEP = 0.05  # the printed shares of the way: 0, 0.05, .., 1
SHARES = np.round(np.arange(0.0, 1.0 + 1e-9, SHARE_STEP), 2)
HIDDEN_GROUP = 5  # the geom group the arm is moved to when it is not drawn
MASK_GREY = 128


class ArmFrames:
    """The episode's camera frame with the arm shown, hidden or masked."""

    def __init__(self, task, robot: str) -> None:
        self.task, self.robot = task, robot
        size = task.config.views.image_size
        self.option = mujoco.MjvOption()
        if robot == "hidden":
            for g in task._robot_geoms:
                task.model.geom_group[g] = HIDDEN_GROUP
            self.option.geomgroup[HIDDEN_GROUP] = 0
        self.renderer = mujoco.Renderer(task.model, size, size)
        self.arm = np.array(sorted(task._robot_geoms))
        self.tile = np.flatnonzero(task.model.geom_bodyid == task.model.body(TILE).id)

    def _pixels_of(self, geoms: np.ndarray) -> np.ndarray:
        """Which pixels show one of ``geoms`` (a segmentation render, drawn as the frame is)."""
        task = self.task
        self.renderer.enable_segmentation_rendering()
        self.renderer.update_scene(task.data, camera=task.view, scene_option=self.option)
        ids, types = np.moveaxis(self.renderer.render(), -1, 0)
        self.renderer.disable_segmentation_rendering()
        return (types == int(mujoco.mjtObj.mjOBJ_GEOM)) & np.isin(ids, geoms)

    def tile_pixels(self) -> int:
        """How many pixels of the held tile the camera sees."""
        return int(self._pixels_of(self.tile).sum())

    def __call__(self) -> np.ndarray:
        task = self.task
        self.renderer.update_scene(task.data, camera=task.view, scene_option=self.option)
        frame = self.renderer.render().copy()
        if self.robot == "masked":
            frame[self._pixels_of(self.arm)] = MASK_GREY
        return frame


def _walk(task, frames: ArmFrames, reward: TrackingReward, args) -> dict[float, float]:
    """timing=tracked: the score at each of ``SHARES``, the tile walked there from ``--walk-from`` in steps
    of ``--walk`` and scored at every step (the match follows the frames as in an episode)."""
    scored = {}
    for share in np.arange(args.walk_from, 1.0 + 1e-9, args.walk):
        start_under_cell(task, float(share))
        image = frames_to_tensor(frames(), reward.demos.device)
        value = reward._progress(image, reward.demos.encode(image))
        if abs(share / SHARE_STEP - round(share / SHARE_STEP)) < 1e-6:
            scored[round(float(share), 2)] = value
    return scored


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="30000:30004", help="validation seeds, start:stop")
    parser.add_argument("--views", default="iso,bottom")
    parser.add_argument("--robot", choices=("shown", "hidden", "masked"), default="shown")
    parser.add_argument("--translator", default="pretrained:tile-translator")
    parser.add_argument("--untrained", action="store_true", help="an untrained translator of the same shape")
    parser.add_argument("--image-weight", type=float, default=0.005, help="as examples/tile_install.yaml")
    parser.add_argument("--feature-weight", type=float, default=1.0, help="0: the image term alone")
    parser.add_argument("--timing", choices=("nearest", "tracked"), default="nearest",
                        help="tracked: walk the way in --walk steps from --walk-from, the match followed step by step")
    parser.add_argument("--track-reach", type=float, default=0.05, help="reward.track_reach (timing=tracked)")
    parser.add_argument("--walk", type=float, default=0.01, help="timing=tracked: the walk's step, a share of the way")
    parser.add_argument("--walk-from", type=float, default=0.0, help="timing=tracked: where the walk starts")
    parser.add_argument("overrides", nargs="*", help="more task overrides (task.grid.open_beyond=true)")
    args = parser.parse_args()
    env = make_env("tile", *SEGMENT, *args.overrides)
    task = env.unwrapped
    reward = TrackingReward(TrackingRewardConfig(translator=args.translator, from_stroke="thread", timing=args.timing,
                                                 track_reach=args.track_reach, image_weight=args.image_weight,
                                                 feature_weight=args.feature_weight,
                                                 untrained=args.untrained))
    frames = ArmFrames(task, args.robot)
    shares = SHARES
    scores, nearest, seen = [], [], []
    start, stop = map(int, args.seeds.split(":"))
    for seed in range(start, stop):
        for view in args.views.split(","):
            obs, _ = env.reset(seed=seed, options={"evaluation": True, "view": view})
            reward.start_episode(task.context_observation(obs), task.config.max_steps)
            goal = reward.goal
            row, near, pixels = [], [], []
            walked = _walk(task, frames, reward, args) if args.timing == "tracked" else {}
            for share in shares:
                start_under_cell(task, float(share))
                image = frames_to_tensor(frames(), reward.demos.device)
                features = reward.demos.encode(image)
                row.append(walked.get(float(share), np.nan) if walked else reward._progress(image, features))
                distance = torch.mean((goal.features - features) ** 2, dim=1)
                near.append(int(distance.argmin()) / (goal.frames - 1))
                pixels.append(frames.tile_pixels())
            scores.append(row)
            nearest.append(near)
            seen.append(pixels)
            print(f"{seed} {view:6s} " + " ".join(f"{v:.2f}" for v in row), flush=True)
    print("share         " + " ".join(f"{s:.2f}" for s in shares))
    print("score (mean)  " + " ".join(f"{v:.2f}" for v in np.mean(scores, 0)) +
          (f"  (tracked, walked from {args.walk_from} in steps of {args.walk})" if args.timing == "tracked" else ""))
    print("nearest frame " + " ".join(f"{v:.2f}" for v in np.mean(nearest, 0)) + "  (feature term's arg-min)")
    print("tile pixels   " + " ".join(f"{v:4.0f}" for v in np.mean(seen, 0)) + f"  (of {frames.renderer.width ** 2})")


if __name__ == "__main__":
    main()
