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
