"""Every random stream of a run, as a checkpoint holds it: the trainer's numpy generator,
Python's and numpy's global ones, torch's CPU generator and, on a CUDA learner, the device's
generator (SAC's action noise, epsilon-greedy and DisCor's next actions draw from it there).

Resuming on another device kind keeps every host stream, and is a correct continuation,
not the bit-identical one: a CPU checkpoint on CUDA starts the CUDA stream from the run's
seed (CUDA's Philox state is not the CPU's Mersenne Twister); a GPU checkpoint on the CPU
draws what ran on the GPU from the CPU stream, which continues from the checkpoint."""
from __future__ import annotations

import random
import sys

import numpy as np
import torch

CUDA_KEY = "torch_cuda"


def capture(trainer_rng: np.random.Generator, device: torch.device) -> dict:
    legacy = np.random.get_state()
    state = {
        "trainer": trainer_rng.bit_generator.state,
        "python": random.getstate(),
        "numpy_legacy": (legacy[0], torch.from_numpy(legacy[1].copy()), *legacy[2:]),
        "torch": torch.get_rng_state(),
    }
    if device.type == "cuda":
        state[CUDA_KEY] = torch.cuda.get_rng_state(device)
    return state


def restore(state: dict, trainer_rng: np.random.Generator, device: torch.device, seed: int = 0) -> bool:
    """Load every stream; returns whether the device's carried over (False: another device kind)."""
    trainer_rng.bit_generator.state = state["trainer"]
    random.setstate(state["python"])
    leg = state["numpy_legacy"]
    np.random.set_state((leg[0], leg[1].numpy(), *leg[2:]))
    torch.set_rng_state(state["torch"])
    saved_cuda = CUDA_KEY in state
    if device.type == "cuda":
        if saved_cuda:
            torch.cuda.set_rng_state(state[CUDA_KEY], device)
        else:
            torch.cuda.manual_seed_all(int(seed))  # the learner's GPU too when it is not the current one
    if saved_cuda != (device.type == "cuda"):
        device_stream = ("what ran on the GPU now draws from the CPU stream" if saved_cuda
                         else "the CUDA stream starts from the run's seed")
        print(f"discor_platform: resumed a {'CUDA' if saved_cuda else 'CPU'} checkpoint on {device.type}: the host "
              f"random streams carry over, {device_stream} (a correct continuation, not the bit-identical one)",
              file=sys.stderr)
        return False
    return True
