"""The training loops' own Adam against torch.optim.Adam: the same bits, step for step."""

import pytest
import torch
import torch.nn.functional as nnf

from topgrasp.models import GraspCNN
from topgrasp.training import Adam


@pytest.mark.parametrize("weight_decay", [0.0, 1e-4])
def test_adam_gives_torchs_adam_bit_for_bit(weight_decay):
    generator = torch.Generator().manual_seed(0)
    x = torch.rand((64, 3, 32, 32), generator=generator)
    y = (torch.rand(64, generator=generator) > 0.5).float()
    models, optimizers = [], []
    for make in (torch.optim.Adam, Adam):
        torch.manual_seed(0)
        model = GraspCNN()
        models.append(model)
        optimizers.append(make(model.parameters(), lr=1e-3, weight_decay=weight_decay))
    start = [param.clone() for param in models[0].parameters()]
    for step in range(30):
        for model, optimizer in zip(models, optimizers, strict=True):
            optimizer.zero_grad()
            batch = slice(2 * step, 2 * step + 34)  # a different mini-batch each step
            nnf.binary_cross_entropy_with_logits(model(x[batch]), y[batch]).backward()
            optimizer.step()
    theirs, ours = (list(model.parameters()) for model in models)
    assert all(torch.equal(a, b) for a, b in zip(theirs, ours, strict=True))
    assert not any(torch.equal(a, b) for a, b in zip(start, ours, strict=True))  # it learnt
