"""The render process: draws the 3D views' scenes off screen, away from the editor's process.

On Mesa's software OpenGL a frame of the chain view takes 15-25 ms, and drawing it in the
editor's own process left every cache cold for the next mouse move: the curve editor's
and table's repaint took about a third longer after each 3D frame (measured, see
``docs/3d-view.md``).  So the frames are drawn here, in a child process with a one-thread
rasteriser, while the editor goes on with the next event.

Protocol, over one socket (``multiprocessing.connection`` messages, pickled):

- child -> editor, once: ``("ready", pid)``;
- editor -> child: ``("scene", view, SceneSpec)`` (re)builds a view's scene;
  ``("buffer", view, size)`` followed by a file descriptor (``send_handle``): the shared
  memory the view's frames are written to; ``("frame", view, seq, FrameState)``;
  ``("close", view)``; ``("quit",)``;
- child -> editor, per frame: ``("frame", view, seq, width, height, render_ms, software)``
  once the RGBA rows (top-down) are in the view's buffer, or ``("error", view, text)``.

The child exits when the editor closes the socket (or dies).  :class:`RenderClient` is the
editor's end; it never blocks on the child except in :meth:`RenderClient.wait`.
"""

from __future__ import annotations

import contextlib
import mmap
import os
import socket
import subprocess
import sys
import time
import traceback
from multiprocessing.connection import Connection
from multiprocessing.reduction import recv_handle, send_handle
from typing import Any

#: Rasteriser threads in the render process (Mesa's llvmpipe): one keeps it on one core,
#: so the editor's core stays its own.
RASTER_THREADS = "1"


# --------------------------------------------------------------------------- child side


def serve(conn: Connection) -> None:
    """Answer the editor's messages on ``conn`` until it quits or goes away."""
    import numpy as np
    import pyvista as pv

    from recipe_editor.render import scene as sc

    views: dict[int, dict[str, Any]] = {}
    conn.send(("ready", os.getpid()))
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            break
        kind = msg[0]
        if kind == "quit":
            break
        view_id = msg[1]
        try:
            if kind in ("scene", "buffer") and view_id not in views:
                plotter = pv.Plotter(off_screen=True, window_size=(400, 300))
                plotter.ren_win.SetMultiSamples(0)
                views[view_id] = {"plotter": plotter, "pixels": sc.Pixels(), "buffer": None,
                                  "checked": False, "software": True}
            if kind == "scene":
                views[view_id]["scene"] = sc.build(views[view_id]["plotter"], msg[2])
            elif kind == "buffer":
                fd = recv_handle(conn)
                try:
                    view = views[view_id]
                    if view["buffer"] is not None:
                        view["buffer"].close()
                    view["buffer"] = mmap.mmap(fd, msg[2])
                finally:
                    os.close(fd)
            elif kind == "frame":
                _, _, seq, frame = msg
                view = views[view_id]
                sc.apply(view["scene"], frame)
                t0 = time.perf_counter()
                w, h = frame.size
                rgba = view["pixels"].render(view["plotter"], w, h)
                if not view["checked"]:
                    view["checked"] = True
                    view["software"] = sc.software_gl(view["plotter"])
                    if not view["software"]:
                        view["plotter"].ren_win.SetMultiSamples(4)
                        rgba = view["pixels"].render(view["plotter"], w, h)
                out = np.frombuffer(view["buffer"], dtype=np.uint8, count=w * h * 4)
                out.reshape(h, w, 4)[:] = rgba
                ms = (time.perf_counter() - t0) * 1000.0
                conn.send(("frame", view_id, seq, w, h, ms, view["software"]))
            elif kind == "close":
                view = views.pop(view_id, None)
                if view is not None:
                    view["plotter"].close()
                    if view["buffer"] is not None:
                        view["buffer"].close()
        except Exception:
            try:
                conn.send(("error", view_id, traceback.format_exc()))
            except OSError:
                break
    for view in views.values():
        view["plotter"].close()


