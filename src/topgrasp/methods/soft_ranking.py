"""`soft_ranking`: Eq. 7 with the set's best positive chosen softly. Eq. 6/7 train each set's
current best positive only, so where some positives share a mark the objective locks onto them
(docs/learning.md, the positive control); here every positive of a set carries the best
positive's terms, weighted by the softmax of its last known score over the set's positives
at `soft_ranking.temperature` (topgrasp.top1.TopRankSampler). Budget, sampler and network are
OURS' (`ranking`, `cnn`)."""

from topgrasp.methods import Method
from topgrasp.methods.cnn import KIND, new_network
from topgrasp.methods.ranking import budget

SETTINGS = {
    "description": "The soft choice of a set's best positive (the soft_ranking method).",
    "properties": {
        "temperature": {
            "type": "number", "exclusiveMinimum": 0, "default": 0.5,
            "description": "T of the softmax over a set's positives' scores: a positive T "
                           "below the best gets e^-1 of its weight. 0.5 is half of Eq. 7's "
                           "margin of 1, fixed before any run (not tuned)."},
    },
}


def fit(data, training: dict, seed: int, device, log=None):
    from topgrasp.optimization import train_eq7

    net = new_network(data, training, seed)
    history = train_eq7(net, data.x, data.set_id, data.y,
                        temperature=training["soft_ranking"]["temperature"], seed=seed,
                        device=device, log=log, **budget(training["ranking"], len(data)))
    return net, history


METHOD = Method(name="soft_ranking", label="OURS (soft)", config=("cnn", "ranking"), fit=fit,
                kind=KIND, settings=SETTINGS)
