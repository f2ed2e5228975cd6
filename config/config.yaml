# The embedded default: a meaningful run on a 2-core laptop (`snakemake -j2 all`).
# Every key and its default is in workflow/schemas/config.schema.yaml; set only what differs.
seed: 0
sources:
  random_urdfs: 12
  named: [duck, teddy, bunny, mug, torus, soccerball, lego, concave_box, shape_sorter]
  bottles: 8
