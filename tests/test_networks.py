import pytest
import torch

from topgrasp.networks import GraspCNN, pick_device


def test_default_sizes():
    model = GraspCNN()
    assert model.features[0].weight.shape == (16, 3, 5, 5)
    assert model.head[0].in_features == 16 * 14 * 14  # (32 - 5 + 1) // 2 = 14
    assert [m.out_features for m in model.head if isinstance(m, torch.nn.Linear)] == [128, 64, 1]
    assert sum(p.numel() for p in model.parameters()) == 1216 + 401536 + 8256 + 65


def test_scores_and_probability():
    torch.manual_seed(0)
    model = GraspCNN(size=8, conv_channels=4, kernel=3, hidden=(8, 4))
    x = torch.rand(5, 3, 8, 8)
    scores = model(x)
    assert scores.shape == (5,)
    torch.testing.assert_close(model.probability(x), torch.sigmoid(scores))


def test_scores_and_gradients_equal_the_textbook_order():
    # GraspCNN pools before ReLU, in channels-last layout; the textbook network (ReLU, then
    # pool, NCHW) with the same weights gives the same scores and weight gradients.
    torch.manual_seed(0)
    model = GraspCNN()
    conv, pool, relu, _ = model.features
    textbook = torch.nn.Sequential(conv, relu, pool, torch.nn.Flatten(), model.head)
    x = torch.randn(16, 3, 32, 32)
    ours = model(x)
    ours.sum().backward()
    ours_grad = [p.grad.clone() for p in model.parameters()]
    model.zero_grad()
    theirs = textbook(x).squeeze(-1)
    theirs.sum().backward()
    torch.testing.assert_close(ours, theirs, rtol=1e-6, atol=1e-6)
    for mine, other in zip(ours_grad, (p.grad for p in model.parameters()), strict=True):
        torch.testing.assert_close(mine, other, rtol=1e-5, atol=1e-6)


def test_too_small():
    with pytest.raises(ValueError):
        GraspCNN(size=4, kernel=5)


def test_pick_device():
    expected = "cuda" if torch.cuda.is_available() else "cpu"
    assert pick_device("auto").type == expected
    assert pick_device("cpu") == torch.device("cpu")
