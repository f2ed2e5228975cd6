"""`antipodal`: a training-free grasp planner, the peer a robot user would pick instead of a
learned one (topgrasp.antipodal: contacts in the friction cone, the fingers' swept volume
against the observed cloud, occluded space). It reads the view's cloud, not the templates
(`reads_cloud`), and is fitted to nothing: its model is its settings; its τ is chosen by
cross-validation on the training objects like every other method's.

Model file payload: the settings as JSON."""

import json

import numpy as np

from topgrasp.antipodal import antipodal_scores
from topgrasp.methods import Method, ModelKind

SETTINGS = {
    "description": "The antipodal planner's few parameters (topgrasp.antipodal), written down, "
                   "not fitted; the hand's opening and finger length are the gripper's, the "
                   "friction mesh.friction.",
    "properties": {
        "finger_half_width": {"type": "number", "exclusiveMinimum": 0, "default": 0.01,
                              "description": "Half the fingers' width (m) across the closing "
                                             "axis (the built-in hand's)."},
        "finger_thickness": {"type": "number", "exclusiveMinimum": 0, "default": 0.01,
                             "description": "The fingers' thickness (m) along the closing axis "
                                            "(the built-in hand's)."},
        "min_points": {"type": "integer", "minimum": 1, "default": 5,
                       "description": "Fewest observed points between the jaws for a grasp."},
        "contact_band": {"type": "number", "minimum": 0, "default": 0.003,
                         "description": "Points within this (m) of the outermost along the "
                                        "closing axis make a contact (their mean normal)."},
        "occlusion_weight": {"type": "number", "minimum": 0, "default": 1.0,
                             "description": "Score (rad) lost when all of the open fingers' "
                                            "volume lies in occluded space."},
        "occlusion_samples": {"type": "integer", "minimum": 1, "default": 4,
                              "description": "Samples per axis of each finger's volume."},
    },
}


def fit(data, training: dict, seed: int, device=None, log=None):
    return dict(training["antipodal"]), {}


def score(model: dict, hypotheses, device=None) -> np.ndarray:
    """Scores of `hypotheses` (topgrasp.clouds.CloudHypotheses), view by view."""
    scores = np.zeros(len(hypotheses))
    hand, friction = hypotheses.settings["gripper"], hypotheses.settings["mesh"]["friction"]
    for view, rows in hypotheses.by_view():
        scores[rows] = antipodal_scores(view.points, view.normals, hypotheses.positions[rows],
                                        hypotheses.rotations[rows], hand, friction, model,
                                        camera=(view.pose, view.intrinsics, view.depth))
    return scores


def log_model(model: dict, example) -> None:
    """Nothing trained to log as a framework model: its settings, as an artifact."""
    import mlflow

    from topgrasp.tracking import retry_locked

    retry_locked(mlflow.log_dict, model, "antipodal.json")


KIND = ModelKind("antipodal", lambda model: json.dumps(model, sort_keys=True).encode(),
                 lambda payload, info: json.loads(payload), score, log_model)
METHOD = Method(name="antipodal", label="Antipodal", config=(), fit=fit, kind=KIND,
                settings=SETTINGS, reads_cloud=True)
