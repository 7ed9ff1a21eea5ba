"""Every built-in part satisfies the contract written down for it (discor_platform/protocols.py):
the agents, the online and exact training distributions, the data source, the evaluators and the
loops that loop.drive runs, each built as a run builds it."""
import pytest

from discor_platform import protocols as p
from discor_platform.config.schema import WEIGHTING_SCHEMAS
from discor_platform.inprocess import build_loop, compose_run
from discor_platform.lane import build_lane
from discor_platform.logging.metadata import RunInfo
from discor_platform.weighting import implementation

TINY = ["experiment=smoke", "threads=1", "trainer.progress_bar=false"]
ONLINE = {  # every online distribution and agent, as a run builds them
    "sac uniform": ["env=pendulum", "algo=sac"],
    "sac per": ["env=pendulum", "algo=per_sac"],
    "sac discor": ["env=pendulum", "algo=discor_sac"],
    "dqn discor": ["env=cartpole", "algo=discor_dqn"],
    "dqn onpolicy": ["env=grid16randomobs", "algo=dqn", "algo/weighting=onpolicy"],
    "dqn uniform_sa": ["env=grid16randomobs", "algo=dqn", "algo/weighting=uniform_sa"],
    "dqn discor_oracle": ["env=grid16randomobs", "algo=dqn", "algo/weighting=discor_oracle"],
}
EXACT = [name for name, schema in WEIGHTING_SCHEMAS.items() if schema.exact_class is not None]
FUSABLE = ("sac uniform", "sac per", "sac discor", "dqn discor")  # the tabular ones train one seed per process
RUNS = [(case, 0) for case in ONLINE] + [(case, 2) for case in FUSABLE]


@pytest.mark.parametrize("case,seeds", RUNS, ids=[f"{c} seeds={k}" for c, k in RUNS])
def test_every_online_part_satisfies_its_protocol(tmp_path, case, seeds):
    cfg = compose_run(TINY + ONLINE[case])
    cls = implementation(cfg.algo.weighting, "online")
    assert cls.fusable == (case in FUSABLE)
    assert p.call_mismatch(cls, p.Weighting) is None  # callable as the loop calls it
    loop, lanes = build_loop(cfg, tmp_path, seeds)
    try:
        assert isinstance(loop, p.DrivenLoop)
        for t in loop.lanes:
            assert isinstance(t.agent, p.Agent) and isinstance(t.weighting, p.Weighting)
            assert isinstance(t.source, p.Source) and isinstance(t.evaluator, p.Evaluator)
            if "discor" in case and "oracle" not in case:
                assert isinstance(t.agent, p.DisCorAgent)
        assert isinstance(loop.agent, p.Agent)
    finally:
        for lane in lanes:
            lane.close()


@pytest.mark.parametrize("weighting", EXACT)
def test_every_exact_part_satisfies_its_protocol(tmp_path, weighting):
    cfg = compose_run(TINY + ["env=cliffwalk", "algo=fqi", "trainer=exact", f"algo/weighting={weighting}"])
    lane = build_lane(cfg, tmp_path, RunInfo(tmp_path / "run.json"), {}, 1)
    try:
        loop = lane.trainer
        assert isinstance(loop, p.DrivenLoop) and isinstance(loop.agent, p.ExactAgent)
        assert isinstance(loop.weighting, p.ExactWeighting) and isinstance(loop.evaluator, p.Evaluator)
        assert p.call_mismatch(type(loop.weighting), p.ExactWeighting) is None
    finally:
        lane.close()


def test_a_part_missing_a_method_does_not_satisfy_it():
    """The check itself can fail: a weighting without observe is not one."""
    class NoObserve:
        equal_weights = False

        def on_add(self, idx): ...
        def sample(self, replay, batch_size, rng, step): ...
        def weights(self, idx, batch, agent): ...
        def state_dict(self): ...
        def load_state_dict(self, state): ...

    assert not isinstance(NoObserve(), p.Weighting)
    assert not isinstance(object(), p.DrivenLoop)


def test_a_method_the_loop_cannot_call_is_named():
    """isinstance checks names only; call_mismatch checks that the loop's positional call binds,
    to the method as an instance has it (plain, static, class, partialmethod, decorated)."""
    import functools
    import gc

    import torch

    from discor_platform.weighting.exact import ExactUniform, ExactWeighting
    from discor_platform.weighting.uniform import Uniform

    class NoCarry(Uniform):  # the observe of before the proposal became a value
        def observe(self, idx, batch, info, agent): ...

    class KeywordOnly(ExactWeighting):
        def distribution(self, *, target): ...

    class NoDistribution(ExactWeighting):
        pass

    class StaticWithSelf(Uniform):
        @staticmethod
        def on_add(self, idx): ...

    made = []

    class Untouched(Uniform):  # neither made nor read: __del__ would count one, the property raise
        def __del__(self):
            made.append(self)

        @property
        def sample(self):
            raise KeyError("a property was read")

    class EveryKind(Uniform):  # each a valid way to write the protocol's methods
        @staticmethod
        def on_add(idx): ...

        @classmethod
        def sample(cls, replay, batch_size, rng, step): ...

        def _weights(self, idx, batch, agent, scale): ...
        weights = functools.partialmethod(_weights, scale=2.0)

        @torch.no_grad()
        def observe(self, *args, **kwargs): ...

    assert p.call_mismatch(NoCarry, p.Weighting) == ("has observe(idx, batch, info, agent), which cannot take the "
                                                     "loop's call observe(idx, batch, info, agent, carry)")
    assert p.call_mismatch(KeywordOnly, p.ExactWeighting) == ("has distribution(*, target), which cannot take the "
                                                              "loop's call distribution(target)")
    assert p.call_mismatch(NoDistribution, p.ExactWeighting) == "has no method distribution(target)"
    assert p.call_mismatch(StaticWithSelf, p.Weighting) == ("has on_add(self, idx), which cannot take the loop's "
                                                            "call on_add(idx)")
    assert p.call_mismatch(EveryKind, p.Weighting) is None and p.call_mismatch(Untouched, p.Weighting) is None
    gc.collect()
    assert made == []
    assert p.call_mismatch(Uniform, p.Weighting) is None and p.call_mismatch(ExactUniform, p.ExactWeighting) is None


def test_every_env_suite_declares_what_it_is():
    import importlib

    from discor_platform.envs import SUITES

    for name in SUITES:
        module = importlib.import_module(f"discor_platform.envs.{name}")
        assert isinstance(module, p.EnvSuite), name
        assert module.ACTION_TYPE in (None, "continuous", "discrete"), name
