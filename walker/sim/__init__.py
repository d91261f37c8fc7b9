"""Simulator side: the only sub-package that imports MuJoCo.

It turns MuJoCo state into :class:`walker.interfaces.SensorRecord` values (with delay and noise), applies the
walker's :class:`walker.interfaces.JointCommand`, injects pushes, watches for falls and divergence, and records logs.
Import the modules you need (``walker.sim.closed_loop``, ``walker.sim.push``, ...); this package imports nothing
heavy on its own.
"""
