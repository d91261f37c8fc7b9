"""Plants other than MuJoCo behind the walker's sensor/command interface (:mod:`walker.interfaces`)."""

from walker.plant.kinematic import KinematicPlant, PlantState, run_kinematic, walker_config

__all__ = ["KinematicPlant", "PlantState", "run_kinematic", "walker_config"]
