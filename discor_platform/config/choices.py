"""The fixed sets of values some config keys take, as Enums: OmegaConf refuses any other value
when the config is composed (config/precheck.py words it as one line with the choices), and
a member reads, compares and prints as its plain string (name == value), so saved configs,
run directories and code comparing with strings are as they were with str fields."""
from __future__ import annotations

from enum import Enum


class Choice(str, Enum):
    def __str__(self) -> str:
        return self.value


def _choices(name: str, *values: str):
    return Choice(name, [(v, v) for v in values])


# the top level and logger (schema.py)
Device = _choices("Device", "cpu", "cuda", "auto")
ReplayDevice = _choices("ReplayDevice", "auto", "host", "device")  # replay/device.py
Precision = _choices("Precision", "fp32", "bf16")  # agents/precision.py: what each means
WandbMode = _choices("WandbMode", "offline", "online", "disabled")  # wandb.init(mode=...)
# algo (schema.py)
DQNOptimizer = _choices("DQNOptimizer", "rmsprop", "rmsprop_torch", "adam")
ErrorNextAction = _choices("ErrorNextAction", "online", "target")
FQINetwork = _choices("FQINetwork", "mlp", "tabular")
FQIOptimizer = _choices("FQIOptimizer", "adam", "rmsprop")
# trainer
Source = _choices("Source", "online", "exact")
# algo/weighting (weighting_schema.py)
CriticReduce = _choices("CriticReduce", "mean", "max")
ErrorOutput = _choices("ErrorOutput", "linear", "softplus", "relu")
NStepDiscount = _choices("NStepDiscount", "power", "plain")
ExactBase = _choices("ExactBase", "uniform", "replay")
DeltaInit = _choices("DeltaInit", "zero", "true_error", "reward_bound")
NextActions = _choices("NextActions", "shared", "independent")
TauRule = _choices("TauRule", "moving_average", "mean_exponent")  # weighting/temperature.py
