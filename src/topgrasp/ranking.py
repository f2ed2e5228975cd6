"""Top-1 ranking for hypothesis sets (paper Sec. IV-V), its baselines and training loops.

Data: hypotheses are rows; `x` (N, 3, H, W) float16 or float32 (a memmap is fine), `set_id`
(N,) ints (the hypotheses of one set share an id; rows of a set need not be contiguous) and
`y` (N,) in {+1, -1}. Index kinds: I+ sets have only positives, I- sets at least one
negative, I+- sets both (an I+- set is also in I-).

Read top to bottom:
1. the squared hinge l(v) and segment maxima over sets (vectorized, ties: lowest row index);
2. `eq7_loss`: Eq. 7 on a mini-batch, with margins t+ and t- from the last known predictions;
3. `TopRankSampler`: those last known predictions, per-set maxima, each hypothesis' Eq. 7
   error and the staleness term of Eq. 8 -> the distribution the next mini-batch is drawn from;
4. the comparisons: `eq6_dense_loss` (exact maxima from a full pass) and `naive_set_batches`;
5. training loops (`train_classifier`, `train_ranking`) and `predict`;
6. `synthetic_sets`: small sets with a known answer (paper Fig. 1a, 2) for tests and benchmarks.

Conventions used throughout:
- Losses return the *sum* over the hypotheses they are given (the paper's objective is a sum);
  the training loops divide by the number of hypotheses evaluated in the step (mean).
- Ties between equal maxima go to the lowest row index, in the sampler, the losses and
  `topgrasp.evaluate.top1_accuracy` alike, so "the current best positive" is one hypothesis.
- Margins t+ and t- are constants in the gradient (the paper fixes the other side's maximum).
"""

import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as nnf
from tqdm import tqdm

from topgrasp.models import pick_device

EVAL_CHUNK = 1024  # hypotheses per forward pass where a whole pass over the data is needed


# ---------------------------------------------------------------------------------------------
# 1. The squared hinge and segment maxima
# ---------------------------------------------------------------------------------------------


def squared_hinge(v):
    """l(v) = ½·max(0, v)² (Eq. 3), for torch tensors and numpy arrays alike."""
    if isinstance(v, torch.Tensor):
        return 0.5 * torch.clamp(v, min=0) ** 2
    return 0.5 * np.maximum(v, 0) ** 2


