"""The widget: ipywidgets and ipycanvas around the engine.

``scene`` (and ``svg``) are pure and import no widget library, so the lessons and the Gymnasium
adapter can use them anywhere; ``QLearningWidget`` is imported on first use.
"""

__all__ = ["QLearningWidget"]


def __getattr__(name: str):
    if name == "QLearningWidget":
        from .app import QLearningWidget

        return QLearningWidget
    raise AttributeError(f"module 'qwidget.widget' has no attribute {name!r}")
