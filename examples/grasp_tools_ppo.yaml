# Stage 2 of the grasp recipe: PPO on top of a DAgger run of examples/grasp_tools.yaml. The same task keys
# (the policy sees the same view) and the same actor network; PPO starts from the imitating actor with a
# narrower std, and a fresh critic, with the sparse lift reward (not the shaped one the grasp task declares for
# PPO from scratch, tasks/grasp/learner_defaults/ppo.yaml).
#   .venv/bin/skillforge run config=examples/grasp_tools.yaml seed=0                       # stage 1: dagger
#   .venv/bin/skillforge run config=examples/grasp_tools_ppo.yaml init=runs/grasp-dagger/<stamp>
#   .venv/bin/skillforge run config=examples/grasp_tools_ppo.yaml init=pretrained:grasp learner.init_member=0
select:
  task: grasp
  learner: ppo
  reward: sparse_lift
task:
  objects:
    count: 1
  start:
    yaw_range: 0
  actions:
    descend_step: 0.015
  cameras:
    distance: 0.66
    elevation: 62
    wrist: true
learner:
  max_iterations: 100
  max_wall_time_s: 3600
  save_every: 20
  eval_episodes: 10
  algorithm:
    learning_rate: 1.0e-4
  actor:
    image_encoder: keypoints
    cnn_kernels: [8, 3, 3]
    cnn_strides: [4, 1, 1]
    init_std: 0.15
