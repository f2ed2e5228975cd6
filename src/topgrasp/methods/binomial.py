"""`binomial`: the paper's CNN trained on the trials instead of the thresholded label: the
binomial likelihood of each hypothesis's successes out of its valid trials, a logistic model of
the grasp's quality q (topgrasp.optimization.train_classifier with `trials`), with the CNN
baseline's budget and network (`classifier`, `cnn`). Its training input carries the trial
counts (`reads_trials`): a 4-of-5 grasp is no longer as bad as a 0-of-5 one."""

import math

from topgrasp.methods import Method
from topgrasp.methods.cnn import KIND, new_network, steps


def fit(data, training: dict, seed: int, device, log=None):
    from topgrasp.optimization import train_classifier

    net, settings = new_network(data, training, seed), training["classifier"]
    history = train_classifier(
        net, data.x, data.y, steps=steps(settings, len(data)),
        batch_size=settings["batch_size"], lr=settings["lr"],
        weight_decay=settings["weight_decay"], seed=seed, device=device, log=log,
        trials=data.trials())
    return net, history


# Its score is the logit of q: a label's cut (labels.threshold, 0.9 by default) is where q
# crosses it. Only the protocols table reads this; every result's τ is cross-validated.
METHOD = Method(name="binomial", label="CNN (binomial)", config=("cnn", "classifier"), fit=fit,
                kind=KIND, natural_threshold=math.log(0.9 / 0.1), reads_trials=True)
