"""Plain-Python events: the document announces changes, views subscribe (no Qt).

A view connects a callback to ``Document.events`` and reacts to one
:class:`DocumentEvent` per edit.  Callbacks run synchronously, in connection
order, on the thread that made the edit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

EventKind = Literal["evaluated", "structure", "frame", "dirty", "document"]
Phase = Literal["changing", "changed"]

EVENT_KINDS: tuple[str, ...] = ("evaluated", "structure", "frame", "dirty", "document")


@dataclass(frozen=True, slots=True)
class DocumentEvent:
    """What changed in the document.

    ``kind``: ``"evaluated"`` (curves changed; ``avars`` names every avar whose
    curve changed, ``ingredients`` every ingredient that was recomputed, by name),
    ``"structure"`` (ingredients or targets added, removed or renamed; views
    rebuild; ``avars`` / ``ingredients`` still say what was recomputed),
    ``"frame"`` (the current frame moved), ``"dirty"`` (saved / unsaved flipped),
    ``"document"`` (a new shot or recipe: rebuild everything).
    ``phase`` is ``"changing"`` inside a drag or spin, ``"changed"`` at its end,
    else ``None``.  ``elapsed_ms`` is the time from the edit call to this event.
    """

    kind: EventKind
    avars: tuple[str, ...] = ()
    ingredients: tuple[str, ...] = ()
    phase: Phase | None = None
    elapsed_ms: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in EVENT_KINDS:
            raise ValueError(f"unknown event kind {self.kind!r}; expected one of {EVENT_KINDS}")
        if self.phase not in (None, "changing", "changed"):
            raise ValueError(f"unknown event phase {self.phase!r}")


Callback = Callable[[DocumentEvent], object]


class EventEmitter:
    """Calls every connected callback with each emitted event, in connection order."""

    def __init__(self) -> None:
        self._callbacks: list[Callback] = []

    def connect(self, callback: Callback) -> Callback:
        """Subscribe ``callback`` (connecting it twice has no extra effect); returns it."""
        if callback not in self._callbacks:
            self._callbacks.append(callback)
        return callback

    def disconnect(self, callback: Callback) -> None:
        """Unsubscribe ``callback``; a callback that is not connected is ignored."""
        if callback in self._callbacks:
            self._callbacks.remove(callback)

    def emit(self, event: DocumentEvent) -> None:
        """Deliver ``event`` to every callback connected when ``emit`` was called."""
        # A copy, so a callback may connect or disconnect while being called.
        for callback in tuple(self._callbacks):
            callback(event)

    def __len__(self) -> int:
        return len(self._callbacks)
