import pytest
import torch

from topgrasp.models import GraspCNN, pick_device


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


def test_too_small():
    with pytest.raises(ValueError):
        GraspCNN(size=4, kernel=5)


def test_pick_device():
    expected = "cuda" if torch.cuda.is_available() else "cpu"
    assert pick_device("auto").type == expected
    assert pick_device("cpu") == torch.device("cpu")
