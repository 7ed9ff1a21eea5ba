"""Counts what would cross between host and GPU, on a machine without one: host-to-device
copies (torch.as_tensor / torch.tensor given a device, Tensor.to / .cuda with a device) and
device-to-host reads (.item(), .cpu(), .tolist(), float() / int() / bool() / index of a
tensor), each a copy and, read back, a sync of the GPU's queue."""
from collections import Counter

import torch

READS = ("item", "cpu", "tolist", "__float__", "__int__", "__bool__", "__index__")


class CopySpy:
    def __init__(self, monkeypatch):
        self.counts, self.on = Counter(), False
        self._wrap(monkeypatch, torch, "as_tensor", _host_data_to_device, "copy")
        self._wrap(monkeypatch, torch, "tensor", _host_data_to_device, "copy")
        self._wrap(monkeypatch, torch.Tensor, "to", _to_device, "copy")
        self._wrap(monkeypatch, torch.Tensor, "cuda", lambda a, k: True, "copy")
        for name in READS:
            self._wrap(monkeypatch, torch.Tensor, name, lambda a, k: True, "read")

    def _wrap(self, monkeypatch, owner, name, counts, kind):
        original = getattr(owner, name)

        def spy(*args, **kwargs):
            if self.on and counts(args, kwargs):
                self.counts[kind] += 1
                self.counts[f"{kind}:{name}"] += 1
            return original(*args, **kwargs)

        monkeypatch.setattr(owner, name, spy)

    def __enter__(self):
        self.counts.clear()
        self.on = True
        return self

    def __exit__(self, *exc):
        self.on = False

    @property
    def copies(self) -> int:
        return self.counts["copy"] + self.counts["read"]


def _host_data_to_device(args, kwargs) -> bool:
    """torch.as_tensor / torch.tensor of host data (numpy, lists, numbers) placed on a device;
    of a tensor already on the learner's device it copies nothing."""
    return kwargs.get("device") is not None and not isinstance(args[0], torch.Tensor)


def _to_device(args, kwargs) -> bool:
    """Tensor.to(device), .to(other_tensor) or .to(device=...): not .to(dtype)."""
    if "device" in kwargs:
        return True
    return any(isinstance(a, (torch.device, str, torch.Tensor)) for a in args[1:2])
