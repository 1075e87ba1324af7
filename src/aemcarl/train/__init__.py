"""Training: imitation from ORCA then value-based RL, on the episode driver; resumable run folders."""

from aemcarl.train.config import TRAIN_PRESETS, TrainConfig
from aemcarl.train.trainer import Trainer

__all__ = ["TRAIN_PRESETS", "TrainConfig", "Trainer"]
