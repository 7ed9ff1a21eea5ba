"""Optional Weights & Biases sink. The run id is kept in run.json, so a resumed run
continues the same wandb run instead of starting a second one."""
from __future__ import annotations

from pathlib import Path


class WandbSink:
    def __init__(self, cfg, run_dir: Path, run_id: str, config: dict, name: str, reinit=None):
        """``reinit="create_new"``: several runs open at once in one process (seeds trained together)."""
        try:
            import wandb
        except ImportError:
            from discor_platform.config.errors import ConfigError

            raise ConfigError('logger=wandb needs wandb: pip install -e ".[wandb]" (from the clone)') from None
        self.run = wandb.init(project=cfg.wandb_project, entity=cfg.wandb_entity, mode=str(cfg.wandb_mode),
                              id=run_id, resume="allow", dir=str(run_dir), config=config, name=name,
                              **({"reinit": reinit} if reinit else {}))

    def log(self, prefix: str, row: dict) -> None:
        self.run.log({f"{prefix}/{k}": v for k, v in row.items() if k != "step"} | {"env_step": row["step"]})

    def close(self) -> None:
        try:
            self.run.finish()
        except Exception as err:  # noqa: BLE001
            # SLURM's pre-emption SIGTERM reaches wandb's service process too; its lost
            # connection must not turn a checkpointed, requeueable stop into a failure.
            import sys

            print(f"discor_platform: wandb did not finish cleanly ({type(err).__name__}: {err}); "
                  "the CSV logs are complete and a resumed run continues the wandb run", file=sys.stderr)
