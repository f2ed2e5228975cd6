"""`cnn`: the paper's CNN baseline (topgrasp.networks.GraspCNN) trained for classification with
binary cross-entropy on uniform mini-batches (topgrasp.optimization.train_classifier).

Its ModelKind, shared by every method that trains a GraspCNN: the model file's payload is
torch.save of the state dict, read back with torch.load(weights_only=True), tensors only, so
no code runs on loading; the network is rebuilt from the model info's `cnn` settings."""

import math
from io import BytesIO

from topgrasp.methods import Method, ModelKind


def new_network(data, training: dict, seed: int):
    """A freshly initialised GraspCNN for `data`'s templates; the seed fixes its weights."""
    import torch

    from topgrasp.networks import GraspCNN

    torch.set_num_threads(training["threads"])  # the job's share of the machine
    torch.manual_seed(seed)
    return GraspCNN(size=data.x.shape[-1], **training["cnn"])


def steps(settings: dict, hypotheses: int, per_step: int | None = None) -> int:
    """Optimizer steps of a CNN method's config block for a model trained on `hypotheses`
    rows: `steps`, or, where `epochs` is set, that many passes over the model's own rows
    at `per_step` rows a step (default its batch_size), so that fold models and the final
    model of a job make the same passes whatever their size."""
    if settings.get("epochs") is None:
        return settings["steps"]
    per_step = per_step or settings["batch_size"]
    return max(1, math.ceil(settings["epochs"] * hypotheses / per_step))


def fit(data, training: dict, seed: int, device, log=None):
    from topgrasp.optimization import train_classifier

    net, settings = new_network(data, training, seed), training["classifier"]
    history = train_classifier(
        net, data.x, data.y, steps=steps(settings, len(data)),
        batch_size=settings["batch_size"],
        lr=settings["lr"], weight_decay=settings["weight_decay"], seed=seed, device=device,
        log=log)
    return net, history


def save(model) -> bytes:
    import torch

    # Through memory: torch names the archive's folder after a file's name, which would put
    # a temporary name into the model file's bytes.
    buffer = BytesIO()
    torch.save(model.state_dict(), buffer)
    return buffer.getvalue()


def load(payload: bytes, info: dict):
    import torch

    from topgrasp.networks import GraspCNN

    state = torch.load(BytesIO(payload), map_location="cpu", weights_only=True)
    net = GraspCNN(size=info["template_shape"][-1], **info["settings"]["cnn"])
    net.load_state_dict(state)
    return net.eval()


def score(model, x, device):
    from topgrasp.networks import predict

    return predict(model, x, device)


def log_model(model, example) -> None:
    """The CNN as an exported graph (MLflow's pt2 format, no pickle), traced on `example`
    (one input, 1×3×H×W float32). Requirements are given, not inferred: fast and offline."""
    import mlflow.pytorch
    import torch

    from topgrasp.tracking import retry_locked

    retry_locked(mlflow.pytorch.log_model, model.cpu().eval(), name="model",
                 input_example=example,
                 pip_requirements=[f"torch=={torch.__version__.split('+')[0]}"])


KIND = ModelKind("cnn", save, load, score, log_model)
# Its score is the logit F: 0 is the sigmoid's probability 0.5.
METHOD = Method(name="cnn", label="CNN", config=("cnn", "classifier"), fit=fit, kind=KIND,
                natural_threshold=0.0)
