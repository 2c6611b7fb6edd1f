"""The keys of the rewards learned from video. Torch-free, so that registering them loads no torch.

The three rewards are one computation with different weights: ``feature_tracking`` (eq. 8) weighs the feature
term alone, ``image_tracking`` (eq. 9) the image term alone, ``lfd`` (eq. 10) both, the image term by ω.
"""

from __future__ import annotations

from dataclasses import dataclass

from skillforge.errors import ConfigError
from skillforge.fields import setting


@dataclass(kw_only=True)
class TrackingRewardConfig:
    translator: str = setting("", "the context translator: pretrained:NAME, a learner=context_translation run "
                                  "directory or its translator.pt (required)")
    feature_weight: float = setting(1.0, "weight of eq. (8), minus the mean squared distance between the robot's "
                                         "frame's features and the translated demonstrations' features")
    image_weight: float = setting(0.0, "weight of eq. (9), minus the mean squared distance between the robot's "
                                       "frame and the translated demonstrations' frames (pixels in [-1, 1])")
    demos: int = setting(16, "demonstrations averaged at every step (eq. 8's n), of those the translator file "
                             "carries; 0: all of them")
    from_stroke: str = setting("", "follow each demonstration from its first frame of this move on (the tile "
                                   "demonstrator's moves: reach, lift, out, carry, rise, thread, level, square, "
                                   "over_cell, lower, let_go, rest); empty: from its first frame")
    late_weight: float = setting(0.0, "steps later in the episode weigh 1 + late_weight * (their share of it): "
                                      "0 weighs every step alike")
    timing: str = setting("time", "which goal frame a step is compared with: time (the one at the step's share of "
                                  "the episode, as eqs. 8-10's shared index t) or nearest (the score is how far "
                                  "along the demonstrations the nearest goal frames are, in [0, 1]: no clock, so an "
                                  "episode may start part of the way in and end early) or tracked (nearest, "
                                  "but among the goal frames within track_reach of the last step's match: the "
                                  "score moves along the way as the robot does and cannot jump back or ahead)",
                   choices=("time", "nearest", "tracked"))
    nearest_temperature: float = setting(0.1, "timing=nearest: the softness of 'nearest', as a share of the frames' "
                                              "mean distance above the nearest one's (small: the nearest alone)",
                                         above=0)
    track_reach: float = setting(0.05, "timing=tracked: how far along the way (a share of it) the matched goal "
                                       "frames may move in one step, back or ahead", above=0)
    difference: bool = setting(False, "reward the change of the score from the step before (the first step: from the "
                                      "episode's start state): "
                                      "the undiscounted return becomes the last frame's score minus the first's, "
                                      "and what a context adds to every score alike cancels; under the learner's "
                                      "discount γ < 1 a fall counts more than the same rise later, so a dip on "
                                      "the way in costs (learner.algorithm.gamma=1 removes that)")
    step_cost: float = setting(0.0, "a constant taken off every step's reward, the same in every state; only the "
                                    "episode's end stops it (with task.release=seat: the seat), so it pays finishing "
                                    "sooner (only an installed tile ends it early: a tile that never reaches the "
                                    "seat runs on and pays it, though the learned score may pay its end like a "
                                    "seated one; docs/lab/tile-rl.md, sessions 14-15). With a cost the seat's done "
                                    "flag enters the objective, which makes the reward no longer the video's alone",
                               at_least=0)
    robot_pixels: str = setting("shown", "what the image term does with the pixels that show the robot: shown "
                                         "(compares them as any other) or masked (leaves out every pixel that shows "
                                         "the robot in the step's frame or in the context's first frame, whose arm "
                                         "the translated demonstrations keep where it stood: the demonstrators have "
                                         "no arm; needs task.views.robot_mask=true)", choices=("shown", "masked"))
    goal_weight: float = setting(0.0, "take off the score this times the image term's distance to the translated "
                                      "demonstrations' last frame (the installed look), as a share of the context's "
                                      "first frame's distance to it: a tile that looks levelled but is not in its "
                                      "cell scores below one that is (0: off)", at_least=0)
    untrained: bool = setting(False, "an untrained translator of the translator file's shape instead of its "
                                     "weights: the 'generic features' baseline")
    seed: int = setting(0, "seed of the untrained translator's weights")
    image_key: str = setting("image", "the observation's camera frame (uint8, H x W x 3) when it is a dict")
    device: str = setting("cpu", "torch device of the translator")


@dataclass(kw_only=True)
class FeatureTrackingConfig(TrackingRewardConfig):
    """Eq. (8) alone."""


@dataclass(kw_only=True)
class ImageTrackingConfig(TrackingRewardConfig):
    """Eq. (9) alone."""

    feature_weight: float = setting(0.0, "weight of eq. (8) (0: image tracking alone)")
    image_weight: float = setting(1.0, "weight of eq. (9), minus the mean squared distance between the robot's "
                                       "frame and the translated demonstrations' frames (pixels in [-1, 1])")


@dataclass(kw_only=True)
class LfdConfig(TrackingRewardConfig):
    """Eq. (10): R_f + ω R_i."""

    image_weight: float = setting(1.0, "ω of eq. (10): the image term's weight beside the feature term's")


def check_reward_config(name: str, config: TrackingRewardConfig) -> None:
    """One-line errors when the run is built, before any file is written."""
    if not config.translator:
        raise ConfigError(f"reward '{name}' is computed with a context translator: set reward.translator="
                          "pretrained:tile-translator (or a learner=context_translation run directory or its .pt)")
    if config.feature_weight < 0 or config.image_weight < 0 or config.feature_weight + config.image_weight == 0:
        raise ConfigError(f"reward.feature_weight={config.feature_weight} and reward.image_weight="
                          f"{config.image_weight} must be >= 0 and not both 0")
    if config.demos < 0 or config.late_weight < 0:
        raise ConfigError(f"reward.demos={config.demos} and reward.late_weight={config.late_weight} must be >= 0")
