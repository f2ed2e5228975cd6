# Paper scale (hundreds of objects), meant for a cluster: see README, "Scaling up".
seed: 0
sources:
  random_urdfs: 600
  named: [duck, teddy, bunny, mug, torus, soccerball, sphere, cube, concave_box, cylinder,
          prism, shape_sorter, lego, jenga, domino]
  bottles: 100
views:
  count: 32
grasps:
  contact_points: 128
  rolls: 8
simulation:
  trials: 10
# The schema's budget and both stand-offs (config.yaml's demonstration settings undone).
training:
  methods: null  # every installed method (config.yaml trains five)
  standoffs: [0, 1]
  classifier: {epochs: null}
  ranking: {epochs: null}
  listnet: {epochs: null}
execution:
  trials: 10
closed_loop:
  views: 8
