"""`ranking` (OURS in Table 5): the paper's CNN trained with the top-1 ranking loss, Eq. 7, on
mini-batches drawn by the sampler of Sec. V-B (topgrasp.ranking, topgrasp.training); the
config's `ranking.sampler` can swap in the paper's comparisons (dense Eq. 6, naive sets)."""

from topgrasp.methods import Method
from topgrasp.methods.cnn import KIND, new_network


def budget(settings: dict) -> dict:
    """The training options of a `ranking` config block (shared with `topn`)."""
    keys = ("steps", "batch_size", "lr", "weight_decay", "offset", "rate")
    return {key: settings[key] for key in keys}


def fit(data, training: dict, seed: int, device, log=None):
    from topgrasp.training import train_ranking

    net, settings = new_network(data, training, seed), training["ranking"]
    history = train_ranking(net, data.x, data.set_id, data.y, sampler=settings["sampler"],
                            seed=seed, device=device, log=log, **budget(settings))
    return net, history


METHOD = Method(name="ranking", label="OURS", config=("cnn", "ranking"), fit=fit, kind=KIND)
