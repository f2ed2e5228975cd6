# Tiny: the whole DAG in about a minute; used by the tests.
seed: 0
sources:
  random_urdfs: 1
  named: [duck, mug]
  bottles: 1
views:
  count: 3
grasps:
  contact_points: 6
  rolls: 2
simulation:
  trials: 2
