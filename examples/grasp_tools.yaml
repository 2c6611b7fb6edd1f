# One member of the shipped pretrained:grasp (docs/RESULTS.md): 40 iterations of DAgger from the grasp task's
# scripted expert on random objects only (imitation of its actions from pixels, tray images shifted at random);
# the keypoint image encoder; one object in the tray, a closer camera, the jaw starting at yaw 0, a second 48x48
# view from the hand (task.cameras.wrist: it turns with the jaw; the paper has the tray view only), and half the
# task's default descent per step, so the jaw takes 19 steps down instead of 10.
#   .venv/bin/skillforge run config=examples/grasp_tools.yaml seed=0   (~21-25 min on 2 CPU cores)
#   .venv/bin/skillforge eval runs/grasp-dagger/<stamp> task.objects=tools trials=100
# pretrained:grasp is seeds 0-5 of this file as one ensemble (~75 min, two members at a time):
#   bash examples/train_grasp_ensemble.sh grasp.pt
# The members were trained as learner=ppo with a warm start as long as the run (learner.warm_start_*), before
# dagger was a learner of its own; these are the same keys in dagger's terms (docs/lab/ names "the recipe" of
# runs 40-65 as it was then: add `learner.last_weight=5 task.actions.descend_step=0.03`).
# PPO on top of it is a second run: skillforge run task=grasp learner=ppo learner.init=runs/grasp-dagger/<stamp>
# with this file's task keys and the actor keys below (plugins/learners/dagger/README.md).
# Any key can still be overridden on the command line after config=.
select:
  task: grasp
  learner: dagger
task:
  objects:
    count: 1
  start:
    yaw_range: 0  # the jaw starts at yaw 0, as pybullet's Kuka does: it makes the turn learnable
  actions:
    descend_step: 0.015  # 19 moves before the close instead of 10: more chances to correct where it lands
  cameras:
    distance: 0.66
    elevation: 62
    wrist: true  # the hand's view: an object's angle in it is the turn still needed
learner:
  max_iterations: 40
  updates: 150
  shift: 4
  shift_groups: [image]  # the tray view only: in the wrist view an offset is the move still needed
  last_weight: 10  # each episode's last action, the one that sets where the jaw closes, weighs 10x
  save_every: 20
  eval_episodes: 10
  max_wall_time_s: 3600
  actor:
    image_encoder: keypoints
    cnn_kernels: [8, 3, 3]
    cnn_strides: [4, 1, 1]
