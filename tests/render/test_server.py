"""The render process draws scenes it is sent into shared memory, and goes away cleanly."""

from __future__ import annotations

import time

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")

from recipe_editor.render import scene as sc  # noqa: E402
from recipe_editor.render.server import RenderClient, RenderError  # noqa: E402

SIZE = (96, 64)


def _receive(client: RenderClient, kind: str, timeout: float = 60.0) -> tuple:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if client.wait(0.2):
            for msg in client.receive():
                if msg[0] == kind:
                    return msg
    raise AssertionError(f"no {kind!r} message from the render process in {timeout} s")


@pytest.fixture
def client():
    c = RenderClient()
    _receive(c, "ready")
    yield c
    c.close()


def _scene() -> sc.SceneSpec:
    sphere = pv.Sphere(radius=0.6)
    return sc.SceneSpec(
        meshes=[sc.MeshSpec("ball", np.asarray(sphere.points), faces=np.asarray(sphere.faces),
                            color="#ff3030")],
        background=("#000000", "#000000"))


def _frame(x: float) -> sc.FrameState:
    points = np.asarray(pv.Sphere(radius=0.6).points) + np.array([x, 0.0, 0.0])
    return sc.FrameState(points={"ball": points},
                         camera=((0.0, -6.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 30.0),
                         size=SIZE)


def _pixels(buffer, w: int, h: int) -> np.ndarray:
    return np.frombuffer(buffer, dtype=np.uint8, count=w * h * 4).reshape(h, w, 4).copy()


def test_frames_come_back_in_shared_memory(client):
    assert client.ready and client.alive and client.pid
    w, h = SIZE
    buffer = client.send_buffer(7, w * h * 4)
    client.send(("scene", 7, _scene()))
    client.send(("frame", 7, 1, _frame(0.0)))
    msg = _receive(client, "frame")
    assert msg[:5] == ("frame", 7, 1, w, h)
    assert msg[5] > 0.0  # render milliseconds
    first = _pixels(buffer, w, h)
    red = (first[..., 0] > 120) & (first[..., 1] < 80)
    assert red[h // 2, w // 2]
    assert not red[0, 0]
    # Rows arrive top-down, as Qt wants them: a ball moved up shows in the upper half.
    up = _frame(0.0)
    up.points["ball"] = up.points["ball"] + np.array([0.0, 0.0, 1.2])
    client.send(("frame", 7, 2, up))
    _receive(client, "frame")
    raised = _pixels(buffer, w, h)
    rows = np.flatnonzero(((raised[..., 0] > 120) & (raised[..., 1] < 80)).any(axis=1))
    assert rows.mean() < h / 2 - 5


def test_a_bad_request_is_answered_with_an_error_and_the_process_carries_on(client):
    client.send(("frame", 99, 1, _frame(0.0)))  # no scene and no buffer for view 99
    msg = _receive(client, "error")
    assert msg[1] == 99 and "KeyError" in msg[2]
    w, h = SIZE
    client.send_buffer(3, w * h * 4)
    client.send(("scene", 3, _scene()))
    client.send(("frame", 3, 1, _frame(0.0)))
    assert _receive(client, "frame")[1] == 3


def test_a_dead_process_is_reported(client):
    client._proc.kill()
    client._proc.wait()
    with pytest.raises(RenderError):
        for _ in range(50):
            client.send(("frame", 1, 1, _frame(0.0)))
            client.wait(0.1)
            client.receive()
    assert not client.alive


def test_close_stops_the_process_and_is_idempotent():
    c = RenderClient()
    _receive(c, "ready")
    proc = c._proc
    c.close()
    c.close()
    assert proc.poll() is not None
    assert not c.alive
