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
# how far along the demonstrations the robot's frame looks (reward.timing=nearest), less how far the frame is from
# the demonstrations' installed look with the robot's own pixels left out (reward.goal_weight, reward.robot_pixels;
# seen from underneath, task.views.episode_view), and pays its changes. The env's success flag is logged, never fed to
# the learner. The actor sees proprioception (the tool's pose relative to the
# target cell, the time); the reward sees the camera. Actions move and turn the tool along its own axes, so that
# one motion of the held tile is one action sequence in every context.
#   .venv/bin/skillforge run config=examples/tile_install.yaml                          # 2 h: pretrained:tile-install
#   .venv/bin/skillforge run config=examples/tile_install.yaml reward=tile_oracle      # the ground-truth yardstick
#   .venv/bin/skillforge run config=examples/tile_install.yaml reward.untrained=true   # the "generic features" one
# The grid is open beyond the target (task.grid.open_beyond: the tile stays in view while it is levelled and squared)
# and the reward's translator is the open grid's, fitted to 200 demonstrations (pretrained:tile-translator-open;
# examples/tile_chain.sh makes one from nothing). pretrained:tile-install is session 16's run goal of this recipe
# (docs/lab/tile-rl.md), trained with task.views.names=[bottom], which trains as this file's views do (the actor
# sees no camera and the reward sees the bottom one), for 1 h and resumed for 55 min.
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
    max_yaw_deg: 46.0  # the seat squares a tile at any turn, as it centres and lowers it: the policy need not
  suction:
    max_force: 1.0e9
  max_steps: 80
  context_pool: 48
  grid:
    open_beyond: true
  views:
    names: [bottom, iso]  # the evaluations' views
    episode_view: first  # training episodes seen from underneath: the reward's camera (the actor sees none)
    robot_mask: true  # the robot's pixels, for reward.robot_pixels=masked
  actions:
    move_scale: 0.035
    turn_scale: 0.1
    frame: tool
reward:
  translator: pretrained:tile-translator-open
  from_stroke: thread
  image_weight: 0.005
  timing: nearest
  difference: true
  robot_pixels: masked
  goal_weight: 1.0
learner:
  max_iterations: 2000
  max_wall_time_s: 7200
  rollout_steps: 640
  num_envs: 8  # a tile run is bound by its workers' lock-step: eight collect ~1.4x what four do on 2 cores
  save_every: 25
  eval_episodes: 2
  algorithm:
    minibatch_size: 128
    entropy_coef: 0.0
  actor:
    observations: [proprio]
    hidden_dims: [128, 128]
    init_std: 0.3
