"""Plants other than MuJoCo behind the walker's sensor/command interface (:mod:`walker.interfaces`)."""

from walker.plant.kinematic import KinematicPlant, PlantState, run_kinematic, servo_lags, walker_config

__all__ = ["KinematicPlant", "PlantState", "run_kinematic", "servo_lags", "walker_config"]
