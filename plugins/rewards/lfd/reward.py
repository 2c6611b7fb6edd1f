"""The seed paper's rewards for learning from demonstration video, eqs. (8)-(10), on the robot's own frames.

    R_f(O^l_t) = -|| En_s(O^l_t) - mean_i T(z_s^i,t, z_t) ||^2            eq. (8), feature tracking
    R_i(O^l_t) = -|| O^l_t - mean_i M(O^s_i,t, O^t_0) ||^2                 eq. (9), image tracking
    R(O^l_t)   = R_f + ω R_i                                               eq. (10)

What ours does where the text is silent, and why:
- The squared norms are means over features and over pixels (not sums), so that ω does not depend on the image
  size or the feature count.
- Time: step t of an episode of T steps follows goal frame round(t / T * (K - 1)) of the K demonstration frames
  (the demonstrations are time-normalised to K frames; the last one is held after T). So the reward says "be
  where the demonstrations were at this share of the way", as the equations' shared index t does.
- The average over demonstrations is the equations' 1/n sum, taken over the demonstrations the translator file
  carries (``demos`` of them); the authors' code weighs late steps more, which ``late_weight`` offers and leaves
  off by default: the final frames already dominate a tracking reward once the earlier ones are matched.
- Each episode costs one translation of every demonstration frame at its start (one batch; the demonstrations'
  own encodings are made once, and frames are decoded only for the image term); each step costs one encoding of
  the robot's frame (none for the image term alone).
- ``timing=nearest`` (``time`` by default) drops the clock: the score is how far along the demonstrations the
  goal frames nearest the robot's frame are (a soft arg-min over eq. 10's distance to every goal frame, as a share
  of the way). Eqs. 8-10 compare step t with goal frame t, which punishes an episode that starts part of the way
  in (reference-state starts) or ends early (a seated tile) for being ahead of the clock.
- ``timing=tracked`` is ``nearest`` searched only within ``track_reach`` of the last step's match (the episode's
  start frame is matched among all of them). Frames part of the way in can look more like earlier goal frames than
  like their own (the tile half through the opening scores below where it entered, docs/lab/tile-rl.md, session
  13); followed step by step the match cannot fall back there in one jump, nor leap ahead on a look-alike. On the
  tile it removed that dip and the seated tile's jump to the last frames with it, so the recipe keeps ``nearest``.
- ``difference`` (off by default) rewards the change of that score from the step before instead (the first step
  is scored against the state the episode starts in, ``observe_start``): potential-based shaping, so an episode's
  return is its last frame's score minus its start's. What a context adds to every score alike (its lighting and colours, how well the translator knows it) then cancels;
  without it that offset is most of the spread between episodes (docs/lab/tile-rl.md).
- ``robot_pixels=masked`` (``shown`` by default) leaves the robot out of the image term: the pixels that show it in
  the step's frame or in the context's first frame (whose arm the translated demonstrations keep where it stood).
  The demonstrators have no arm, so where the arm is the robot's frame cannot match a demonstration's.
- ``goal_weight`` (0 by default) takes off the score the image term's distance to the demonstrations' last frame,
  the installed look, as a share of the context frame's: the phase estimate alone pays a tile levelled under the
  grid or over another cell about what it pays an installed one (docs/lab/tile-rl.md, sessions 15-16).
- ``step_cost`` (0 by default) is taken off every step. It is not from the video: it makes the episode's end pay,
  for a score that cannot tell a seated tile from one resting on the webs beside its seat.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from skillforge.errors import ConfigError
from skillforge.plugins.learners.context_translation.images import frames_to_tensor
from skillforge.plugins.rewards.lfd.config import TrackingRewardConfig, check_reward_config
from skillforge.plugins.rewards.lfd.goal import Goal, TranslatedDemos


class TrackingReward:
    """A learned reward (:class:`skillforge.reward.ObservationReward`): needs no task quantity, only frames."""

    requires: tuple[str, ...] = ()

    def __init__(self, config: TrackingRewardConfig, name: str = "lfd", demos: TranslatedDemos | None = None) -> None:
        check_reward_config(name, config)
        self.config, self.name = config, name
        self.demos = demos if demos is not None else TranslatedDemos(
            config.translator, demos=config.demos, from_stroke=config.from_stroke, untrained=config.untrained,
            seed=config.seed, device=config.device)  # ``demos``: another reward's, shared (batch.py's per-env copies)
        self.goal: Goal | None = None
        self.horizon = 1
        self.last_terms: dict[str, float] = {}  # the step's feature and image terms, before weighting
        self._previous: float | None = None  # the last step's tracking score (reward.difference)
        self._goal_pixels: tuple[torch.Tensor, ...] | None = None  # the goal's frames flat, g^2, their |g|^2
        self._shares = torch.zeros(1)  # each goal frame's share of the way (timing=nearest)
        self._at: float | None = None  # the last step's matched share of the way (timing=tracked)
        self._context_robot: torch.Tensor | None = None  # robot_pixels=masked: the context frame's robot pixels
        self._kept: torch.Tensor | None = None  # robot_pixels=masked: the step's pixels compared, (H, W) of 0/1
        self._goal_reach = 1.0  # goal_weight: the context frame's image distance to the last goal frame

    # ---- ObservationReward ----------------------------------------------------------------------
    def start_episode(self, first_observation: Any, max_steps: int) -> None:
        c = self.config
        self.goal = self.demos.goal(self.frame(first_observation), images=c.image_weight > 0 or c.goal_weight > 0)
        if self.goal.images is not None:  # timing=nearest's distances to every goal frame, one product a step
            flat = self.goal.images.reshape(self.goal.frames, -1)
            self._goal_pixels = (flat, flat * flat, (flat * flat).sum(dim=1))
        if c.robot_pixels == "masked":
            self._context_robot = self._robot_pixels(first_observation)
            self.see(first_observation)
        if c.goal_weight:
            self._goal_reach = max(float(self._image_distances(self.image(first_observation))[-1]), 1e-9)
        self._shares = torch.linspace(0.0, 1.0, self.goal.frames)
        self.horizon = max(1, int(max_steps))
        self._previous: float | None = None
        self._at = None

    def observe_start(self, quantities: dict[str, Any], observation: Any) -> None:
        """The episode's state before its first action: with ``difference`` the first step is scored against it
        (a tile seated by the first action earns its whole change)."""
        if self.config.difference:
            self.see(observation)
            self.observe_start_image(self.image(observation))

    def score(self, quantities: dict[str, Any], observation: Any, step: int) -> float:
        self.see(observation)
        return self.score_image(self.image(observation), step)

    def see(self, observation: Any) -> None:
        """Take the pixels the image term compares from ``observation`` (``robot_pixels=masked``; else nothing)."""
        if self.config.robot_pixels == "masked":
            self._kept = 1.0 - torch.maximum(self._context_robot, self._robot_pixels(observation))

    def batch_scorer(self, num_envs: int) -> Any:
        """:class:`skillforge.reward.ScoredInBatches`: this reward for ``num_envs`` envs, scored in the learner."""
        from skillforge.plugins.rewards.lfd.batch import TrackingBatch

        return TrackingBatch(self, num_envs)

    # ---- the same on frames as the networks take them (batch.py encodes many at once) --------------------
    def image(self, observation: Any) -> torch.Tensor:
        """The observation's frame as the networks take it: ``(3, H, W)`` in [-1, 1]."""
        return frames_to_tensor(self.frame(observation), self.demos.device)

    def observe_start_image(self, image: torch.Tensor, features: torch.Tensor | None = None) -> None:
        """``observe_start`` on the start frame's ``image`` (and its encoding ``features``, if made already)."""
        if self.config.difference:
            self._previous = self._value(image, 0, features)

    def score_image(self, image: torch.Tensor, step: int, features: torch.Tensor | None = None) -> float:
        """``score`` on the step's ``image`` (and its encoding ``features``, if made already)."""
        value = self._value(image, step, features)
        if not self.config.difference:
            return value - self.config.step_cost
        previous, self._previous = self._previous, value
        return (0.0 if previous is None else value - previous) - self.config.step_cost

    def _value(self, image: torch.Tensor, step: int, features: torch.Tensor | None = None) -> float:
        """The tracking score of ``image`` at ``step`` (eqs. 8-10, or the nearest goal frames' progress)."""
        if self.goal is None:
            raise RuntimeError(f"reward '{self.name}' scored a step before its episode started (start_episode)")
        c = self.config
        if c.feature_weight and features is None:
            features = self.demos.encode(image)
        pixels = self._image_distances(image) if c.image_weight or c.goal_weight else None
        if c.timing in ("nearest", "tracked"):
            value = self._progress(pixels, features)
        else:
            k = self.goal_index(step)
            total, terms = 0.0, {}
            if c.feature_weight:
                z = features
                terms["feature"] = -float(torch.mean((z - self.goal.features[k]) ** 2))  # eq. (8)
                total += c.feature_weight * terms["feature"]
            if c.image_weight:
                terms["image"] = -float(pixels[k])  # eq. (9)
                total += c.image_weight * terms["image"]  # eq. (10): R_f + ω R_i
            self.last_terms = terms
            value = total * (1.0 + c.late_weight * k / max(1, self.goal.frames - 1))
        if c.goal_weight:
            self.last_terms["goal"] = float(pixels[-1]) / self._goal_reach
            value -= c.goal_weight * self.last_terms["goal"]
        return value

    def _image_distances(self, image: torch.Tensor) -> torch.Tensor:
        """Eq. (9)'s mean squared distance of ``image`` to every goal frame, ``(K,)``; with ``robot_pixels=masked``
        over the pixels that show no robot only. |g - x|^2 = |g|^2 - 2 g.x + |x|^2: one product with the goal's
        frames (two with the mask), no copies of them."""
        flat, squares, norms = self._goal_pixels
        x = image.reshape(-1)
        if self._kept is None:
            return (norms - 2.0 * (flat @ x) + x @ x) / x.numel()
        kept = self._kept.expand_as(image).reshape(-1)
        x = x * kept
        return (squares @ kept - 2.0 * (flat @ x) + x @ x) / max(float(kept.sum()), 1.0)

    def _progress(self, pixels: torch.Tensor | None, z: torch.Tensor | None) -> float:
        """``timing=nearest``: eq. (10)'s distance to every goal frame, and the soft-nearest frames' share of the way
        (0: the window's first frame, 1: its last). Needs no clock: a frame that looks like the demonstrations'
        last ones scores near 1 whichever step it comes at. ``timing=tracked``: among the frames within
        ``track_reach`` of the last match only (and the one nearest it, so that a small reach never leaves none)."""
        c = self.config
        distance = torch.zeros(self.goal.frames)
        if c.feature_weight:
            distance += c.feature_weight * torch.mean((self.goal.features - z) ** 2, dim=1)
        if c.image_weight:
            distance += c.image_weight * pixels
        shares = self._shares
        if c.timing == "tracked" and self._at is not None:
            gap = (shares - self._at).abs()
            near = gap <= c.track_reach + 1e-6
            near[gap.argmin()] = True
            distance, shares = distance[near], shares[near]
        above = distance - distance.min()
        weights = torch.softmax(-above / (c.nearest_temperature * float(above.mean()) + 1e-12), dim=0)
        self.last_terms = {"distance": float(distance.min())}
        self._at = float(weights @ shares)
        return self._at

    # ---- helpers --------------------------------------------------------------------------------
    def _robot_pixels(self, observation: Any) -> torch.Tensor:
        """The observation's robot mask (``task.views.robot_mask``) as an ``(H, W)`` float tensor of 0/1, checked."""
        mask = observation.get("robot_mask") if isinstance(observation, dict) else None
        if mask is None:
            raise ConfigError(f"reward '{self.name}' with reward.robot_pixels=masked reads the observation's "
                              "robot_mask, which it lacks: set task.views.robot_mask=true")
        return torch.as_tensor(np.asarray(mask) > 0, dtype=torch.float32, device=self.demos.device)

    def goal_index(self, step: int) -> int:
        """The goal frame step ``step`` (1 = after the first action) is compared with."""
        frames = self.goal.frames if self.goal is not None else self.demos.goal_frames
        return int(min(frames - 1, round(step / self.horizon * (frames - 1))))

    def frame(self, observation: Any) -> np.ndarray:
        """The observation's camera frame, checked: uint8 H x W x 3 at the translator's size."""
        frame = observation.get(self.config.image_key) if isinstance(observation, dict) else observation
        size = self.demos.image_size
        if frame is None:
            raise ConfigError(f"reward '{self.name}' reads the observation's {self.config.image_key!r}, which it lacks "
                              f"(it has {', '.join(observation)}); set reward.image_key")
        frame = np.asarray(frame)
        if frame.dtype != np.uint8 or frame.shape != (size, size, 3):
            raise ConfigError(f"reward '{self.name}' reads {size} x {size} x 3 uint8 frames (its translator's), the "
                              f"observation's {self.config.image_key!r} is {frame.dtype} {frame.shape}; set "
                              f"task.views.image_size={size}")
        return frame