class SetIndex:
    """Rows grouped by set, to gather the members of some sets and reduce over each set.

    Sets are renumbered 0..S-1 in order of their ids (`ids[k]` is set k's id, `of_row[r]`
    row r's set); `order` lists the rows set by set, ascending row index within a set, and
    set k owns order[start[k]:start[k] + size[k]]."""

    def __init__(self, set_id):
        self.ids, self.of_row = np.unique(np.asarray(set_id), return_inverse=True)
        self.of_row = self.of_row.astype(np.int64)
        self.n_sets = len(self.ids)
        self.order = np.argsort(self.of_row, kind="stable")
        self.size = np.bincount(self.of_row, minlength=self.n_sets)
        self.start = np.cumsum(self.size) - self.size

    def members(self, sets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows of `sets` (renumbered ids, no repeats), set after set, and where each set begins."""
        size = self.size[sets]
        offsets = np.cumsum(size) - size
        within = np.arange(size.sum()) - np.repeat(offsets, size)
        return self.order[np.repeat(self.start[sets], size) + within], offsets


def segment_max(values: np.ndarray, rows: np.ndarray,
                offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per segment of `values` (segments begin at `offsets`): the maximum and its row.

    `rows` names the row of each value, ascending within a segment; a tie goes to the lowest
    row. Values of -inf do not count: a segment without finite values gets (-inf, -1)."""
    best = np.maximum.reduceat(values, offsets)
    sizes = np.diff(np.append(offsets, len(values)))
    is_max = (values == np.repeat(best, sizes)) & np.isfinite(values)
    none = np.iinfo(np.int64).max
    arg = np.minimum.reduceat(np.where(is_max, rows, none), offsets)
    return best, np.where(arg == none, -1, arg)


# ---------------------------------------------------------------------------------------------
# 2. Eq. 7: the relaxed top-1 ranking loss on a mini-batch
# ---------------------------------------------------------------------------------------------


@dataclass
class Eq7Terms:
    """Which Eq. 7 terms hypotheses carry (masks) and their sets' margins, for rows `idx`."""

    pair_pos: np.ndarray  # l(t+ - F): the best positive of an I+- set
    calib_pos: np.ndarray  # l(1 - F): the best positive of any set with a positive (I+-, I+)
    pair_neg: np.ndarray  # l(t- + F): the best negative of an I+- set
    calib_neg: np.ndarray  # l(1 + F): every negative (all of I-, I+- included)
    t_plus: np.ndarray  # 1 + max F over the set's negatives (0 where the set has none)
    t_minus: np.ndarray  # 1 - max F over the set's positives (0 where the set has none)


def eq7_terms(idx: np.ndarray, state: "TopRankSampler") -> Eq7Terms:
    """The Eq. 7 terms of rows `idx` under the state's current estimates of the set maxima."""
    s = state.sets.of_row[idx]
    best_pos = state.best_pos[s] == idx  # best_pos holds a positive's row, or -1
    best_neg = state.best_neg[s] == idx
    has_pos, has_neg = state.best_pos[s] >= 0, state.best_neg[s] >= 0
    return Eq7Terms(
        pair_pos=best_pos & has_neg,
        calib_pos=best_pos,
        pair_neg=best_neg & has_pos,
        calib_neg=state.y[idx] < 0,
        t_plus=np.where(has_neg, 1 + state.max_neg[s], 0.0),
        t_minus=np.where(has_pos, 1 - state.max_pos[s], 0.0),
    )


def eq7_per_hypothesis(scores, terms: Eq7Terms):
    """Each hypothesis' Eq. 7 loss given its score; numpy in, numpy out, or torch likewise.

    A mask of 0 multiplies a finite hinge, so hypotheses that carry no term get exactly zero
    loss and zero gradient."""
    if isinstance(scores, torch.Tensor):
        def as_t(a):
            return torch.as_tensor(a, dtype=scores.dtype, device=scores.device)
    else:
        def as_t(a):
            return np.asarray(a, dtype=np.float64)
    return (as_t(terms.pair_pos) * squared_hinge(as_t(terms.t_plus) - scores)
            + as_t(terms.calib_pos) * squared_hinge(1 - scores)
            + as_t(terms.pair_neg) * squared_hinge(as_t(terms.t_minus) + scores)
            + as_t(terms.calib_neg) * squared_hinge(1 + scores))


def eq7_loss(scores: torch.Tensor, idx: np.ndarray, state: "TopRankSampler") -> torch.Tensor:
    """Eq. 7 summed over the mini-batch rows `idx`, whose fresh scores F are `scores`.

    Which hypothesis is a set's best positive or negative, and the margins
    t+ = 1 + max F(negatives), t- = 1 - max F(positives), come from the state's *last known*
    predictions (not from this pass); ties go to the lowest row index. Per hypothesis:
    - best positive of an I+- set: l(t+ - F) + l(1 - F); of an I+ set: l(1 - F);
    - other positives: nothing (the ranking lets them be, paper Fig. 2);
    - every negative (every set with a negative is in I-): l(1 + F); the best negative of an
      I+- set also gets l(t- + F), since I+- sets belong to I- as well.
    The sum over a whole data set with exact estimates has Eq. 6's gradient; its value counts
    Eq. 6's pair term l(1 - (F+ - F-)) twice, once as l(t+ - F+) and once as l(t- + F-)."""
    return eq7_per_hypothesis(scores, eq7_terms(np.asarray(idx), state)).sum()


# ---------------------------------------------------------------------------------------------
# 3. The sampler of Sec. V-B: loss-based error plus staleness (Eq. 8)
# ---------------------------------------------------------------------------------------------


class TopRankSampler:
    """Holds what Eq. 7 needs between steps and draws each mini-batch (paper Sec. V-B, Fig. 3).

    Per hypothesis: `pred` its last known prediction F (initially 0), `last_update` u the
    iteration of that prediction (initially 0), `count` how often it was updated and `error`
    its Eq. 7 loss under the current estimates. Per set (renumbered, see `sets`): `max_pos`,
    `best_pos`, `max_neg`, `best_neg` (-inf and -1 where the set has none).

    A hypothesis is drawn with probability ∝ error + exp(-o + (c - u) / b), c the iteration of
    the last update (Eq. 8 with offset o and rate b), without replacement over all hypotheses
    of all sets. `count_history` holds (iteration, min count, max count) after each update, the
    two curves of the paper's Fig. 6."""

    def __init__(self, set_id, y, batch_size: int = 64, offset: float = 5.0, rate: float = 50.0,
                 seed: int = 0):
        self.y = np.asarray(y).astype(np.int8)
        self.sets = SetIndex(set_id)
        self.batch_size, self.offset, self.rate = batch_size, offset, rate
        self.rng = np.random.default_rng(seed)
        n, s = len(self.y), self.sets.n_sets
        self.pred = np.zeros(n)
        self.last_update = np.zeros(n, dtype=np.int64)
        self.count = np.zeros(n, dtype=np.int64)
        self.error = np.zeros(n)
        self.max_pos, self.max_neg = np.full(s, -np.inf), np.full(s, -np.inf)
        self.best_pos, self.best_neg = np.full(s, -1), np.full(s, -1)
        self.iteration = 0
        self.count_history: list[tuple[int, int, int]] = []
        self._refresh(np.arange(s))

    def update(self, idx, scores, iteration: int) -> None:
        """Store the batch's predictions, made at `iteration`, and refresh the sets they touch."""
        idx = np.asarray(idx)
        if isinstance(scores, torch.Tensor):
            scores = scores.detach().to("cpu", torch.float64).numpy()
        self.pred[idx] = scores
        self.last_update[idx] = iteration
        self.count[idx] += 1  # idx has no repeats: sample() draws without replacement
        self.iteration = iteration
        self._refresh(np.unique(self.sets.of_row[idx]))
        self.count_history.append((iteration, int(self.count.min()), int(self.count.max())))

    def _refresh(self, sets: np.ndarray) -> None:
        """Recompute the maxima of `sets`, then the Eq. 7 error of all their hypotheses.

        A new prediction can change its set's maxima and so every member's margin: the whole
        set is recomputed, other sets keep their values."""
        rows, offsets = self.sets.members(sets)
        positive = self.y[rows] > 0
        pred = self.pred[rows]
        self.max_pos[sets], self.best_pos[sets] = segment_max(
            np.where(positive, pred, -np.inf), rows, offsets)
        self.max_neg[sets], self.best_neg[sets] = segment_max(
            np.where(positive, -np.inf, pred), rows, offsets)
        self.error[rows] = eq7_per_hypothesis(pred, eq7_terms(rows, self))

    def log_staleness(self) -> np.ndarray:
        """log e(c, u; o, b) = -o + (c - u) / b for every hypothesis (Eq. 8)."""
        return -self.offset + (self.iteration - self.last_update) / self.rate

    def weights(self) -> np.ndarray:
        """error + e(c, u), scaled by a common factor so that nothing overflows.

        e grows without bound for a hypothesis left alone; dividing both terms by
        exp(max log-term) keeps the largest weight at about 1 (tiny ones may round to 0)."""
        log_e = self.log_staleness()
        top_error = self.error.max()
        shift = max(log_e.max(), np.log(top_error) if top_error > 0 else -np.inf)
        return self.error * np.exp(-shift) + np.exp(log_e - shift)

    def probabilities(self) -> np.ndarray:
        w = self.weights()
        return w / w.sum()

    def sample(self) -> np.ndarray:
        """The next mini-batch: n rows drawn without replacement ∝ weights, sorted ascending.

        Exponential race (Efraimidis-Spirakis; what torch.multinomial does without replacement):
        the n largest w / E, E ~ Exp(1) i.i.d., are distributed like n successive draws without
        replacement, as Generator.choice(p=..., replace=False) draws them, in one O(N) pass."""
        n = min(self.batch_size, len(self.y))
        keys = self.weights() / self.rng.standard_exponential(len(self.y))
        return np.sort(np.argpartition(-keys, n - 1)[:n])


# ---------------------------------------------------------------------------------------------
# 4. Comparisons: dense Eq. 6 and the naive set sampler (Sec. V)
# ---------------------------------------------------------------------------------------------


def _segment_argmax_torch(values: torch.Tensor, seg: torch.Tensor, n_sets: int,
                          mask: torch.Tensor) -> torch.Tensor:
    """Row of each set's maximum among rows where `mask`; lowest row on ties; len(values)
    where the set has no such row. No gradient (indices only)."""
    with torch.no_grad():
        v = torch.where(mask, values, torch.full_like(values, -torch.inf))
        best = torch.full((n_sets,), -torch.inf, dtype=v.dtype, device=v.device)
        best = best.scatter_reduce(0, seg, v, "amax")
        rows = torch.arange(len(values), device=values.device)
        candidate = torch.where(mask & (v == best[seg]), rows, len(values))
        arg = torch.full((n_sets,), len(values), device=values.device)
        return arg.scatter_reduce(0, seg, candidate, "amin")


def eq6_dense_loss(scores_all: torch.Tensor, set_id, y) -> torch.Tensor:
    """Eq. 6 summed over the sets present, with maxima taken over the given scores.

    Given a full pass (all hypotheses) the maxima are exact; given a mini-batch (the naive
    sampler) they are maxima within the batch. Per set: I+- gets l(1 - (max F+ - max F-)) +
    l(1 - max F+), I+ gets l(1 - max F+), and every negative of I- gets l(1 + F). The maxima
    are located without gradient (ties: lowest row) and their scores gathered, so the
    gradient reaches one best positive and one best negative per set."""
    device = scores_all.device
    ids = torch.as_tensor(np.asarray(set_id), device=device)
    positive = torch.as_tensor(np.asarray(y), device=device) > 0
    _, seg = torch.unique(ids, return_inverse=True)
    n_sets, n = int(seg.max()) + 1, len(scores_all)
    best_pos = _segment_argmax_torch(scores_all, seg, n_sets, positive)
    best_neg = _segment_argmax_torch(scores_all, seg, n_sets, ~positive)
    has_pos, has_neg = best_pos < n, best_neg < n
    f_pos = scores_all[best_pos.clamp(max=n - 1)]  # arbitrary finite where has_pos is False
    f_neg = scores_all[best_neg.clamp(max=n - 1)]
    pair = (has_pos & has_neg) * squared_hinge(1 - (f_pos - f_neg))
    calibrate = has_pos * squared_hinge(1 - f_pos)
    negatives = (~positive) * squared_hinge(1 + scores_all)
    return pair.sum() + calibrate.sum() + negatives.sum()


def naive_set_batches(set_id, y, batch_size: int,
                      rng: np.random.Generator) -> Iterator[np.ndarray]:
    """Mini-batches of the naive sampler (Sec. V), forever; each sorted by row.

    Draw a set uniformly at random (sets already in the batch are drawn again); add all its
    positives and a random subset of its negatives, as many as fit (all of them if there is
    room). Continue until the batch is full. A set whose positives do not fit into the room
    left closes the batch and opens the next one; a set with more positives than `batch_size`
    makes a batch of its positives alone, larger than `batch_size` (the paper: the positives
    put a lower bound on the batch size)."""
    sets = SetIndex(set_id)
    positive = np.asarray(y) > 0
    rows = np.split(sets.order, sets.start[1:])  # one array per set (built once)
    pos = [r[positive[r]] for r in rows]
    neg = [r[~positive[r]] for r in rows]
    carried = None
    while True:
        batch, chosen = [], set()
        while sum(map(len, batch)) < batch_size:
            k = carried if carried is not None else int(rng.integers(sets.n_sets))
            carried = None
            if k in chosen:
                continue
            room = batch_size - sum(map(len, batch))
            if batch and len(pos[k]) > room:
                carried = k
                break
            take = min(len(neg[k]), max(room - len(pos[k]), 0))
            batch += [pos[k], rng.choice(neg[k], size=take, replace=False)]
            chosen.add(k)
            if len(chosen) == sets.n_sets:
                break
        yield np.sort(np.concatenate(batch).astype(np.int64))


# ---------------------------------------------------------------------------------------------
# 5. Training loops, prediction and top-1 accuracy
# ---------------------------------------------------------------------------------------------


def _setup(model: torch.nn.Module, seed: int, device) -> torch.device:
    """Seed torch, prefer deterministic kernels, move the model; returns the device."""
    device = pick_device(device) if isinstance(device, str) else device
    torch.manual_seed(seed)
    if device.type == "cuda":  # CPU kernels are deterministic already; asking costs 1.5 s
        torch.use_deterministic_algorithms(True, warn_only=True)  # CUDA lacks a few of them
    model.to(device).train()
    return device


def _batch(x, idx: np.ndarray, device: torch.device) -> torch.Tensor:
    """Rows `idx` of x (float16 or float32, memmap or not) as float32 on `device`."""
    return torch.from_numpy(np.asarray(x[idx], dtype=np.float32)).to(device)


def _report(log: Callable | None, log_every: int, step: int, history: dict) -> None:
    if log is not None and step % log_every == 0:
        log(step, {key: values[-1] for key, values in history.items()})


def _steps(steps: int, name: str):
    """Steps 1..steps, with a progress bar in the job's log (stderr), at most every 10 s."""
    return tqdm(range(1, steps + 1), desc=name, unit="step", file=sys.stderr, mininterval=10)


def train_classifier(model: torch.nn.Module, x, y, steps: int, batch_size: int = 64,
                     lr: float = 1e-3, weight_decay: float = 1e-4, seed: int = 0,
                     device="cpu", log: Callable | None = None, log_every: int = 10) -> dict:
    """The CNN baseline: BCE with logits on targets (y + 1) / 2, uniform mini-batches (a fresh
    seeded permutation of all hypotheses per epoch), Adam. Returns {"loss": [per step]}."""
    device = _setup(model, seed, device)
    rng = np.random.default_rng(seed)
    optimizer = torch.optim.Adam(model.parameters(), lr=lr, weight_decay=weight_decay)
    target = torch.as_tensor((np.asarray(y) + 1) / 2, dtype=torch.float32)
    n, queue = len(target), np.array([], dtype=np.int64)
    history = {"loss": []}
    for step in _steps(steps, "cnn"):
        if len(queue) < min(batch_size, n):
            queue = np.concatenate([queue, rng.permutation(n)])
        idx, queue = np.sort(queue[:batch_size]), queue[batch_size:]
        logits = model(_batch(x, idx, device))
        loss = nnf.binary_cross_entropy_with_logits(logits, target[idx].to(device))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        history["loss"].append(loss.item())
        _report(log, log_every, step, history)
    return history


def _dense_eq6_backward(model: torch.nn.Module, x, set_id, y, device: torch.device) -> float:
    """Gradient of Eq. 6 over all hypotheses (exact maxima), mean per hypothesis; returns it.

    Two passes keep memory at one chunk: scores of everything without a graph, the loss's
    gradient with respect to those scores, then forward and backward again, chunk by chunk,
    for the rows whose gradient is non-zero (the others add nothing). Same gradient as one big
    pass up to rounding."""
    n = len(y)
    with torch.no_grad():
        scores = torch.cat([model(_batch(x, np.arange(i, min(i + EVAL_CHUNK, n)), device))
                            for i in range(0, n, EVAL_CHUNK)])
    scores.requires_grad_(True)
    loss = eq6_dense_loss(scores, set_id, y) / n
    loss.backward()
    grad = scores.grad
    rows = torch.nonzero(grad).squeeze(1).cpu().numpy()
    for i in range(0, len(rows), EVAL_CHUNK):
        chunk = rows[i:i + EVAL_CHUNK]
        model(_batch(x, chunk, device)).backward(grad[torch.as_tensor(chunk, device=device)])
    return loss.item()


def train_ranking(model: torch.nn.Module, x, set_id, y, steps: int, batch_size: int = 64,
                  lr: float = 1e-3, weight_decay: float = 1e-4, offset: float = 5.0,
                  rate: float = 50.0, seed: int = 0, device="cpu", sampler: str = "paper",
                  log: Callable | None = None, log_every: int = 10) -> dict:
    """The ranking CNN: Adam on one of three objectives, `steps` optimizer steps.

    - "paper": Eq. 7 on mini-batches of `batch_size` drawn by `TopRankSampler` (offset o,
      rate b of Eq. 8); history also has "min_updates", "max_updates" (Fig. 6) per step;
    - "dense": Eq. 6 on all hypotheses every step, exact maxima (`batch_size` unused);
    - "naive": Eq. 6 on `naive_set_batches`, maxima within the batch.
    The loss is the mean per hypothesis evaluated in the step. `log(step, metrics)` is called
    every `log_every` steps with the latest entry of each history list."""
    device = _setup(model, seed, device)
    optimizer = torch.optim.Adam(model.parameters(), lr=lr, weight_decay=weight_decay)
    history = {"loss": []}
    if sampler == "paper":
        state = TopRankSampler(set_id, y, batch_size, offset, rate, seed)
        history.update(min_updates=[], max_updates=[])
    elif sampler == "naive":
        batches = naive_set_batches(set_id, y, batch_size, np.random.default_rng(seed))
    elif sampler != "dense":
        raise ValueError(f"unknown sampler {sampler!r}: paper, dense or naive")
    set_id, y = np.asarray(set_id), np.asarray(y)

    for step in _steps(steps, f"ranking ({sampler})"):
        optimizer.zero_grad()
        if sampler == "dense":
            loss = _dense_eq6_backward(model, x, set_id, y, device)
        else:
            idx = state.sample() if sampler == "paper" else next(batches)
            scores = model(_batch(x, idx, device))
            if sampler == "paper":
                total = eq7_loss(scores, idx, state)
            else:
                total = eq6_dense_loss(scores, set_id[idx], y[idx])
            (total / len(idx)).backward()
            loss = total.item() / len(idx)
        optimizer.step()
        history["loss"].append(loss)
        if sampler == "paper":
            # Feed back this step's predictions (made before the step), as in Fig. 3.
            state.update(idx, scores, step)
            history["min_updates"].append(state.count_history[-1][1])
            history["max_updates"].append(state.count_history[-1][2])
        _report(log, log_every, step, history)
    return history


def predict(model: torch.nn.Module, x, device="cpu", batch_size: int = EVAL_CHUNK) -> np.ndarray:
    """Raw scores F of every row of x, as float32 (for the classifier: logits, so threshold 0
    is probability 0.5)."""
    device = pick_device(device) if isinstance(device, str) else device
    was_training = model.training
    model.to(device).eval()
    with torch.no_grad():
        out = [model(_batch(x, np.arange(i, min(i + batch_size, len(x))), device)).cpu()
               for i in range(0, len(x), batch_size)]
    model.train(was_training)
    return torch.cat(out).numpy().astype(np.float32) if out else np.zeros(0, np.float32)


# ---------------------------------------------------------------------------------------------
# 6. Synthetic sets with a known answer (paper Fig. 1a and 2)
# ---------------------------------------------------------------------------------------------


def synthetic_sets(n_sets: int, per_set: int, size: int = 8, confusable: int = 3,
                   cross_noise: float = 0.0,
                   seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hypothesis sets where top-1 ranking is easy and classification is not.

    Three kinds of sets, by set id modulo 3 (every set but kind 1 has an *easy* positive, a
    bright cross in channel 0 at a random place, a pattern no negative has, drawn on a clean
    channel or, with `cross_noise` up to 1, on that share of the plain negatives' noise):
    - 0 (I+-): the easy positive, `confusable` positives showing a confusable image, negatives;
    - 1 (I-, negatives only): one negative showing a confusable image, plain negatives;
    - 2 (I+-): the easy positive and plain negatives.
    Confusable images are two fixed images (the same in every call, whatever the seed), so
    identical pixels carry both labels, positive in confusable / (confusable + 1) of their
    occurrences. Plain negatives are noise with a bar in channel 2. Rows are shuffled, so the
    rows of a set are not contiguous.

    A classifier scores confusable images near that share (0.75 by default), above the 0.5
    threshold, so it calls the top-1 of every kind-1 set positive (paper Fig. 1a); a ranking
    model may leave the confusable positives low (paper Fig. 2), since every set with a
    positive has an easy one, and can be right in every set. Kind 2 lets easy positives be
    the best of their set from the start. Returns x (N, 3, size, size) float32, set_id (N,),
    y (N,) with N = n_sets · per_set."""
    if per_set < confusable + 2:
        raise ValueError("per_set must hold the easy positive, the confusables and a negative")
    rng = np.random.default_rng(seed)
    fixed = np.random.default_rng(12345)  # confusable images: the same in train and test
    pool = fixed.uniform(0.0, 1.0, size=(2, 3, size, size)).astype(np.float32)
    pool[:, 1, size // 4:size // 2, size // 4:size // 2] = 1.0

    n = n_sets * per_set
    x = rng.uniform(0.0, 0.4, size=(n, 3, size, size)).astype(np.float32)  # plain negatives
    x[np.arange(n), 2, rng.integers(0, size, size=n), :] = 1.0
    set_id = np.repeat(np.arange(n_sets), per_set)
    y = -np.ones(n, dtype=np.int64)
    first = np.arange(n_sets) * per_set  # each set's first row, before the shuffle
    kind = np.arange(n_sets) % 3
    # Easy positives: the first row of kinds 0 and 2, a cross in channel 0.
    easy = first[kind != 1]
    r, c = rng.integers(1, size - 1, size=(2, len(easy)))
    x[easy, 0] *= cross_noise
    x[easy, 0, r, :] = 1.0
    x[easy, 0, :, c] = 1.0
    y[easy] = 1
    # Confusable positives (the next rows of kind 0) and negatives (the first row of kind 1).
    conf_pos = (first[kind == 0][:, None] + 1 + np.arange(confusable)[None, :]).ravel()
    conf_neg = first[kind == 1]
    x[conf_pos] = pool[rng.integers(0, len(pool), size=len(conf_pos))]
    x[conf_neg] = pool[rng.integers(0, len(pool), size=len(conf_neg))]
    y[conf_pos] = 1

    shuffle = rng.permutation(n)
    return x[shuffle], set_id[shuffle], y[shuffle]
