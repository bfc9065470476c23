"""How the widget looks: ``w.palette``, ``w.theme`` and ``w.presentation``.

:class:`Looks` holds the three traits and applies them: the painter and the legend get the
:class:`~qwidget.widget.colours.Look` of the chosen palette and theme (through
:meth:`QLearningWidget.render`), the HTML gets the matching CSS classes, and presentation mode
makes the cells and the text larger for the back row of a lecture hall.
"""

from __future__ import annotations

from traitlets import HasTraits, observe

from . import colours
from .colours import Look
from .running import entry
from .traits import Choice, Flag

__all__ = ["Looks", "PRESENTATION_ZOOM", "PRESENTATION_CLASS"]

#: How much larger presentation mode draws the cells (and with them the numbers on them).
PRESENTATION_ZOOM = 1.5
#: The CSS class of presentation mode (larger text in the panels, see widget.css).
PRESENTATION_CLASS = "qw-presentation"
_SPELLINGS = {
    "colourblind": "colorblind",
    "color-blind": "colorblind",
    "colour-blind": "colorblind",
}


class Looks(HasTraits):
    """The widget's palette, theme and presentation mode (``QLearningWidget`` has them).

    They use the widget's ``painter`` (a ``GridPainter``), ``render()`` and ``_ready``;
    constructor keywords (``QLearningWidget(theme="light")``) set them like any trait.
    """

    palette = Choice(
        "default",
        lambda _: colours.PALETTES,
        aliases=_SPELLINGS,
        help="Colours of the sign of a value: default (cyan/magenta, green/red) or colorblind "
        "(blue/orange, apart under every colour-vision deficiency).",
    )
    theme = Choice(
        "dark",
        lambda _: colours.THEMES,
        help="The card: dark, or light (for projectors and light JupyterLab themes).",
    )
    presentation = Flag(False, help="Large cells and text for the back row.")

    @property
    def look(self) -> Look:
        """The colours of the chosen palette in the chosen theme."""
        return colours.look(self.palette, self.theme)

    @observe("palette", "theme", "presentation")
    @entry
    def _on_look(self, change) -> None:
        if getattr(self, "_ready", False):
            self._show_look()
            self.render(full=True)  # every layer, the legend and the curve change colour

    def _show_look(self) -> None:
        """Give the HTML the classes of the look, and the painter its cell size."""
        wanted = {*colours.css_classes(self.look)}
        if self.presentation:
            wanted.add(PRESENTATION_CLASS)
        for name in ("qw-light", "qw-colorblind", PRESENTATION_CLASS):
            if name in wanted and name not in self._dom_classes:
                self.add_class(name)
            elif name not in wanted and name in self._dom_classes:
                self.remove_class(name)
        self.painter.zoom(PRESENTATION_ZOOM if self.presentation else 1.0)
