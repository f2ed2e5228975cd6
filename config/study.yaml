# A study that decides: every object of a group a test object once, by 3 folds of objects
# (about 40 test objects and 600 test sets a group), the intervals over objects and folds.
# `snakemake -j2 all --configfile config/study.yaml` on a 2-core machine: about 2 h 45 min
# with every installed method (ten; from its measured parts), about 1 h 20 min with
# config.yaml's five (training.methods; projected: studies/costs.md "Scale model"). Same
# per-object data as the default config (views, grasps, trials), five times the objects; only
# stand-off 0 (Table 5's) is trained. 3 folds x 1 training seed cost what one split x 3
# seeds did.
seed: 0
sources:
  random_urdfs: 111
  named: [duck, teddy, bunny, mug, torus, soccerball, lego, concave_box, shape_sorter]
  bottles: 40
split:
  folds: 3
training:
  methods: null  # every installed method (config.yaml trains five)
  seeds: [0]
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
