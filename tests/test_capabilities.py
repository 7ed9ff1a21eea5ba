"""What each training distribution and each agent needs and supports is said by the classes that
implement it (weighting/base.py, exact.py, agents/), not by its schema: the built-ins' flags against the table below
(written from what each does: DESIGN.md, tabular.md), a subclass's claims, the class a config
read back without its schema resolves to, and the PER class a replay gets."""
import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from discor_platform.config.errors import ConfigError
from discor_platform.config.schema import ALGO_SCHEMAS, PERConfig, WEIGHTING_SCHEMAS
from discor_platform.config.weighting_schema import WeightingConfig
from discor_platform.replay.device import DeviceReplay
from discor_platform.replay.ring import ReplayBuffer
from discor_platform.weighting import implementation
from discor_platform.weighting.per import PER, DevicePER
from discor_platform.weighting.uniform import Uniform

# online class: (needs a tabular model, samples on the device, fuses seeds)
ONLINE = {"uniform": (False, True, True), "per": (False, True, True), "discor": (False, True, True),
          "discor_oracle": (True, False, False), "onpolicy": (True, False, False), "uniform_sa": (True, False, False)}
EXACT_NEEDS_MODEL = {"uniform": False, "per": False, "discor": False, "discor_oracle": True, "onpolicy": True,
                     "replay": True}


def test_every_schema_is_registered_by_its_name_and_no_other():
    assert set(WEIGHTING_SCHEMAS) == set(ONLINE) | set(EXACT_NEEDS_MODEL)
    for name, schema in WEIGHTING_SCHEMAS.items():
        assert issubclass(schema, WeightingConfig) and schema().name == name
        assert not any(hasattr(schema, flag) for flag in ("needs_model", "on_device", "fusable")), name


@pytest.mark.parametrize("name", sorted(WEIGHTING_SCHEMAS))
def test_the_flags_are_the_implementing_classes(name):
    cfg = OmegaConf.structured(WEIGHTING_SCHEMAS[name])
    if name in ONLINE:
        cls = implementation(cfg, "online")
        assert (cls.needs_model, cls.on_device, cls.fusable) == ONLINE[name]
    else:
        with pytest.raises(ConfigError, match="has no online-mode class; valid choices here: uniform"):
            implementation(cfg, "online")
    if name in EXACT_NEEDS_MODEL:
        cls = implementation(cfg, "exact")
        assert (cls.needs_model, cls.on_device, cls.fusable) == (EXACT_NEEDS_MODEL[name], False, False)
    # a config read back as a plain dict (a saved config.yaml) resolves to the same classes
    plain = OmegaConf.create({"name": name})
    for source in WEIGHTING_SCHEMAS[name].sources:
        assert implementation(plain, source) is implementation(cfg, source)


def test_a_subclass_inherits_needs_but_not_claims():
    class Reweighted(Uniform):  # new weights: whether they fuse or run on the device is its own to say
        pass

    class OnDevice(Uniform):
        on_device = True

    assert (Uniform.on_device, Uniform.fusable) == (True, True)
    assert (Reweighted.on_device, Reweighted.fusable, Reweighted.equal_weights) == (False, False, True)
    assert (OnDevice.on_device, OnDevice.fusable) == (True, False)
    on_policy = implementation(OmegaConf.create({"name": "onpolicy"}), "online")
    assert on_policy.needs_model is True and "needs_model" not in vars(on_policy)  # from TabularSampled


def test_per_builds_its_priorities_beside_its_replay():
    cfg = OmegaConf.structured(PERConfig)
    host = ReplayBuffer(32, (3,), (2,))
    on_host = PER.build(cfg, replay=host, total_steps=100, agent=None, device=torch.device("cpu"), mdp=None)
    assert type(on_host) is PER and on_host.tree is not None
    device = DeviceReplay(ReplayBuffer(32, (3,), (2,)), torch.device("cpu"), seed=1)
    beside = PER.build(cfg, replay=device, total_steps=100, agent=None, device=torch.device("cpu"), mdp=None)
    assert type(beside) is DevicePER and beside.replay is device and beside.priority.shape == (32,)
    assert type(DevicePER.build(cfg, replay=device, total_steps=100)) is DevicePER
    beside.on_add(np.arange(4))
    beside.flush()
    assert torch.equal(beside.priority[:5], torch.tensor([1.0, 1, 1, 1, 0], dtype=torch.float64))


# agent: (action spaces, fuses seeds, compiles, bf16): DQN's update runs eager, FQI's exact fits in fp32
AGENTS = {"sac": (("continuous",), True, True, True), "dqn": (("discrete",), True, False, True),
          "fqi": (("discrete",), False, False, False)}


def test_the_agent_flags_are_the_agent_classes():
    from hydra.utils import get_class

    assert set(ALGO_SCHEMAS) == set(AGENTS)
    for name, schema in ALGO_SCHEMAS.items():
        assert not any(hasattr(schema, flag) for flag in ("action_types", "fusable", "compilable", "mixed_precision"))
        cls = get_class(schema.agent_class)
        assert (cls.action_types, cls.fusable, cls.compilable, cls.mixed_precision) == AGENTS[name], name


def test_two_schemas_of_one_name_are_refused():
    from dataclasses import dataclass

    from discor_platform.config.weighting_schema import _registry

    class Base(WeightingConfig):
        pass

    @dataclass
    class First(Base):
        name: str = "same"

    @dataclass
    class Second(First):  # keeps its parent's name
        pass

    with pytest.raises(TypeError, match="First and Second are both named 'same'"):
        _registry(Base)
