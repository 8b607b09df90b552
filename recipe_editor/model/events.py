"""Typed events: the document announces changes, views subscribe (no Qt).

Each kind of change is its own frozen dataclass, and :class:`DocumentEvents` has one
emitter per kind, so a view connects exactly the handlers it needs and never matches
strings::

    doc.events.curves.connect(self._on_curves)        # CurvesChanged
    doc.events.structure.connect(self._on_structure)  # StructureChanged
    doc.events.connect(recorder)                      # every event, whatever its kind

Callbacks run synchronously, in connection order (across kinds too), on the thread
that made the edit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, Generic, Literal, TypeVar

Phase = Literal["changing", "changed"]
_PHASES = (None, "changing", "changed")


def _check_phase(phase: object) -> None:
    if phase not in _PHASES:
        raise ValueError(f"unknown event phase {phase!r}; expected 'changing', 'changed' or None")


@dataclass(frozen=True, slots=True)
class _CurveEvent:
    """Fields shared by the two events that change curves."""

    avars: tuple[str, ...] = ()
    ingredients: tuple[str, ...] = ()
    phase: Phase | None = None
    elapsed_ms: float = 0.0

    def __post_init__(self) -> None:
        _check_phase(self.phase)


@dataclass(frozen=True, slots=True)
class CurvesChanged(_CurveEvent):
    """Curves changed: ``avars`` names every avar whose curve changed, ``ingredients``
    every ingredient that was re-applied, by name.  ``phase`` is ``"changing"`` inside a
    drag or spin, ``"changed"`` at its end, else None; ``elapsed_ms`` runs from the edit
    call to this event."""

    kind: ClassVar[str] = "evaluated"


@dataclass(frozen=True, slots=True)
class StructureChanged(_CurveEvent):
    """Ingredients or targets added, removed or renamed, a source changed, a recipe set:
    views rebuild.  The fields say what was recomputed, as in :class:`CurvesChanged`."""

    kind: ClassVar[str] = "structure"


@dataclass(frozen=True, slots=True)
class FrameChanged:
    """The current frame moved to ``frame``."""

    frame: float
    kind: ClassVar[str] = "frame"


@dataclass(frozen=True, slots=True)
class DirtyChanged:
    """The document became unsaved (``dirty`` True) or saved (False)."""

    dirty: bool
    kind: ClassVar[str] = "dirty"


@dataclass(frozen=True, slots=True)
class DocumentReplaced:
    """A new shot, recipe or rig was opened: views rebuild everything.  ``avars`` lists
    every avar, ``ingredients`` every ingredient applied."""

    avars: tuple[str, ...] = ()
    ingredients: tuple[str, ...] = ()
    elapsed_ms: float = 0.0
    kind: ClassVar[str] = "document"


#: Any document event.  ``kind`` (a class constant) names it for logs and test recorders.
DocumentEvent = CurvesChanged | StructureChanged | FrameChanged | DirtyChanged | DocumentReplaced
#: Events that change curves: both carry ``avars``, ``ingredients``, ``phase``.
CurveEdit = CurvesChanged | StructureChanged

E = TypeVar("E", CurvesChanged, StructureChanged, FrameChanged, DirtyChanged, DocumentReplaced)
Callback = Callable[[DocumentEvent], object]
_Entry = tuple[type | None, Callable[..., object]]


class Emitter(Generic[E]):
    """One kind's handlers; they share the group's connection order."""

    def __init__(self, group: DocumentEvents, kind: type[E]) -> None:
        self._group = group
        self._kind: type[E] = kind

    def connect(self, callback: Callable[[E], object]) -> Callable[[E], object]:
        """Call ``callback`` with each event of this kind (connecting twice has no extra
        effect); returns it."""
        self._group._add((self._kind, callback))
        return callback

    def disconnect(self, callback: Callable[[E], object]) -> None:
        """Stop calling ``callback`` for this kind; one not connected is ignored."""
        self._group._remove((self._kind, callback))

    def __len__(self) -> int:
        return sum(1 for kind, _ in self._group._entries if kind is self._kind)


class DocumentEvents:
    """The document's emitters, one per kind of event, and a catch-all ``connect``."""

    def __init__(self) -> None:
        self._entries: list[_Entry] = []
        self.curves: Emitter[CurvesChanged] = Emitter(self, CurvesChanged)
        self.structure: Emitter[StructureChanged] = Emitter(self, StructureChanged)
        self.frame: Emitter[FrameChanged] = Emitter(self, FrameChanged)
        self.dirty: Emitter[DirtyChanged] = Emitter(self, DirtyChanged)
        self.document: Emitter[DocumentReplaced] = Emitter(self, DocumentReplaced)

    def connect(self, callback: Callback) -> Callback:
        """Call ``callback`` with every event, whatever its kind; returns it."""
        self._add((None, callback))
        return callback

    def disconnect(self, callback: Callback) -> None:
        """Stop calling a catch-all ``callback``; one not connected is ignored."""
        self._remove((None, callback))

    def disconnect_all(self, callback: Callable[..., object]) -> None:
        """Remove ``callback`` from every kind it is connected to."""
        self._entries = [e for e in self._entries if e[1] != callback]

    def subscribe(
        self,
        *,
        curves: Callable[[CurvesChanged], object] | None = None,
        structure: Callable[[StructureChanged], object] | None = None,
        frame: Callable[[FrameChanged], object] | None = None,
        dirty: Callable[[DirtyChanged], object] | None = None,
        document: Callable[[DocumentReplaced], object] | None = None,
    ) -> Subscription:
        """Connect one handler per kind given (in this order); the returned
        :class:`Subscription` disconnects them all at once (a view going away)."""
        entries: list[_Entry] = []
        for kind, callback in ((CurvesChanged, curves), (StructureChanged, structure),
                               (FrameChanged, frame), (DirtyChanged, dirty),
                               (DocumentReplaced, document)):
            if callback is not None:
                entries.append((kind, callback))
                self._add((kind, callback))
        return Subscription(self, tuple(entries))

    def emit(self, event: DocumentEvent) -> None:
        """Deliver ``event`` to its kind's handlers and the catch-all ones, in connection
        order (those connected when ``emit`` was called)."""
        kind = type(event)
        # A copy, so a callback may connect or disconnect while being called.
        for wanted, callback in tuple(self._entries):
            if wanted is None or wanted is kind:
                callback(event)

    def __len__(self) -> int:
        return len(self._entries)

    def _add(self, entry: _Entry) -> None:
        if entry not in self._entries:
            self._entries.append(entry)

    def _remove(self, entry: _Entry) -> None:
        if entry in self._entries:
            self._entries.remove(entry)


class Subscription:
    """Handlers connected together by :meth:`DocumentEvents.subscribe`."""

    def __init__(self, group: DocumentEvents, entries: tuple[_Entry, ...]) -> None:
        self._group = group
        self._entries = entries

    def disconnect(self, *_: object) -> None:
        """Disconnect every handler of this subscription (again: no effect).  Extra
        arguments are ignored, so it can be a Qt ``destroyed`` slot."""
        for entry in self._entries:
            self._group._remove(entry)
        self._entries = ()
