"""`ranking_bce`: Eq. 7 plus `ranking_bce.weight` × the CNN baseline's cross-entropy on the
labels of each mini-batch (topgrasp.optimization.train_eq7): the classifier's term keeps every
positive learned, easy ones included, while Eq. 7 orders each set's top. Budget, sampler and
network are OURS' (`ranking`, `cnn`)."""

from topgrasp.methods import Method
from topgrasp.methods.cnn import KIND, new_network
from topgrasp.methods.ranking import budget

SETTINGS = {
    "description": "Eq. 7 with a classification term (the ranking_bce method).",
    "properties": {
        "weight": {
            "type": "number", "minimum": 0, "default": 1.0,
            "description": "The cross-entropy's weight beside Eq. 7, both summed per "
                           "hypothesis of the batch; 1, fixed before any run (not tuned)."},
    },
}


def fit(data, training: dict, seed: int, device, log=None):
    from topgrasp.optimization import train_eq7

    net = new_network(data, training, seed)
    history = train_eq7(net, data.x, data.set_id, data.y,
                        bce_weight=training["ranking_bce"]["weight"], seed=seed, device=device,
                        log=log, **budget(training["ranking"], len(data)))
    return net, history


METHOD = Method(name="ranking_bce", label="OURS + BCE", config=("cnn", "ranking"), fit=fit,
                kind=KIND, settings=SETTINGS)
