"""The kinematic simulator: batched stepping core, trial records, configuration."""

from ballcatch.sim.config import CAPTURE_RADIUS, PHYSICS_STEP, CatchRule, SimConfig, TrialBatch
from ballcatch.sim.core import BatchResult, end_times, simulate_batch
from ballcatch.sim.trial import TrialRecord, record, simulate_trial

__all__ = ["CAPTURE_RADIUS", "PHYSICS_STEP", "BatchResult", "CatchRule", "SimConfig",
           "TrialBatch", "TrialRecord", "end_times", "record", "simulate_batch", "simulate_trial"]
