"""Registry parameters as Viser widgets, kept in step with the session's `ParamStore`.

Every widget reads its label, unit, range, step and default from the
registry. A change from a browser goes to `Session.set_param` (clamped into
range; a clamp is shown in the page and the widget snaps to the clamped
value). Changes from elsewhere (presets, hotkeys, other panels) reach the
widgets through `ParamBinder.sync`, called a few times per second.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from typing import Any

import viser

from a1studio.params import ParamSpec, spec
from a1studio.session import Session
from a1studio.ui.number_field import NumberField, NumberRange
from a1studio.ui.operator import OperatorGate
from a1studio.ui.page_loop import PageLoop

log = logging.getLogger(__name__)


def widget_label(s: ParamSpec) -> str:
    """`Label [unit]`, the label every widget shows."""
    label = s.label or s.key
    return f"{label} [{s.unit}]" if s.unit else label


def slider_step(s: ParamSpec) -> float:
    """A widget's step: the registry's, or a hundredth of the range."""
    return s.step if s.step > 0 else (s.hi - s.lo) / 100.0


REFUSAL_REPEAT_S = 2.0  # a spectator is told of a refused `what` at most this often
ACTIVE_MARK = "● "  # before the active choice of a button group


def marked_choices(choices: tuple[str, ...], active: str) -> tuple[str, ...]:
    """A button group's labels: the choices, the active one marked (`● walk`)."""
    return tuple(f"{ACTIVE_MARK}{c}" if c == active else c for c in choices)


def unmarked_choice(label: str) -> str:
    """The choice a button group's label stands for."""
    return label.removeprefix(ACTIVE_MARK)


class Guard:
    """Wraps UI callbacks: an exception is logged and shown in the page, never raised; a change from a browser
    that may not operate (a spectator, see `ui.operator`) is refused, said to that browser, and the widget put
    back. Callbacks run in viser's thread pool; what they change in the page goes through `on_page` (see
    ui/page_loop.py)."""

    def __init__(self, session: Session, page: PageLoop | None = None, gate: OperatorGate | None = None):
        self.session = session
        self.page = page
        self.gate = gate or OperatorGate()
        self._told: dict[tuple[int | None, str], float] = {}  # (browser, what) -> when it was last told [s]

    def on_page(self, func: Callable[[], Any]) -> Any:
        """Run the page change `func()` on viser's event loop and wait for it (at once without a `page`)."""
        return func() if self.page is None else self.page.run(func)

    def __call__(
        self, what: str, func: Callable[..., Any], anyone: bool = False, shown: Callable[[], Any] | None = None
    ) -> Callable[..., None]:
        """`func` wrapped: an exception is logged and shown in the page as `what: error`. Unless `anyone` may do
        it, a call whose event (the first argument) comes from a browser that may not operate is refused, and
        the event's widget shows `shown()` again (the value the session holds)."""

        def guarded(*args: Any) -> None:
            try:
                if not anyone and not self.gate.may_operate(getattr(args[0], "client_id", None) if args else None):
                    self._refuse(what, args[0], shown)
                    return
                func(*args)
            except Exception as err:
                log.exception("%s failed", what)
                self.session.messages.add("error", f"{what}: {err}")

        return guarded

    def forget(self, client_id: int) -> None:
        """A browser left: drop when it was last told of a refusal."""
        self._told = {key: t for key, t in self._told.items() if key[0] != client_id}

    def _refuse(self, what: str, event: Any, shown: Callable[[], Any] | None) -> None:
        client = getattr(event, "client", None)
        now = time.monotonic()
        key = (getattr(client, "client_id", None), what)
        if client is not None and now - self._told.get(key, -math.inf) >= REFUSAL_REPEAT_S:  # a held pad: 20/s
            self._told[key] = now
            client.add_notification(
                title=f"{what}: refused",
                body="This browser is a spectator: enter the operator passphrase at the top of the panel to operate.",
                color="yellow",
                auto_close_seconds=4.0,
            )
        if shown is not None:
            target, value = event.target, shown()
            self.on_page(lambda: setattr(target, "value", value))


