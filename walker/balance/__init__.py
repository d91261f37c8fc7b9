"""Balance strategies: the paper's lunge, a capture point, Herdt's MPC, and the interface they share.

* :mod:`walker.balance.api`: the view a strategy reads and the plan change it returns;
* :mod:`walker.balance.registry`: the one registry (``none``, ``lunge``, ``capture_point``, ``mpc``) and the
  ``[balance]`` table;
* :mod:`walker.balance.limits`: kinematic step limits (clip, no crossing), sole rectangle, triggers;
* :mod:`walker.balance.lunge`, :mod:`walker.balance.capture_point`, :mod:`walker.balance.mpc` (running) and
  :mod:`walker.balance.mpc_qp` (building): the strategies; :mod:`walker.balance.dcm`: the one DCM.

Every strategy runs unchanged in the whole-body walker and on the 3D-LIPM plant (``sim.plant = "lipm"``,
:mod:`walker.plant.lipm`), both through :mod:`walker.control.lipm_walker`.
"""

from walker.balance.api import BalanceStrategy, BalanceView, PatternLaw, PlanChange
from walker.balance.limits import SoleRectangle, StepLimits, TriggerThreshold, distribute
from walker.balance.registry import STRATEGIES, BalanceConfig, StrategyContext, build_strategy

__all__ = [
    "STRATEGIES",
    "BalanceConfig",
    "BalanceStrategy",
    "BalanceView",
    "PatternLaw",
    "PlanChange",
    "SoleRectangle",
    "StepLimits",
    "StrategyContext",
    "TriggerThreshold",
    "build_strategy",
    "distribute",
]
