# The embedded default: a demonstration of every stage on a 2-core laptop (`snakemake -j2 all`;
# its time: docs/benchmarks.md, "The default run"); config/study.yaml is the experiment.
# Every key and its default is in workflow/schemas/config.schema.yaml; set only what differs.
seed: 0
sources:
  random_urdfs: 12
  named: [duck, teddy, bunny, mug, torus, soccerball, lego, concave_box, shape_sorter]
  bottles: 8
# What the demonstration trades against the study (README, "The default config"); a config
# given with --configfile is layered over this file, so study.yaml and paper.yaml set these
# back to the schema's values.
training:
  # The paper's three, the training-free peer and one objective learned from the trials; the
  # study (config/study.yaml) trains every installed method.
  methods: [forest, cnn, ranking, antipodal, binomial]
  standoffs: [0]  # Table 5's stand-off; [0, 1] adds the second one's table
  # A budget that follows the data: each model of a job (the fold models and the final one)
  # gets 10 passes over its own training hypotheses (the schema's 1,500 steps are 27 to 41).
  classifier: {epochs: 10}
  ranking: {epochs: 10}
  listnet: {epochs: 10}
execution:
  trials: 5
closed_loop:
  views: 4