def main(argv: list[str] | None = None) -> int:
    """Entry point of the child: ``python -m recipe_editor.render.server FD``."""
    args = sys.argv[1:] if argv is None else argv
    serve(Connection(int(args[0])))
    return 0


# -------------------------------------------------------------------------- editor side


class RenderError(RuntimeError):
    """The render process could not be started, or has stopped."""


class RenderClient:
    """The editor's end of one render process (shared by every 3D view of the process)."""

    def __init__(self) -> None:
        ours, theirs = socket.socketpair()
        env = dict(os.environ)
        env.setdefault("LP_NUM_THREADS", RASTER_THREADS)
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "recipe_editor.render.server", str(theirs.fileno())],
                pass_fds=(theirs.fileno(),), env=env, stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL)
        except (OSError, ValueError) as exc:  # ValueError: no pass_fds on this platform
            ours.close()
            raise RenderError(f"cannot start the render process: {exc}") from exc
        finally:
            theirs.close()
        self._conn = Connection(ours.detach())
        self.ready = False
        self.pid: int | None = None
        self._closed = False

    def fileno(self) -> int:
        """The socket to watch for readable messages."""
        return self._conn.fileno()

    @property
    def alive(self) -> bool:
        """False once the process has exited or the client is closed."""
        return not self._closed and self._proc.poll() is None

    @property
    def returncode(self) -> int | None:
        """The process's exit status once it has exited."""
        return self._proc.poll()

    def send(self, message: tuple[Any, ...]) -> None:
        """Send one message (raises :class:`RenderError` if the process is gone)."""
        try:
            self._conn.send(message)
        except (OSError, ValueError) as exc:
            raise RenderError(f"the render process has stopped ({exc})") from exc

    def send_buffer(self, view: int, size: int) -> mmap.mmap:
        """Shared memory of ``size`` bytes for ``view``'s frames, handed to the process."""
        fd = _anonymous_file(size)
        try:
            buffer = mmap.mmap(fd, size)
            self.send(("buffer", view, size))
            try:
                send_handle(self._conn, fd, self._proc.pid)
            except OSError as exc:
                raise RenderError(f"the render process has stopped ({exc})") from exc
        finally:
            os.close(fd)
        return buffer

    def receive(self) -> list[tuple[Any, ...]]:
        """Every message waiting now (never blocks); raises :class:`RenderError` at EOF."""
        out = []
        try:
            while self._conn.poll(0):
                msg = self._conn.recv()
                if msg[0] == "ready":
                    self.ready, self.pid = True, int(msg[1])
                out.append(msg)
        except (EOFError, OSError) as exc:
            raise RenderError("the render process has stopped "
                              f"(exit status {self._proc.poll()})") from exc
        return out

    def wait(self, timeout: float) -> bool:
        """Block until a message is waiting or ``timeout`` seconds pass; True if one is."""
        try:
            return bool(self._conn.poll(timeout))
        except (EOFError, OSError):
            return True  # the next receive() reports it

    def close(self, timeout: float = 2.0) -> None:
        """Ask the process to quit and wait for it (killed after ``timeout``); idempotent."""
        if self._closed:
            return
        self._closed = True
        with contextlib.suppress(OSError, ValueError):
            self._conn.send(("quit",))
        self._conn.close()
        try:
            self._proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()


def _anonymous_file(size: int) -> int:
    """A file descriptor of ``size`` bytes of memory with no name on any file system."""
    if hasattr(os, "memfd_create"):
        fd = os.memfd_create("recipe-editor-3d", os.MFD_CLOEXEC)
    else:  # pragma: no cover - not Linux
        import tempfile

        with tempfile.TemporaryFile() as f:
            fd = os.dup(f.fileno())
    os.ftruncate(fd, size)
    return fd


if __name__ == "__main__":
    sys.exit(main())
