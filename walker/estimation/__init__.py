"""Estimation from sensors only: floating base, measured CoM and CoM velocity, FSR ZMP, support foot."""

from walker.estimation.base import BaseEstimate, FloatingBaseEstimator, RecordJointOrder
from walker.estimation.estimator import Estimate, EstimatorConfig, SensorFrames, StateEstimator
from walker.estimation.support import SupportTracker
from walker.estimation.velocity import FilteredDifference
from walker.estimation.zmp import FootPressure, ZMPMeasurement, measure_zmp, split_force_over_fsrs

__all__ = [
    "BaseEstimate",
    "Estimate",
    "EstimatorConfig",
    "FilteredDifference",
    "FloatingBaseEstimator",
    "FootPressure",
    "RecordJointOrder",
    "SensorFrames",
    "StateEstimator",
    "SupportTracker",
    "ZMPMeasurement",
    "measure_zmp",
    "split_force_over_fsrs",
]
