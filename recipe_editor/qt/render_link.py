"""The editor's one render process, shared by its 3D views, watched from the event loop.

Every :class:`~recipe_editor.qt.chain_view.ChainView` of the process sends its scene and
frames through the link (``recipe_editor.render.server``) and gets its pixels back when
the event loop sees the answer.  If the process cannot start, never says it is ready, or
stops, the link reports that once on stderr and every view renders in the editor's own
process from then on.  ``RECIPE_EDITOR_3D_RENDER=inprocess`` skips the process altogether.
"""

from __future__ import annotations

import atexit
import os
import sys
import weakref
from typing import Any, Protocol

from PySide6 import QtCore

from recipe_editor.render.server import RenderClient, RenderError

#: Seconds the render process may take to start (import VTK) before views give up on it.
START_TIMEOUT_S = 30.0
#: Seconds a frame may stay unanswered before the render process counts as hung.
FRAME_TIMEOUT_S = 10.0
#: Environment switch: ``process`` (the default) or ``inprocess``.
MODE_VARIABLE = "RECIPE_EDITOR_3D_RENDER"


class RenderView(Protocol):
    """What the link calls on a view it draws for."""

    def frame_rendered(self, seq: int, w: int, h: int, ms: float, software: bool) -> None:
        """Frame ``seq`` (``w`` x ``h``, drawn in ``ms``) is in the view's buffer."""

    def render_link_ready(self) -> None:
        """The render process has started."""

    def render_link_lost(self, reason: str = "") -> None:
        """The render process is gone (``reason``): the view draws itself from now on."""


class RenderLink(QtCore.QObject):
    """A running render process and the views it draws for (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__()
        self.client = RenderClient()
        self.failed = False
        self.closed = False
        self._views: dict[int, weakref.ReferenceType[RenderView]] = {}
        self._next_id = 1
        self._notifier = QtCore.QSocketNotifier(self.client.fileno(),
                                                QtCore.QSocketNotifier.Type.Read, self)
        self._notifier.activated.connect(self._on_readable)
        self._start_timer = QtCore.QTimer(self)
        self._start_timer.setSingleShot(True)
        self._start_timer.timeout.connect(self._start_timed_out)
        self._start_timer.start(int(START_TIMEOUT_S * 1000))

    @property
    def ready(self) -> bool:
        """True once the process has started and until it fails."""
        return self.client.ready and not (self.failed or self.closed)

    def register(self, view: RenderView) -> int:
        """A new id for ``view`` (held weakly)."""
        view_id = self._next_id
        self._next_id += 1
        self._views[view_id] = weakref.ref(view)
        return view_id

    def unregister(self, view_id: int) -> None:
        """Forget a view and free its scene in the process."""
        if self._views.pop(view_id, None) is not None and self.ready:
            self.send(("close", view_id))

    def send(self, message: tuple[Any, ...]) -> bool:
        """Send a message; False (and the link fails) if the process is gone."""
        if self.failed or self.closed:
            return False
        try:
            self.client.send(message)
        except RenderError as exc:
            self.fail(str(exc))
            return False
        return True

    def send_buffer(self, view_id: int, size: int) -> Any:
        """Shared memory for a view's frames (``None`` if the process is gone)."""
        if self.failed or self.closed:
            return None
        try:
            return self.client.send_buffer(view_id, size)
        except (RenderError, OSError) as exc:
            self.fail(str(exc))
            return None

    def close(self, reason: str = "the render process was stopped") -> None:
        """Stop the process; views still open fall back to rendering in this process."""
        if self.closed:
            return
        self.closed = True
        self._notifier.setEnabled(False)
        self._start_timer.stop()
        self.client.close()
        for view in self._live_views():
            view.render_link_lost(reason)

    def _on_readable(self, *_: Any) -> None:
        if self.failed or self.closed:
            return
        try:
            messages = self.client.receive()
        except RenderError as exc:
            self.fail(str(exc))
            return
        for msg in messages:
            if msg[0] == "ready":
                self._start_timer.stop()
                for view in self._live_views():
                    view.render_link_ready()
                continue
            ref = self._views.get(msg[1])
            target = ref() if ref is not None else None
            if target is None:
                continue
            if msg[0] == "frame":
                _, _, seq, w, h, ms, software = msg
                target.frame_rendered(seq, w, h, ms, software)
            elif msg[0] == "error":
                print(f"recipe-editor: the 3D render process failed a frame:\n{msg[2]}",
                      file=sys.stderr)
                target.render_link_lost("the render process failed a frame")

    def _start_timed_out(self) -> None:
        if not self.client.ready:
            self.fail(f"the render process did not start within {START_TIMEOUT_S:g} s")

    def fail(self, reason: str) -> None:
        """Give up on the process (stopping it): say why once, and let every view render
        in this process."""
        if self.failed:
            return
        self.failed = True
        print(f"recipe-editor: {reason}; drawing the 3D view in the editor's process",
              file=sys.stderr)
        self.close(reason)

    def _live_views(self) -> list[RenderView]:
        return [v for v in (ref() for ref in list(self._views.values())) if v is not None]


_LINK: RenderLink | None = None


def shared_link() -> RenderLink | None:
    """The process's render link, started on first use; ``None`` when rendering stays in
    this process (switched off, or the render process failed before)."""
    global _LINK
    if _LINK is not None:
        return None if _LINK.failed else _LINK
    if os.environ.get(MODE_VARIABLE, "process") == "inprocess":
        return None
    try:
        _LINK = RenderLink()
    except (RenderError, OSError, ValueError) as exc:
        print(f"recipe-editor: {exc}; drawing the 3D view in the editor's process",
              file=sys.stderr)
        return None
    atexit.register(_stop_at_exit)
    app = QtCore.QCoreApplication.instance()
    if app is not None:
        app.aboutToQuit.connect(close_shared_link)
    return _LINK


def close_shared_link() -> None:
    """Stop the shared render process, if one runs; the next view starts a new one.  A
    process that failed is not started again."""
    global _LINK
    if _LINK is not None and not _LINK.failed:
        _LINK.close()
        _LINK = None


def _stop_at_exit() -> None:
    # Qt may be gone by now: only the process is stopped.
    if _LINK is not None:
        _LINK.client.close()
