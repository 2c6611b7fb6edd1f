"""Registers the rewards learned from video: ``feature_tracking`` (eq. 8), ``image_tracking`` (eq. 9), ``lfd`` (eq. 10).

Torch-free at import: a factory loads the translator only when a run builds its env.
"""

from __future__ import annotations

from typing import Any

from skillforge.hooks import hookimpl
from skillforge.plugins.rewards.lfd.config import (
    FeatureTrackingConfig,
    ImageTrackingConfig,
    LfdConfig,
    check_reward_config,
)


def _factory(name: str):
    def make(config: Any) -> Any:
        check_reward_config(name, config)  # before torch is imported: a missing translator is a one-line error
        from skillforge.plugins.rewards.lfd.reward import TrackingReward

        return TrackingReward(config, name)
    make.__name__ = f"make_{name}"
    return make


@hookimpl
def skillforge_register_rewards(registrar) -> None:
    registrar.add("feature_tracking", _factory("feature_tracking"), FeatureTrackingConfig,
                  "eq. (8): the robot's frame's features near the translated demonstrations' (needs reward.translator)")
    registrar.add("image_tracking", _factory("image_tracking"), ImageTrackingConfig,
                  "eq. (9): the robot's frame near the translated demonstrations' frames (needs reward.translator)")
    registrar.add("lfd", _factory("lfd"), LfdConfig,
                  "eq. (10): feature tracking + ω image tracking, learned from demonstration video "
                  "(needs reward.translator)")
