"""qwidget: teach tabular Q-learning in Jupyter.

The engine (``GridWorld``, ``QLearner``, ``Simulation``, ``value_iteration``, ``train_batch``)
needs only numpy. ``QLearningWidget``, ``ComparisonWidget`` (several methods side by side),
``show`` (paint any Q table in the widget's grid) and ``InvalidValue`` (the error their bad
values raise) are imported on first use, so the engine works, and imports quickly, where no
widget library is installed.
"""

from .engine import (
    ALL_METHODS,
    BEYOND_ONE_STEP,
    METHODS,
    Action,
    BatchResult,
    Cell,
    Choice,
    GridWorld,
    Planning,
    PolicyIteration,
    QLearner,
    Rewards,
    Simulation,
    StepRecord,
    StepSizeWarning,
    Sweep,
    UndefinedValuesError,
    Update,
    bellman_backup,
    bellman_residual,
    evaluate_policy,
    greedy_policy,
    optimal_actions,
    policy_iteration,
    predict_values,
    presets,
    train_batch,
    value_iteration,
)

__version__ = "1.0.0"

__all__ = [
    "ALL_METHODS",
    "BEYOND_ONE_STEP",
    "METHODS",
    "Action",
    "BatchResult",
    "Cell",
    "Choice",
    "ComparisonWidget",
    "GridWorld",
    "InvalidValue",
    "Planning",
    "PolicyIteration",
    "QLearner",
    "QLearningWidget",
    "Rewards",
    "Simulation",
    "StepRecord",
    "StepSizeWarning",
    "Sweep",
    "UndefinedValuesError",
    "Update",
    "bellman_backup",
    "bellman_residual",
    "evaluate_policy",
    "greedy_policy",
    "optimal_actions",
    "policy_iteration",
    "predict_values",
    "presets",
    "show",
    "train_batch",
    "value_iteration",
]


def __getattr__(name: str):
    if name in ("QLearningWidget", "ComparisonWidget", "InvalidValue"):
        from . import widget

        return getattr(widget, name)
    if name == "show":  # paints a Q table in the widget's grid: needs the widget libraries
        from .widget.show import show

        return show
    raise AttributeError(f"module 'qwidget' has no attribute {name!r}")
