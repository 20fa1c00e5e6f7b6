"""The Meshcat controls of a live flight: buttons, goal sliders and a readout.

:class:`LiveControls` adds them to a Meshcat (``Meshcat.AddButton`` /
``AddSlider``) and turns what the browser sent since the last call into a
list of :class:`Action` (:meth:`LiveControls.poll`).  It only reads the
controls; what an action does to the flight is
:class:`rotorloss_drake.visualization.live.LiveSession`'s business.

Meshcat has no text widget, so the readout is a column of buttons whose
labels are the text (clicking them does nothing).  They come after every
control and are replaced in order, so the controls above them never move.
"""

from __future__ import annotations

import dataclasses as dc
from typing import List, Sequence

import numpy as np

FAIL_BUTTON = "Fail rotor {k}"  # k = 1..4
FLY_BUTTON = "Fly to goal"
PLAN_BUTTON = "Plan to goal"
RESET_BUTTON = "Reset"
STOP_BUTTON = "Stop"
GOAL_SLIDERS = ("goal x [m]", "goal y [m]", "goal z [m]")
# Keyboard shortcuts (JavaScript key codes) of the buttons.
KEYCODES = {FAIL_BUTTON.format(k=k): f"Digit{k}" for k in range(1, 5)}
KEYCODES.update({FLY_BUTTON: "KeyF", PLAN_BUTTON: "KeyP", RESET_BUTTON: "KeyR"})
READOUT_LINES = 4  # controller, detection, real-time factor and time, message
MAX_LABEL = 40  # characters of a readout line (the panel is 245 px wide)


@dc.dataclass
class Action:
    """One thing the user asked for in the browser.

    ``kind``: "fail" (``rotor`` 1-4), "goal" (``goal`` (3,) [m], a slider
    moved), "fly", "plan", "reset" or "stop".
    """

    kind: str
    rotor: int = 0
    goal: tuple = ()


class LiveControls:
    """Buttons "Fail rotor 1".."Fail rotor 4", sliders for the goal x, y, z,
    "Fly to goal", "Plan to goal", "Reset", "Stop" and a readout.

    ``goal``: the sliders' initial values (3,) [m]; ``bounds``: (x_min,
    x_max, y_min, y_max, z_min, z_max) [m], their ranges; ``step``: their
    resolution [m].
    """

    def __init__(self, meshcat, goal, bounds: Sequence[float], step: float = 0.1):
        self.meshcat = meshcat
        b = [float(v) for v in bounds]
        self.ranges = ((b[0], b[1]), (b[2], b[3]), (b[4], b[5]))
        self.step = float(step)
        self._goal = tuple(float(v) for v in goal)
        self._clicks = {}
        self._labels: List[str] = []

    @property
    def buttons(self) -> List[str]:
        """The control buttons, in the order they are shown."""
        return [FAIL_BUTTON.format(k=k) for k in range(1, 5)] + \
            [FLY_BUTTON, PLAN_BUTTON, RESET_BUTTON, STOP_BUTTON]

    @property
    def goal(self) -> tuple:
        """The goal the sliders show (3,) [m]."""
        return self._goal

    def setup(self) -> None:
        """Add every control (again: click counts start from zero)."""
        m = self.meshcat
        self.delete()
        for name in self.buttons[:4]:
            m.AddButton(name, KEYCODES.get(name, ""))
        goal = []
        for name, (lo, hi), v in zip(GOAL_SLIDERS, self.ranges, self._goal):
            goal.append(m.AddSlider(name, lo, hi, self.step, min(max(v, lo), hi)))
        self._goal = tuple(goal)
        for name in self.buttons[4:]:
            m.AddButton(name, KEYCODES.get(name, ""))
        self._clicks = {name: 0 for name in self.buttons}
        self._labels = []

    def delete(self) -> None:
        """Remove the controls and the readout from the page."""
        m = self.meshcat
        for name in self.buttons + self._labels:
            m.DeleteButton(name, strict=False)
        for name in GOAL_SLIDERS:
            m.DeleteSlider(name, strict=False)
        self._labels = []

    def set_goal(self, goal) -> None:
        """Move the sliders to ``goal`` (3,) [m] (no "goal" action follows)."""
        out = []
        for name, (lo, hi), v in zip(GOAL_SLIDERS, self.ranges, goal):
            v = min(max(float(v), lo), hi)
            self.meshcat.SetSliderValue(name, v)
            out.append(float(self.meshcat.GetSliderValue(name)))
        self._goal = tuple(out)

    def poll(self) -> List[Action]:
        """What the browser asked for since the last call, in a fixed order:
        rotor failures (by rotor number), then a goal, fly, plan, reset, stop.
        Several clicks of one button count once."""
        m = self.meshcat
        out = []
        new = {}
        for name in self.buttons:
            n = m.GetButtonClicks(name)
            new[name] = n > self._clicks.get(name, 0)
            self._clicks[name] = n
        for k in range(1, 5):
            if new[FAIL_BUTTON.format(k=k)]:
                out.append(Action("fail", rotor=k))
        goal = tuple(float(m.GetSliderValue(n)) for n in GOAL_SLIDERS)
        if not np.allclose(goal, self._goal, atol=1e-9, rtol=0.0):
            self._goal = goal
            out.append(Action("goal", goal=goal))
        for name, kind in ((FLY_BUTTON, "fly"), (PLAN_BUTTON, "plan"),
                           (RESET_BUTTON, "reset"), (STOP_BUTTON, "stop")):
            if new[name]:
                out.append(Action(kind))
        return out

    # -- the readout -------------------------------------------------------------
    @property
    def readout(self) -> List[str]:
        """The readout lines as shown."""
        return list(self._labels)

    def show(self, lines: Sequence[str]) -> None:
        """Show ``lines`` (at most :data:`READOUT_LINES`) as the readout; only
        a change is sent to the browser."""
        labels = _unique([_fit(s) for s in lines][:READOUT_LINES], set(self.buttons)
                         | set(GOAL_SLIDERS))
        if labels == self._labels:
            return
        m = self.meshcat
        # Replace from the first changed line on, so that the order holds.
        i = next((j for j, (a, b) in enumerate(zip(labels, self._labels)) if a != b),
                 min(len(labels), len(self._labels)))
        for name in self._labels[i:]:
            m.DeleteButton(name, strict=False)
        for name in labels[i:]:
            m.AddButton(name)
        self._labels = labels


def _fit(text: str) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= MAX_LABEL else text[:MAX_LABEL - 1] + "\u2026"


def _unique(labels: List[str], taken: set) -> List[str]:
    """Meshcat control names must differ: pad a repeated label with spaces."""
    out = []
    for s in labels:
        while s in taken or s in out:
            s += " "
        out.append(s)
    return out
