# A study that decides: at least 12 test objects and 150 test sets in every group, three
# training seeds, within 2 hours of `snakemake -j2 all --configfile config/study.yaml` on a
# 2-core machine. Same per-object data as the default config (views, grasps, trials), five
# times the objects; only stand-off 0 (Table 5's) is trained.
seed: 0
sources:
  random_urdfs: 111
  named: [duck, teddy, bunny, mug, torus, soccerball, lego, concave_box, shape_sorter]
  bottles: 40
split:
  test_fraction: 0.35
training:
  seeds: [0, 1, 2]
  standoffs: [0]
  # The schema's budget, 1,500 steps a model (config.yaml's demonstration budget undone).
  classifier: {epochs: null}
  ranking: {epochs: null}
  listnet: {epochs: null}
execution:
  trials: 10
closed_loop:
  views: 8
simulation:
  # The shapes as decomposed, as the study's figures in the README were made; the default
  # bound (8 pieces) changes the labels of lego, mug and shape_sorter (docs/simulation.md).
  max_collision_pieces: 0
