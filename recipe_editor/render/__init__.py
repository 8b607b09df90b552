"""Off-screen 3D rendering of the chain view's scene, without Qt.

``scene`` describes a scene as plain data and builds, updates and renders it with a
pyvista ``Plotter``; ``server`` runs that in a child process, so the editor's own
process never runs the (software) OpenGL renderer.  See ``docs/3d-view.md``.
"""
