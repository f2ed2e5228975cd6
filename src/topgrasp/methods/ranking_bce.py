"""`ranking_bce`: Eq. 7 plus `ranking_bce.weight` × the CNN baseline's cross-entropy on the
labels of each mini-batch (topgrasp.optimization.train_eq7): the classifier's term keeps every
positive learned, easy ones included, while Eq. 7 orders each set's top. Budget, sampler and
network are OURS' (`ranking`, `cnn`)."""

from topgrasp.methods import Method
from topgrasp.methods.cnn import KIND
from topgrasp.methods.ranking import eq7_fit

SETTINGS = {
    "description": "Eq. 7 with a classification term (the ranking_bce method).",
    "properties": {
        "weight": {
            "type": "number", "minimum": 0, "default": 1.0,
            "description": "The cross-entropy's weight beside Eq. 7, both summed per "
                           "hypothesis of the batch; 1, fixed before any run (not tuned)."},
    },
}


METHOD = Method(name="ranking_bce", label="OURS + BCE", config=("cnn", "ranking"),
                fit=eq7_fit(lambda training: {"bce_weight": training["ranking_bce"]["weight"]}),
                kind=KIND, settings=SETTINGS)
