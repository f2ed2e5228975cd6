"""`topn`: the paper's own future work, Eq. 6/7 generalised from the best positive to the n
best: a set's min(n, P)-th highest-scoring positive (P its positives) must beat its best
negative by the margin, with the same calibration terms and the same sampler (Sec. V-B) as
`ranking`, whose settings it shares; `topn.n` in the config. Evaluate it with precision@n."""

from topgrasp.methods import Method
from topgrasp.methods.cnn import KIND, new_network
from topgrasp.methods.ranking import budget


def fit(data, training: dict, seed: int, device, log=None):
    from topgrasp.optimization import train_eq7

    net = new_network(data, training, seed)
    history = train_eq7(net, data.x, data.set_id, data.y, top_n=training["topn"]["n"],
                        seed=seed, device=device, log=log, **budget(training["ranking"], len(data)))
    return net, history


METHOD = Method(name="topn", label="Top-n", config=("cnn", "ranking", "topn"), fit=fit,
                kind=KIND)
