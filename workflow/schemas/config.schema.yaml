$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  topgrasp configuration. Every key has a default here; config/*.yaml only sets what differs.
  Unknown keys are errors (additionalProperties false), so a typo fails before any job runs.
type: object
additionalProperties: false
properties:
  seed:
    type: integer
    minimum: 0
    default: 0
    description: Master seed; every object derives its own seed from it and its name.
  mesh_dir:
    type: ["string", "null"]
    default: null
    description: >
      A folder of OBJ/STL/PLY/OFF meshes. When set, only these meshes are used (sources are
      ignored); groups come from an optional groups.csv (columns file,group), else by size.
  sources:
    type: object
    additionalProperties: false
    default: {}
    description: Built-in object sources, used when mesh_dir is not set.
    properties:
      random_urdfs:
        type: integer
        minimum: 0
        default: 6
        description: How many objects to pick (by seed) from pybullet_data/random_urdfs.
      named:
        type: array
        items: {type: string}
        default: [duck, teddy, bunny, mug, torus, soccerball]
        description: pybullet_data's named objects (see topgrasp.sources.NAMED_OBJECTS).
      bottles:
        type: integer
        minimum: 0
        default: 4
        description: How many procedural bottles to generate (the bottles group).
  size_range:
    type: object
    additionalProperties: false
    default: {}
    description: >
      Largest extent in metres [min, max] of each group; objects are scaled into their group's
      range (bottles by height).
    properties:
      bottles: {$ref: "#/$defs/range", default: [0.15, 0.30]}
      small: {$ref: "#/$defs/range", default: [0.04, 0.08]}
      medium: {$ref: "#/$defs/range", default: [0.08, 0.15]}
      large: {$ref: "#/$defs/range", default: [0.15, 0.30]}
  mesh:
    type: object
    additionalProperties: false
    default: {}
    description: Mesh preprocessing and the object's physical properties.
    properties:
      density: {type: number, exclusiveMinimum: 0, default: 300.0,
                description: "kg/m^3; mass = density x volume (convex hull volume for open meshes)"}
      min_mass: {type: number, exclusiveMinimum: 0, default: 0.05, description: Mass floor in kg.}
      max_mass: {type: number, exclusiveMinimum: 0, default: 2.0, description: Mass ceiling in kg.}
      friction: {type: number, minimum: 0, default: 0.8, description: Lateral friction coefficient.}
      max_faces: {type: integer, minimum: 100, default: 100000,
                  description: Meshes with more faces are decimated to this many.}
      vhacd_resolution: {type: integer, minimum: 10000, default: 50000,
                         description: Voxel resolution of V-HACD convex decomposition.}
      min_thickness_ratio: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.01,
                            description: "A mesh whose smallest extent is below this share of its largest is rejected as flat."}
  views:
    type: object
    additionalProperties: false
    default: {}
    description: Viewpoints on a sphere around the object centroid.
    properties:
      count: {type: integer, minimum: 1, default: 16, description: Number of viewpoints (Fibonacci sphere).}
      radius: {type: number, exclusiveMinimum: 0, default: 0.6, description: Camera distance in metres.}
  camera:
    type: object
    additionalProperties: false
    default: {}
    description: Pinhole depth camera (default like a 640x480 structured-light sensor).
    properties:
      width: {type: integer, minimum: 1, default: 640}
      height: {type: integer, minimum: 1, default: 480}
      fx: {type: number, exclusiveMinimum: 0, default: 525.0}
      fy: {type: number, exclusiveMinimum: 0, default: 525.0}
      cx: {type: number, default: 319.5}
      cy: {type: number, default: 239.5}
  noise:
    type: object
    default: {}
    description: Sensor noise model (docs/views.md).
  grasps:
    type: object
    additionalProperties: false
    default: {}
    description: Grasp hypotheses per object.
    properties:
      contact_points: {type: integer, minimum: 1, default: 32, description: Contact points per object.}
      rolls: {type: integer, minimum: 1, default: 4, description: Wrist rolls spread over 180 degrees.}
      standoff: {type: number, exclusiveMinimum: 0, default: 0.02,
                 description: The second stand-off in metres (the first is 0).}
      oversample: {type: integer, minimum: 1, default: 20,
                   description: Dense samples per contact point before farthest-point thinning.}
  gripper:
    type: object
    default: {}
    description: The parallel-jaw hand (topgrasp/data/gripper.urdf).
  simulation:
    type: object
    default: {}
    description: Grasp trials in pybullet.
$defs:
  range:
    type: array
    items: {type: number, exclusiveMinimum: 0}
    minItems: 2
    maxItems: 2
