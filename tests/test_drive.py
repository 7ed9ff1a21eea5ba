"""What loop.drive is handed and what a loop is given when it is built: the thread governor at
the drive (ticked once a step), the heartbeat at construction (run.json says the run is alive),
online and exact mode alike."""
import json

import pytest

from conftest import TINY
from discor_platform.inprocess import build_loop, compose_run

CASES = {"online": ["env=pendulum", "algo=sac", "trainer.total_steps=40", "trainer.warmup_steps=20",
                    "trainer.eval_every=40", "trainer.eval_episodes=1", "algo.batch_size=8"],
         "exact": ["env=cliffwalk", "algo=fqi", "trainer=exact", "trainer.total_steps=3", "trainer.eval_every=3"]}


class CountingGovernor:
    def __init__(self):
        self.ticks = 0

    def tick(self):
        self.ticks += 1


@pytest.mark.parametrize("mode", sorted(CASES))
def test_the_drive_ticks_its_governor_and_the_loop_beats(tmp_path, mode):
    cfg = compose_run(TINY + CASES[mode])
    loop, lanes = build_loop(cfg, tmp_path)
    governor = CountingGovernor()
    try:
        loop.run(resumed=False, governor=governor)
    finally:
        for lane in lanes:
            lane.close()
    steps = int(cfg.trainer.total_steps)
    # one tick before each advance; an online advance is one env step of each of env.num_envs envs
    advances = steps if mode == "exact" else -(-steps // int(cfg.env.num_envs))
    assert loop.step == steps and governor.ticks == advances
    info = json.loads((tmp_path / str(cfg.seed) / "run.json").read_text())
    assert info["heartbeat"].startswith("20")  # the first beat comes with the first step


def test_a_per_seed_distribution_proposing_next_actions_to_a_fused_agent_is_refused(tmp_path):
    """With seeds= and a distribution weighing each seed apart (uniform here), the fused agent's
    update takes one proposal for all seeds: a seed's own cannot be it, so the loop says so."""
    from discor_platform.protocols import Weighed

    cfg = compose_run(TINY + CASES["online"])
    loop, lanes = build_loop(cfg, tmp_path, seeds=2)
    assert loop.fused and loop.weighting is None  # the per-seed path
    for seed in loop.lanes:  # each seed's own Uniform
        own = seed.weighting.weights
        seed.weighting.weights = lambda idx, batch, agent, own=own: Weighed(own(idx, batch, agent), proposal="a'")
    try:
        with pytest.raises(RuntimeError, match="weighting each seed apart cannot propose"):
            loop.run(resumed=False, governor=CountingGovernor())
    finally:
        for lane in lanes:
            lane.close()
