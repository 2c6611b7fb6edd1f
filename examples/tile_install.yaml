# The learned part of ceiling-tile installation, trained with rsl-rl's PPO from the reward learned from video
# (eq. 10) alone: each episode starts with the tile held tilted under the target cell (the pick and the carry are
# IK skills); the policy threads it up through the opening, levels it and brings it over its cell for max_steps
# steps; as soon as the held tile is within task.seat's region of its seat the arm seats it (centred, squared and
# lowered onto the flanges, as a compliant wrist would), lets go and lets it settle. A tile that never gets there
# stays on the cup (seat.miss=hold; the cup does not tear off, suction.max_force): let go near its seat it would
# rest on the webs, which the learned reward cannot tell from seated at 48 px (docs/lab/tile-rl.md, session 4).
# Training episodes start along the demonstrated way in, first near its end and further back as the policy learns
# (task.start_spread, task.start_pace=seated: a stage back once half the episodes started near the low end ended
# in the seat, a stage forward again once almost none did); evaluations start under the cell. The reward follows
# how far along the demonstrations the robot's frame looks (reward.timing=nearest) and pays its changes. The env's
# success flag is logged, never fed to the learner. The actor sees proprioception (the tool's pose relative to the
# target cell, the time); the reward sees the camera. Actions move and turn the tool along its own axes, so that
# one motion of the held tile is one action sequence in every context.
#   .venv/bin/skillforge run config=examples/tile_install.yaml
#   .venv/bin/skillforge run config=examples/tile_install.yaml reward=tile_oracle      # the ground-truth yardstick
# The runs in docs/RESULTS.md add task.grid.open_beyond=true task.seat.max_yaw_deg=46
# learner.algorithm.entropy_coef=0 (and, for lfd, the open grid's own translator); with reward=tile_oracle that
# installs from under the cell after about half an hour.
select:
  task: tile
  learner: ppo
  reward: lfd
task:
  start: under_cell
  start_spread: 1.0
  start_pace: seated
  start_stage: 0.05
  start_frontier: 0.5  # half the starts within a stage of the low end, where the policy is learning
  release: seat
  seat:
    when: inside
    miss: hold
    max_yaw_deg: 10.0
  suction:
    max_force: 1.0e9
  max_steps: 80
  context_pool: 48
  views:
    episode_view: random
  actions:
    move_scale: 0.035
    turn_scale: 0.1
    frame: tool
reward:
  translator: pretrained:tile-translator
  from_stroke: thread
  image_weight: 0.005
  timing: nearest
  difference: true
learner:
  max_iterations: 2000
  max_wall_time_s: 7200
  rollout_steps: 640
  num_envs: 8  # a tile run is bound by its workers' lock-step: eight collect ~1.4x what four do on 2 cores
  save_every: 25
  eval_episodes: 2
  algorithm:
    minibatch_size: 128
  actor:
    observations: [proprio]
    hidden_dims: [128, 128]
    init_std: 0.3
