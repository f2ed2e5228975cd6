"""The paper's CNN (Kappler et al. 2015, used as baseline and ranking model in Sec. VI-B), and
scoring with it (`predict`).

One network, two objectives: the classification baseline reads the score through a sigmoid
and trains with binary cross-entropy (`BCEWithLogitsLoss`, numerically the same as a sigmoid
layer followed by BCE); the ranking model uses the raw score F(x; w) with the loss of Eq. 7
(`topgrasp.top1`). The architecture is identical, so the objective is the only difference."""

import numpy as np
import torch
from torch import nn

EVAL_CHUNK = 1024  # hypotheses per forward pass where a whole pass over the data is needed


class GraspCNN(nn.Module):
    """conv → ReLU → max-pool → fc → ReLU → fc → ReLU → fc, giving one raw score per template.

    ReLU and max-pooling commute exactly (values and gradients), so the network pools first and
    ReLU runs on a quarter of the values. The convolution runs in channels-last layout, in which
    a CPU training step is faster than in the textbook form (benchmarks/bench_training.py).

    Sizes with the defaults (size=32, channels=3, conv_channels=16, kernel=5, pool=2,
    hidden=(128, 64)):

    | layer       | output         | parameters            |
    |-------------|----------------|-----------------------|
    | input       | 3 × 32 × 32    |                       |
    | conv 5×5    | 16 × 28 × 28   | 3·16·25 + 16 = 1,216  |
    | max-pool 2  | 16 × 14 × 14   |                       |
    | ReLU        | 16 × 14 × 14   |                       |
    | fc          | 128            | 3136·128 + 128        |
    | ReLU, fc    | 64             | 128·64 + 64           |
    | ReLU, fc    | 1              | 64 + 1                |

    The convolution has no padding ("valid"), so the pooled side is (size − kernel + 1) // pool;
    about 411k parameters in all. `forward` returns F of shape (B,); `probability` is the
    classification baseline's output, sigmoid(F)."""

    def __init__(self, size: int = 32, channels: int = 3, conv_channels: int = 16,
                 kernel: int = 5, pool: int = 2, hidden: tuple[int, int] = (128, 64)):
        super().__init__()
        side = (size - kernel + 1) // pool
        if side < 1:
            raise ValueError(f"templates of side {size} are too small for kernel {kernel} "
                             f"and pooling {pool}")
        self.features = nn.Sequential(
            nn.Conv2d(channels, conv_channels, kernel),
            nn.MaxPool2d(pool),
            nn.ReLU(),
            nn.Flatten(),  # in (channel, row, column) order whatever the memory layout
        )
        self.head = nn.Sequential(
            nn.Linear(conv_channels * side * side, hidden[0]),
            nn.ReLU(),
            nn.Linear(hidden[0], hidden[1]),
            nn.ReLU(),
            nn.Linear(hidden[1], 1),
        )

        self.to(memory_format=torch.channels_last)  # the convolution's weights

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x.contiguous(memory_format=torch.channels_last)
        return self.head(self.features(x)).squeeze(-1)

    def probability(self, x: torch.Tensor) -> torch.Tensor:
        """The classification baseline's output: the paper's final sigmoid on F."""
        return torch.sigmoid(self.forward(x))


def pick_device(name: str = "auto") -> torch.device:
    """"auto": CUDA when a GPU is present, else the CPU; any other name as torch spells it."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def batch(x, idx: np.ndarray, device: torch.device) -> torch.Tensor:
    """Rows `idx` of x (float16 or float32, memmap or not) as float32 on `device`."""
    return torch.from_numpy(np.asarray(x[idx], dtype=np.float32)).to(device)


def predict(model: torch.nn.Module, x, device="cpu", batch_size: int = EVAL_CHUNK) -> np.ndarray:
    """Raw scores F of every row of x, as float32 (for the classifier: logits, so threshold 0
    is probability 0.5)."""
    device = pick_device(device) if isinstance(device, str) else device
    was_training = model.training
    model.to(device).eval()
    with torch.no_grad():
        out = [model(batch(x, np.arange(i, min(i + batch_size, len(x))), device)).cpu()
               for i in range(0, len(x), batch_size)]
    model.train(was_training)
    return torch.cat(out).numpy().astype(np.float32) if out else np.zeros(0, np.float32)
