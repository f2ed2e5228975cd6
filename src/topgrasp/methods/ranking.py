"""`ranking` (OURS in Table 5): the paper's CNN trained with the top-1 ranking loss, Eq. 7, on
mini-batches drawn by the sampler of Sec. V-B (topgrasp.top1, topgrasp.optimization); the
config's `ranking.sampler` can swap in the paper's comparisons (dense Eq. 6, naive sets)."""

from topgrasp.methods import Method
from topgrasp.methods.cnn import KIND, new_network, steps


def budget(settings: dict, hypotheses: int) -> dict:
    """The training options of a `ranking` config block (shared with `topn`) for a model
    trained on `hypotheses` rows: its steps (cnn.steps; a dense step is a whole pass), and
    Eq. 8's rate b, in steps, or from `rate_passes`: b = rate_passes · N / n, so that
    staleness grows by e once per that many passes over the data whatever its size N."""
    options = {key: settings[key] for key in ("batch_size", "lr", "weight_decay", "offset")}
    per_step = hypotheses if settings["sampler"] == "dense" else settings["batch_size"]
    options["steps"] = steps(settings, hypotheses, per_step)
    options["rate"] = settings["rate"] if settings["rate_passes"] is None else (
        settings["rate_passes"] * hypotheses / settings["batch_size"])
    return options


def eq7_fit(options):
    """The `fit` of a method that trains Eq. 7 with the paper's sampler and OURS' budget (the
    `ranking` block), plus `options(training)`: train_eq7's further keyword arguments."""

    def fit(data, training: dict, seed: int, device, log=None):
        from topgrasp.optimization import train_eq7

        net = new_network(data, training, seed)
        history = train_eq7(net, data.x, data.set_id, data.y, seed=seed, device=device,
                            log=log, **options(training),
                            **budget(training["ranking"], len(data)))
        return net, history

    return fit


def fit(data, training: dict, seed: int, device, log=None):
    from topgrasp.optimization import train_ranking

    net, settings = new_network(data, training, seed), training["ranking"]
    history = train_ranking(net, data.x, data.set_id, data.y, sampler=settings["sampler"],
                            seed=seed, device=device, log=log, **budget(settings, len(data)))
    return net, history


METHOD = Method(name="ranking", label="OURS", config=("cnn", "ranking"), fit=fit, kind=KIND)
