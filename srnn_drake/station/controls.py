"""Live mode's control panel in Meshcat: obstacle sliders and buttons.

For every obstacle slot three sliders (``obstacle i x``, ``obstacle i y``,
``obstacle i radius``, normalized units; in a 3-D box also ``obstacle i z``,
before the radius) and the buttons of ``BUTTONS``.
Meshcat keeps the values the browser sends; ``Read`` polls them between
simulation chunks, so nothing here runs inside the simulation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from pydrake.geometry import Meshcat

from srnn_drake.core.geometry import Obstacle

ADD, REMOVE, RESET, PAUSE, STOP = ("add obstacle", "remove obstacle", "reset network",
                                   "pause", "stop")
#: The buttons of the panel, in the order they are shown.
BUTTONS = (ADD, REMOVE, RESET, PAUSE, STOP)
#: Slider ranges (normalized units): centre in the square, radius.
CENTER_RANGE = (-1.0, 1.0)
RADIUS_RANGE = (0.05, 0.4)
SLIDER_STEP = 0.01
#: Where a parked slot's sliders start (an "add" puts the obstacle there).
PARKED_DEFAULT = Obstacle(center=[0.0, 0.0], radius=0.15)


def SliderNames(slot: int, dim: int = 2) -> tuple[str, ...]:
    """The x, y (z in a 3-D box) and radius slider names of obstacle slot ``slot``."""
    return tuple(f"obstacle {slot} {what}" for what in ("x", "y", "z")[:dim] + ("radius",))


def Parked(dim: int) -> Obstacle:
    """``PARKED_DEFAULT`` with ``dim`` coordinates (the box's middle plane in 3-D)."""
    return Obstacle(center=[0.0] * dim, radius=PARKED_DEFAULT.radius)


@dataclass
class ControlState:
    """One poll of the panel: each slot's slider obstacle and new clicks per button."""

    sliders: list[Obstacle]
    clicks: dict[str, int] = field(default_factory=dict)


class MeshcatControls:
    """The panel on a ``Meshcat``; ``Close`` removes it.

    ``depth`` > 0 (a 3-D box, normalized units): a z slider per slot over
    [-depth / 2, depth / 2].
    """

    def __init__(self, meshcat: Meshcat, slots: Sequence[Obstacle | None],
                 depth: float = 0.0) -> None:
        self._meshcat = meshcat
        self._count = len(slots)
        self._dim = 3 if depth > 0 else 2
        self._ranges = (CENTER_RANGE, CENTER_RANGE, (-0.5 * depth, 0.5 * depth))[:self._dim]
        for slot, obstacle in enumerate(slots):
            self.Show(slot, obstacle or Parked(self._dim), create=True)
        for name in BUTTONS:
            meshcat.AddButton(name)
        self._clicks = dict.fromkeys(BUTTONS, 0)

    def Show(self, slot: int, obstacle: Obstacle, create: bool = False) -> None:
        """Puts slot ``slot``'s sliders at ``obstacle`` (e.g. back after a refused move)."""
        values = (*obstacle.center, obstacle.radius)
        ranges = (*self._ranges, RADIUS_RANGE)
        for name, value, (low, high) in zip(SliderNames(slot, self._dim), values, ranges):
            if create:
                self._meshcat.AddSlider(name, low, high, SLIDER_STEP, float(value))
            else:
                self._meshcat.SetSliderValue(name, float(value))

    def Read(self) -> ControlState:
        """The sliders now and the clicks since the last ``Read``."""
        sliders = []
        for slot in range(self._count):
            *center, radius = (self._meshcat.GetSliderValue(n)
                               for n in SliderNames(slot, self._dim))
            sliders.append(Obstacle(center=center, radius=radius))
        clicks = {}
        for name in BUTTONS:
            total = self._meshcat.GetButtonClicks(name)
            clicks[name], self._clicks[name] = total - self._clicks[name], total
        return ControlState(sliders, clicks)

    def Close(self) -> None:
        """Removes every slider and button from the panel."""
        self._meshcat.DeleteAddedControls()
