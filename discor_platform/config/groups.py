"""The config groups a user picks from, their options, and ``--help``, which lists them."""
from __future__ import annotations

from pathlib import Path
from typing import Iterable, List

from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser


def _is_user_group(group: str) -> bool:
    # protocol/: settings the tree applies itself (the tabular suite's, smoke's replay), not a user choice.
    return not group.startswith("hydra") and group.split("/")[0] != "protocol"


def user_groups() -> List[str]:
    return [g for g in GlobalHydra.instance().hydra.list_all_config_groups() if _is_user_group(g)]


def is_user_group(key: str) -> bool:
    """``user_groups()`` membership by one look-up (listing every group costs ~0.4 s a command)."""
    return _is_user_group(key) and GlobalHydra.instance().config_loader().repository.group_exists(key)


def group_options(group: str, search: Iterable[str] = ()) -> List[str]:
    """A group's options in our tree, plus those under ``search`` (hydra.searchpath's file:// folders)."""
    opts = set(GlobalHydra.instance().config_loader().get_group_options(group))
    for root in search:
        folder = Path(root[len("file://"):] if root.startswith("file://") else root) / group
        if folder.is_dir():
            opts.update(p.stem for p in folder.glob("*.yaml"))
    return sorted(o for o in opts if not o.endswith("_schema"))


def search_paths(overrides: List[str]) -> List[str]:
    """The folders a user adds with hydra.searchpath=[...] (Hydra composes from them too)."""
    found = [o for o in overrides if o.lstrip("+~").startswith("hydra.searchpath=")]
    if not found:
        return []
    value = OverridesParser.create().parse_overrides(found[-1:])[0].value()
    return [str(v) for v in (value if isinstance(value, list) else [value])]


def print_help(config_dir: str) -> None:
    with initialize_config_dir(config_dir=config_dir, version_base="1.3"):
        lines = [
            "discor_platform: SAC/DQN with uniform, PER or DisCor training distributions.",
            "",
            "Usage: python -m discor_platform [-m] [group=option ...] [key=value ...]",
            "  e.g. python -m discor_platform env=hammer algo=sac seed=3",
            "       python -m discor_platform -m env=pendulum seed=0,1,2      (a local sweep)",
            "       python -m discor_platform experiment=quickstart",
            "       python -m discor_platform env=halfcheetah algo=discor_sac seeds=4  (seeds 0-3 in one process)",
            "",
            "Config groups (group=option; debug and variant are appended with +, e.g. +debug=smoke):",
        ]
        for g in sorted(user_groups()):
            lines.append(f"  {g}: {', '.join(group_options(g))}")
        lines += [
            "",
            "Common keys: seed, seeds (K, or a list: trained together, SAC and DQN agents), device (cpu|cuda|auto),",
            "  precision (fp32|bf16), threads, trainer.total_steps, trainer.warmup_steps,",
            "  trainer.eval_every, trainer.eval_episodes, trainer.checkpoint_every, trainer.updates_per_step,",
            "  algo.batch_size, algo.hidden_sizes=[256,256], env.num_envs, env.reward_noise_std, env.task.",
            "Show the composed config: --cfg job.  Hydra's own flags: --hydra-help.",
            "Runs are written to results/runs/<experiment>/<env>/<algo>[-<hash of other overrides>]/seed<n>;",
            "re-running the same command resumes a killed run and does nothing for a finished one.",
        ]
        print("\n".join(lines))