class ParamBinder:
    """Creates parameter widgets and keeps them showing the store's values."""

    def __init__(self, session: Session, guard: Guard):
        self.session = session
        self.guard = guard
        self.handles: dict[str, list[Any]] = {}
        self._shown: dict[int, object] = {}  # id(handle) -> the value the session knows the widget to show
        self.fields: dict[str, list[NumberField]] = {}  # parameter name -> its number boxes
        self.groups: dict[str, list[Any]] = {}  # parameter name -> its button groups (the active choice marked)
        # the range a parameter may be given now, narrower than the registry's (the drive axes: what the gait holds)
        self.bounds: Callable[[str], tuple[float, float] | None] = lambda _name: None

    def add(self, gui: viser.GuiApi, name: str, widget: str) -> Any:
        """Add the widget for parameter `name` under `gui` and keep it in step with the store."""
        s = spec(name)
        value = self.session.params[name]
        label = widget_label(s)
        hint = f"{s.doc} Range {s.range_text()}, default {s.default}.".strip()
        handle: Any
        if widget == "slider":
            handle = gui.add_slider(
                label, min=s.lo, max=s.hi, step=slider_step(s), initial_value=float(value), hint=hint
            )
        elif widget == "number":
            field = NumberField(
                gui,
                label,
                float(value),
                NumberRange(s.lo, s.hi),
                self._refuse,
                lambda v: self.session.set_param(name, v, "page"),
                hint=hint,
                guard=self.guard,
            )
            self.fields.setdefault(name, []).append(field)
            return field
        elif widget == "checkbox":
            handle = gui.add_checkbox(label, initial_value=bool(value), hint=hint or None)
        elif widget == "dropdown":
            handle = gui.add_dropdown(label, s.choices, initial_value=str(value), hint=hint or None)
        elif widget == "buttons":
            handle = gui.add_button_group(label, marked_choices(s.choices, str(value)), hint=hint or None)
            handle.on_click(
                self.guard(
                    label, lambda event: self.session.set_param(name, unmarked_choice(event.target.value), "page")
                )
            )
            self.groups.setdefault(name, []).append(handle)
            return handle
        else:
            raise ValueError(f"unknown widget {widget!r}")
        handle.on_update(
            self.guard(label, lambda event: self._from_browser(name, event), shown=lambda: self._put_back(name, handle))
        )
        self.handles.setdefault(name, []).append(handle)
        self._shown[id(handle)] = handle.value
        return handle

    def _from_browser(self, name: str, event: viser.GuiEvent) -> None:
        if event.client is None:  # our own sync assigning the value
            return
        value = event.target.value
        bounds = self.bounds(name)
        if bounds is not None and not bounds[0] <= value <= bounds[1]:
            limited = min(max(float(value), bounds[0]), bounds[1])
            self.session.messages.add(
                "warning",
                f"{widget_label(spec(name))}: {value:+g} is more than "
                f"{self.session.params['command.gait']} holds; set {limited:+g}",
            )
            value = limited
            self.guard.on_page(lambda: setattr(event.target, "value", limited))
        if self.session.params[name] != value:
            accepted, clamped = self.session.set_param(name, value, "page")
            if clamped:
                value = accepted
                self.guard.on_page(lambda: setattr(event.target, "value", accepted))
        self._shown[id(event.target)] = value

    def _put_back(self, name: str, handle: Any) -> object:
        """The store's value of `name`, which `handle` is about to show again (a refused change)."""
        value = self.session.params[name]
        self._shown[id(handle)] = value
        return value

    def _refuse(self, text: str) -> None:
        self.session.messages.add("error", text)

    def sync(self) -> None:
        """Show the store's current values in every widget that differs. A widget a browser changed whose callback
        has not yet handed the value to the session (it differs from what the session knows it shows) is left
        alone: the browser's input wins over the older value in the store."""
        values = self.session.params.snapshot()
        for name, groups in self.groups.items():
            options = marked_choices(spec(name).choices, str(values[name]))
            for group in groups:
                if tuple(group.options) != options:
                    group.options = options
        for name, fields in self.fields.items():
            for field in fields:
                field.settle()
                if not field.pending and field.value != values[name]:
                    field.show(float(values[name]))
        for name, handles in self.handles.items():
            bounds = self.bounds(name)
            for handle in handles:
                if (
                    bounds is not None
                    and isinstance(handle, viser.GuiSliderHandle)
                    and (handle.min, handle.max) != bounds
                ):
                    handle.min, handle.max = bounds  # the slider spans what can be commanded now
                if handle.value != values[name] and handle.value == self._shown[id(handle)]:
                    self._shown[id(handle)] = values[name]
                    handle.value = values[name]
