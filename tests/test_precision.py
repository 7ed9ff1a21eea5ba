"""bf16 hidden layers from one cached copy of each flat buffer (agents/precision.py) compute what
autocast's own per-layer casts compute, and never use a copy older than the fp32 weights."""
import pytest
import torch

from discor_platform.agents import networks, precision
from discor_platform.agents.flat import FlatOptimizer, flatten_, hard_update_
from discor_platform.agents.sac_losses import polyak_


def _net(kind):
    torch.manual_seed(0)
    if kind == "ensemble":
        return networks.StateActionEnsemble(2, 5, 3, [32, 32])
    return networks.mlp(8, [32, 32], 4)


def _forward(net, kind, x):
    with torch.autocast("cpu", dtype=torch.bfloat16):
        return net(x[:, :5], x[:, 5:]) if kind == "ensemble" else net(x)


def _train(kind, cached, monkeypatch):
    """Five Adam steps, a Polyak-updated and a hard-copied target, and a load: every output."""
    monkeypatch.setattr(networks, "half_weights", precision.half_weights if cached else (lambda m: None))
    net = _net(kind)
    opt = FlatOptimizer(net, lr=1e-2)
    target = flatten_(_net(kind).requires_grad_(False))
    torch.manual_seed(1)
    outs = []
    for _ in range(5):
        x = torch.randn(16, 8)
        y = _forward(net, kind, x)
        opt.zero_grad()
        y.float().square().mean().backward()
        opt.step()
        with torch.no_grad():
            polyak_(list(target.parameters()), list(net.parameters()), 0.1)
            outs += [_forward(net, kind, x), _forward(target, kind, x)]
    hard_update_(target, net)
    net.load_state_dict({k: v + 1 for k, v in net.state_dict().items()})  # a write through the parameters
    x = torch.randn(16, 8)
    with torch.no_grad():
        outs += [_forward(target, kind, x), _forward(net, kind, x)]
    return outs, [p.detach().clone() for p in net.parameters()]


@pytest.mark.parametrize("kind", ["mlp", "ensemble"])
def test_cached_bf16_weights_give_autocasts_numbers(kind, monkeypatch):
    (outs_a, params_a), (outs_c, params_c) = _train(kind, False, monkeypatch), _train(kind, True, monkeypatch)
    assert len(outs_a) == len(outs_c) == 12
    for a, c in zip(outs_a + params_a, outs_c + params_c):
        assert torch.equal(a, c)


def test_the_copy_follows_every_write_to_the_weights():
    """An optimiser step (a fused kernel that bumps no version counter by itself), a Polyak
    update and a load each change the bf16 copy the next forward uses."""
    net = _net("mlp")
    opt = FlatOptimizer(net, lr=0.5)
    x = torch.randn(4, 8)
    half = lambda: precision.half_weights(net)[0].float()  # noqa: E731
    with torch.autocast("cpu", dtype=torch.bfloat16):
        before = half()
        assert torch.equal(before, net[0].weight.detach().bfloat16().float())
        opt.zero_grad()
        net(x).float().sum().backward()
        opt.step()
        stepped = half()
        assert not torch.equal(stepped, before)
        assert torch.equal(stepped, net[0].weight.detach().bfloat16().float())
        with torch.no_grad():
            net[0].weight.fill_(0.25)
        assert torch.equal(half(), torch.full_like(stepped, 0.25))
    assert precision.half_weights(net) is None  # outside a bf16 autocast: the fp32 weights
