# Tiny: the whole DAG in well under a minute; used by the tests. Two objects per group, so
# every group has a train and a test object.
seed: 0
sources:
  random_urdfs: 3
  named: [duck, mug, teddy]
  bottles: 2
views:
  count: 3
grasps:
  contact_points: 6
  rolls: 2
simulation:
  trials: 2
# Training: the default's 10 passes and stand-off 0 (config.yaml) over these few templates.
# (The second stand-off's outputs are tested on the user-mesh run, tests/test_user_meshes.py.)
training:
  cv_folds: 2
  lambdarank: {rounds: 10}
  forest: {trees: 10}
execution:
  trials: 3
closed_loop:
  views: 2
# The models are not exported to MLflow (most of a tiny training job's time); the user-mesh
# run of tests/test_user_meshes.py exports them and checks each is logged in its run.
mlflow:
  log_models: false
