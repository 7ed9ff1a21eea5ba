"""The hot path's host<->device traffic, counted on CPU with a spy (copy_spy.py): with the
replay on the learner's device, an env step makes 3 copies whatever the number of envs and
fused seeds (its observations in, its actions out, and one copy of every new row:
replay/staging.py), and a learning step none. Counted before this budget, per env step: 9 for
SAC, 10 for PER-SAC, 30 for 4 fused seeds, 12 for Pong, and 72 for MT10 DisCor-SAC (10 envs)
with 2 more per learning step (task-balanced sampling)."""
import importlib.util

import pytest

from copy_spy import CopySpy
from discor_platform.inprocess import build_loop, compose_run
from discor_platform.replay.device import DeviceReplay

ENV_STEP_BUDGET = 3  # observations in, actions out, the new rows in
STEPS = 6


def _trainer(tmp_path, overrides, seeds: int):
    return build_loop(compose_run(["experiment=smoke", "threads=1", "trainer.progress_bar=false",
                                   "replay_device=device", "trainer.updates_per_step=1", *overrides]), tmp_path, seeds)


CASES = {"sac": (["algo=sac", "env=pendulum"], 0, None),
         "discor_sac": (["algo=discor_sac", "env=pendulum"], 0, None),
         "per_sac": (["algo=per_sac", "env=pendulum"], 0, None),
         "sac_4_seeds": (["algo=sac", "env=pendulum"], 4, None),
         "discor_sac_4_seeds": (["algo=discor_sac", "env=pendulum"], 4, None),
         "mt10_discor_sac": (["algo=discor_sac", "env=mt10"], 0, "metaworld"),
         "pong_dqn": (["algo=dqn", "env=pong"], 0, "ale_py"),
         "pong_discor_dqn": (["algo=discor_dqn", "env=pong"], 0, "ale_py")}


@pytest.mark.parametrize("case", list(CASES))
def test_an_env_step_makes_three_copies_and_a_learning_step_none(tmp_path, monkeypatch, case):
    overrides, seeds, needs = CASES[case]
    if needs is not None and importlib.util.find_spec(needs) is None:
        pytest.skip(f"{needs} is not installed")
    loop, lanes = _trainer(tmp_path, overrides, seeds)
    trainers = loop.lanes
    assert all(isinstance(t.replay, DeviceReplay) for t in trainers)
    for t in trainers:
        t.source.start()
    while trainers[0].updates < 3:  # past the warm-up, with learning steps done
        loop.advance()

    spy = CopySpy(monkeypatch)
    learning = loop._learn

    def counted_learning(prev):  # the learning steps' own count, inside the env step's
        before = spy.copies
        learning(prev)
        counted_learning.copies += spy.copies - before

    counted_learning.copies = 0
    monkeypatch.setattr(loop, "_learn", counted_learning)
    updates, step = trainers[0].updates, loop.step
    with spy:
        for _ in range(STEPS):
            loop.advance()
    for lane in lanes:
        lane.close()
    assert trainers[0].updates == updates + loop.step - step  # the learning steps ran: one per env step
    assert counted_learning.copies == 0, dict(spy.counts)
    assert spy.copies <= ENV_STEP_BUDGET * STEPS, dict(spy.counts)
    assert spy.counts["read"] == STEPS  # the actions, once per env step (not per env or seed)
