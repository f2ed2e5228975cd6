"""`listnet`: the paper's CNN trained listwise, with ListNet's top-1 cross-entropy over each
set and Eq. 6's calibration terms, on mini-batches of whole sets (topgrasp.top1,
`listnet_loss`): the most direct modern top-1 surrogate, beside the paper's Eq. 7."""

from topgrasp.methods import Method
from topgrasp.methods.cnn import KIND, new_network, steps


def fit(data, training: dict, seed: int, device, log=None):
    from topgrasp.optimization import train_listnet

    net, settings = new_network(data, training, seed), training["listnet"]
    history = train_listnet(
        net, data.x, data.set_id, data.y, steps=steps(settings, len(data)),
        batch_size=settings["batch_size"], lr=settings["lr"],
        weight_decay=settings["weight_decay"], seed=seed, device=device, log=log)
    return net, history


METHOD = Method(name="listnet", label="ListNet", config=("cnn", "listnet"), fit=fit, kind=KIND)
