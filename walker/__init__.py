"""walker: an open, tested testbed for humanoid balance control.

The controller library (``walker.lipm``, ``walker.gait``, ``walker.kinematics``, ``walker.estimation``,
``walker.control``, ``walker.balance``) never imports MuJoCo; only ``walker.sim`` does.
"""

__version__ = "0.1.0"
