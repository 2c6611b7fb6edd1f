# What `skillforge run task=grasp learner=ppo` trains with when nothing else is said: the grasp task declares it
# (tasks/grasp/plugin.py, learner_defaults=). It sits under the command line and is not read under config=FILE; preset=paper
# replaces it (the paper's Table 2 as the paper ran it) and preset=none leaves it out.
# PPO from scratch, made to learn in the time a user has (docs/lab/ppo-from-scratch.md, session of 23 December):
# - shaped_lift: the distance to the object every step, then grasp, lift and success, not the sparse lift alone;
# - one object in the tray, as every evaluation has;
# - the views the DAgger recipe uses (examples/grasp_tools.yaml): the tray camera closer, and a wrist camera, in
#   which an offset of the object is the move still needed;
# - the keypoint image encoder (where things are, not what they look like) and a learning rate of 5e-4.
# The critic sees the objects' poses (learner.critic.privileged, the ppo learner's default).
select:
  reward: shaped_lift
task:
  objects:
    count: 1
  cameras:
    distance: 0.66
    elevation: 62
    wrist: true
learner:
  algorithm:
    learning_rate: 5.0e-4
  actor:
    image_encoder: keypoints
    cnn_kernels: [8, 3, 3]
    cnn_strides: [4, 1, 1]
