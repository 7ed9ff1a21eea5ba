"""One flat buffer per network (agents/flat.py): its optimiser takes the steps torch's Adam
takes over the separate parameters, and its direct fused-kernel step is torch's own step."""
import copy

import torch

from discor_platform.agents.flat import FlatOptimizer, flat_buffer
from discor_platform.agents.networks import mlp


def _losses(net, steps, opt_step, zero):
    torch.manual_seed(1)
    for _ in range(steps):
        zero()
        net(torch.randn(16, 5)).square().mean().backward()
        opt_step()


def test_flat_adam_matches_adam_over_the_separate_parameters():
    torch.manual_seed(0)
    ref = mlp(5, [32, 32], 3)
    net, start = copy.deepcopy(ref), copy.deepcopy(ref)
    opt_ref = torch.optim.Adam(ref.parameters(), lr=1e-2, foreach=False)  # per tensor: another route
    _losses(ref, 6, opt_ref.step, opt_ref.zero_grad)
    opt = FlatOptimizer(net, lr=1e-2)
    assert flat_buffer(net) is not None
    _losses(net, 6, opt.step, opt.zero_grad)
    for a, b, s in zip(ref.parameters(), net.parameters(), start.parameters()):
        assert (a - s).abs().max() > 1e-3  # the steps moved every tensor
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-7)


def test_direct_fused_step_is_torchs_own_step_bit_for_bit():
    torch.manual_seed(0)
    a = mlp(5, [32, 32], 3)
    b = copy.deepcopy(a)
    direct, wrapped = FlatOptimizer(a, lr=3e-3, eps=1e-6), FlatOptimizer(b, lr=3e-3, eps=1e-6)
    assert direct._direct
    wrapped._direct = False  # torch.optim.Adam.step() every time
    _losses(a, 8, direct.step, direct.zero_grad)
    _losses(b, 8, wrapped.step, wrapped.zero_grad)
    assert torch.equal(flat_buffer(a), flat_buffer(b))
    sa, sb = direct.state_dict()["state"][0], wrapped.state_dict()["state"][0]
    assert sa["step"].item() == sb["step"].item() == 8.0
    assert torch.equal(sa["exp_avg"], sb["exp_avg"]) and torch.equal(sa["exp_avg_sq"], sb["exp_avg_sq"])


def test_a_reloaded_flat_optimizer_continues_exactly():
    torch.manual_seed(0)
    a = mlp(5, [8], 2)
    opt = FlatOptimizer(a, lr=1e-2)
    _losses(a, 3, opt.step, opt.zero_grad)
    b = copy.deepcopy(a)
    saved = copy.deepcopy(opt.state_dict())
    resumed = FlatOptimizer(b, lr=1e-2)
    resumed.load_state_dict(saved)
    _losses(a, 4, opt.step, opt.zero_grad)
    _losses(b, 4, resumed.step, resumed.zero_grad)
    assert torch.equal(flat_buffer(a), flat_buffer(b))


def test_a_per_parameter_adam_state_loads_and_continues():
    """A checkpoint's optimiser state over the separate tensors (exact FQI's before it was
    flattened) continues in a FlatOptimizer as torch's fused Adam over the tensors would."""
    torch.manual_seed(0)
    old = mlp(5, [16, 16], 3)
    old_opt = torch.optim.Adam(old.parameters(), lr=1e-2, fused=True)
    _losses(old, 3, old_opt.step, old_opt.zero_grad)
    new = copy.deepcopy(old)
    flat = FlatOptimizer(new, lr=1e-2)
    flat.load_state_dict(copy.deepcopy(old_opt.state_dict()))
    _losses(old, 4, old_opt.step, old_opt.zero_grad)
    _losses(new, 4, flat.step, flat.zero_grad)
    for a, b in zip(old.parameters(), new.parameters()):
        assert torch.equal(a, b)
