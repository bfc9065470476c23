"""The widget: ipywidgets and ipycanvas around the engine.

``scene`` (and ``svg``) are pure and import no widget library, so the lessons and the Gymnasium
adapter can use them anywhere; ``QLearningWidget``, ``ComparisonWidget`` and ``InvalidValue``
(the one error class for values the widgets refuse: a ``ValueError`` and a
``traitlets.TraitError``) are imported on first use.
"""

__all__ = ["ComparisonWidget", "InvalidValue", "QLearningWidget"]


def __getattr__(name: str):
    if name == "QLearningWidget":
        from .app import QLearningWidget

        return QLearningWidget
    if name == "ComparisonWidget":
        from .comparison import ComparisonWidget

        return ComparisonWidget
    if name == "InvalidValue":
        from .traits import InvalidValue

        return InvalidValue
    raise AttributeError(f"module 'qwidget.widget' has no attribute {name!r}")
