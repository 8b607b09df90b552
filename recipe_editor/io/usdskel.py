"""UsdSkel characters: a ``Skeleton`` with its bound ``SkelAnimation`` and skinned meshes.

- **Joints**: the skeleton's ``joints`` (paths such as ``Hips/Spine``; a joint is named
  by its last element, or by its whole path, ``/`` replaced by ``__``, where two share
  a last element), parents from the path topology; rest offset, rotation and scale
  from ``restTransforms``.
- **Clip**: the animation bound by ``skel:animationSource`` (named after its prim),
  one key per authored time sample of its ``translations`` / ``rotations``; time codes
  are turned into seconds by the stage's ``timeCodesPerSecond``. Joints the animation
  names get ``rx ry rz``, and ``tx ty tz`` where they move off their rest offset.
- **Skin**: every mesh bound to the skeleton (``UsdSkel.BindingAPI``): points through
  its ``geomBindTransform``, faces fanned into triangles, its joint influences (the
  four largest per point, renormalised), inverse bind matrices from the skeleton's
  ``bindTransforms``, colour from ``primvars:displayColor`` (grey without one).

Refused: a stage with no ``Skeleton`` (``read_usdskel``; ``has_skeleton`` says so
first), and the limits and damaged files ``io/usd.py`` refuses for any stage.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from recipe_editor.core.rig import ROTATION_CHANNELS, TRANSLATION_CHANNELS, Joint, Rig
from recipe_editor.core.skinning import INFLUENCES, Skin
from recipe_editor.io.errors import LoadError, Problem

# io.character and scipy are imported where a character is read: asking whether a shot
# file is a character (every .usd* read and validate does) must not pay for them.
if TYPE_CHECKING:
    from recipe_editor.io.character import Character, Clip

_GREY = (0.6, 0.6, 0.6)


def _stage(path: str | os.PathLike[str]) -> Any:
    """The stage in ``path``, after the size and damaged-crate checks every USD read makes."""
    from recipe_editor.io.usd import open_checked_stage

    return open_checked_stage(path)


def _skeletons(stage: Any) -> list[Any]:
    from pxr import Usd, UsdSkel

    return [UsdSkel.Skeleton(p) for p in stage.Traverse(Usd.TraverseInstanceProxies())
            if p.IsA(UsdSkel.Skeleton)]


def has_skeleton(path: str | os.PathLike[str]) -> bool:
    """True when the USD file holds a UsdSkel ``Skeleton`` (False for one that cannot be read:
    the shot reader then says why)."""
    return _skeleton_stage(path) is not None


def is_skel_character(path: str | os.PathLike[str]) -> bool:
    """True for a UsdSkel character to read a clip of: a ``Skeleton``, on a stage that is not
    one of ours keeping its shot's avars beside it (``--usd-layout skel``: a shot already)."""
    stage = _skeleton_stage(path)
    if stage is None:
        return False
    from recipe_editor.io.usd_skel_layout import has_skel_avars

    root = stage.GetDefaultPrim()
    return not (root and has_skel_avars(root))


def _skeleton_stage(path: str | os.PathLike[str]) -> Any:
    from recipe_editor.core.limits import MAX_SHOT_BYTES
    from recipe_editor.io.files import read_regular, stat_regular

    try:
        # Never open a FIFO (it would block forever) nor read past the shot size limit.
        stat_regular(path)
        data = read_regular(path, MAX_SHOT_BYTES + 1)
        # A text layer without the word cannot define one: no need to compose it.
        if data.startswith(b"#usda") and b"Skeleton" not in data:
            return None
        stage = _stage(path)
        return stage if _skeletons(stage) else None
    except (LoadError, OSError):
        return None


def joint_layout_rig(path: str | os.PathLike[str]) -> Rig | None:
    """The rig of a stage in the joint layout (``docs/spec/interchange.md`` section 3): every
    joint prim under the default prim, nested as written, its rest offset and rotation from
    ``xformOp:translate:rest`` / ``xformOp:orient:rest``, its channels from its channel ops;
    None when the stage has no joint prim."""
    from pxr import Usd, UsdGeom

    from recipe_editor.io.character import clean_joint_name, quaternions_to_euler, sized_joints
    from recipe_editor.io.usd import prim_name_to_joint
    from recipe_editor.io.usd_layout import (
        OP_CHANNELS,
        REST_ORIENT,
        REST_SCALE,
        REST_TRANSLATE,
        is_joint_prim,
    )

    file = str(path)
    stage = _stage(path)
    root = stage.GetDefaultPrim()
    if not root:
        return None
    joints: list[Joint] = []
    names: dict[Any, str] = {}
    for prim in Usd.PrimRange(root):
        if prim == root or not is_joint_prim(prim):
            continue
        name = prim_name_to_joint(prim.GetName())
        parent = prim.GetParent()
        while parent and parent != root and parent.GetPath() not in names:
            parent = parent.GetParent()
        ops = {op.GetOpName(): op for op in UsdGeom.Xformable(prim).GetOrderedXformOps()}
        offset = np.array(ops[REST_TRANSLATE].Get(), dtype=float)
        orient = ops.get(REST_ORIENT)
        q = orient.Get() if orient is not None else None
        quat = np.array([*q.GetImaginary(), q.GetReal()], dtype=float) if q is not None \
            else np.array([0.0, 0.0, 0.0, 1.0])
        scale_op = ops.get(REST_SCALE)
        scale = np.array(scale_op.Get(), dtype=float) if scale_op is not None else np.ones(3)
        if not (np.all(np.isfinite(offset)) and np.all(np.isfinite(quat))) or np.any(
                np.abs(offset) > 1e12) or abs(np.linalg.norm(quat) - 1) > 1e-3:
            raise LoadError(Problem(file, str(prim.GetPath()), "the rest offset or rotation is "
                                    "not finite (or the rotation not a unit quaternion)"))
        present = {OP_CHANNELS[o] for o in ops if o in OP_CHANNELS}
        channels = tuple(c for c in (*ROTATION_CHANNELS, *TRANSLATION_CHANNELS) if c in present)
        rest = quaternions_to_euler((quat / np.linalg.norm(quat))[None])[0]
        parent_name = names.get(parent.GetPath()) if parent != root else None
        try:
            joints.append(Joint(name, parent_name, offset, rest, channels=channels,
                                rest_scale=scale))
        except ValueError as exc:
            raise LoadError(Problem(file, str(prim.GetPath()), str(exc))) from None
        names[prim.GetPath()] = name
    if not joints:
        return None
    stem = clean_joint_name(Path(file).stem) or "character"
    try:
        rig = Rig(name=stem, joints=tuple(joints), character=stem,
                  description=f"read from {Path(file).name}",
                  metadata={"source": Path(file).name, "up_axis": _up_axis(stage)})
    except ValueError as exc:
        raise LoadError(Problem(file, "", str(exc))) from None
    return sized_joints(rig)


def _matrix(m: Any) -> np.ndarray:
    """A Gf matrix (row vectors, translation in the last row) as ours (column vectors)."""
    return np.array(m, dtype=float).T


def _trs(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from scipy.spatial.transform import Rotation

    basis = m[:3, :3]
    scale = np.linalg.norm(basis, axis=0)
    scale[scale == 0] = 1.0
    if np.linalg.det(basis) < 0:
        scale[0] = -scale[0]
    return m[:3, 3].copy(), Rotation.from_matrix(basis / scale).as_quat(), scale


def read_usdskel(path: str | os.PathLike[str]) -> Character:
    """The character of the first ``Skeleton`` in a USD file; :class:`LoadError` otherwise."""
    from pxr import Tf

    file = str(path)
    try:
        with Tf.DiagnosticTrap() as trap:
            try:
                return _read(file)
            finally:
                trap.ClearWarnings()
                trap.ClearStatuses()
    except Tf.ErrorException as exc:
        raise LoadError(Problem(file, "", f"damaged OpenUSD data: {str(exc).splitlines()[0]}")
                        ) from None


def _read(file: str) -> Character:
    from pxr import Usd, UsdSkel

    from recipe_editor.io.character import (
        Character,
        clean_joint_name,
        quaternions_to_euler,
        sized_joints,
    )

    stage = _stage(file)
    skeletons = _skeletons(stage)
    if not skeletons:
        raise LoadError(Problem(file, "", "no UsdSkel Skeleton and no joint layout: there is "
                                "no character to read"))
    skel = skeletons[0]
    cache = UsdSkel.Cache()
    root = UsdSkel.Root.Find(skel.GetPrim())
    if root:
        cache.Populate(root, Usd.TraverseInstanceProxies())
    query = cache.GetSkelQuery(skel)
    if not query:
        raise LoadError(Problem(file, str(skel.GetPath()), "the Skeleton is not valid "
                                "(its joints, or restTransforms of another length)"))
    order = [str(t) for t in query.GetJointOrder()]
    parents = list(query.GetTopology().GetParentIndices())
    names = _joint_names(order)
    rest_local = query.ComputeJointLocalTransforms(Usd.TimeCode.Default(), True)
    if len(rest_local) != len(order):
        raise LoadError(Problem(file, str(skel.GetPath()), "restTransforms must hold one "
                                "matrix per joint"))
    rest_m = np.array([_matrix(m) for m in rest_local])
    if not np.all(np.isfinite(rest_m)) or np.any(np.abs(rest_m) > 1e12):
        raise LoadError(Problem(file, str(skel.GetPath()), "restTransforms hold NaN, an "
                                "infinite number or one beyond 1e12"))
    rest = [_trs(m) for m in rest_m]
    clips, moved, rotated = _clip(stage, query, order, rest, file)
    joints = []
    for j, name in enumerate(names):
        t, q, s = rest[j]
        channels = (ROTATION_CHANNELS if j in rotated else ()) + (
            TRANSLATION_CHANNELS if j in moved else ())
        p = parents[j]
        joints.append(Joint(name, None if p < 0 else names[p], t,
                            quaternions_to_euler(q[None])[0], channels=channels, rest_scale=s))
    stem = clean_joint_name(Path(file).stem) or "character"
    rig = Rig(name=stem, joints=tuple(joints), character=stem,
              description=f"read from {Path(file).name}",
              metadata={"source": Path(file).name, "up_axis": _up_axis(stage)})
    skin = _skin(stage, cache, root, skel, query, order, file) if root else None
    rig = sized_joints(replace(rig, skin=skin))
    return Character(path=file, format="usdskel", rig=rig,
                     rest_quaternions=np.array([r[1] for r in rest]), clips=tuple(clips))


def _up_axis(stage: Any) -> str:
    from pxr import UsdGeom

    return "Z" if UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z else "Y"


def _joint_names(order: list[str]) -> list[str]:
    from recipe_editor.io.character import clean_joint_name

    last = [o.rsplit("/", 1)[-1] for o in order]
    out = []
    for o, short in zip(order, last, strict=True):
        raw = short if last.count(short) == 1 else o.replace("/", "__")
        out.append(clean_joint_name(raw) or "joint")
    return out


def _clip(stage: Any, query: Any, order: list[str], rest: list[Any], file: str
          ) -> tuple[list[Clip], set[int], set[int]]:
    from recipe_editor.io.character import Clip, Track, clean_joint_name

    anim_query = query.GetAnimQuery()
    if not anim_query:
        return [], set(), set()
    tcps = float(stage.GetTimeCodesPerSecond()) or 24.0
    codes = list(anim_query.GetJointTransformTimeSamples()) or [0.0]
    anim_order = [str(t) for t in anim_query.GetJointOrder()]
    row = {name: i for i, name in enumerate(order)}
    cols = [(k, row[n]) for k, n in enumerate(anim_order) if n in row]
    trans = np.zeros((len(codes), len(cols), 3))
    rots = np.zeros((len(codes), len(cols), 4))
    for f, code in enumerate(codes):
        t, r, _s = anim_query.ComputeJointLocalTransformComponents(code)
        if len(t) != len(anim_order) or len(r) != len(anim_order):
            raise LoadError(Problem(file, str(anim_query.GetPrim().GetPath()),
                                    f"time {code}: translations and rotations must hold one "
                                    "value per joint of the animation"))
        t = np.array(t, dtype=float)
        r = np.array([[*q.GetImaginary(), q.GetReal()] for q in r], dtype=float)
        for c, (k, _j) in enumerate(cols):
            trans[f, c] = t[k]
            rots[f, c] = r[k]
    if not np.all(np.isfinite(trans)) or not np.all(np.isfinite(rots)) or np.any(
            np.abs(trans) > 1e12):
        raise LoadError(Problem(file, str(anim_query.GetPrim().GetPath()), "the animation "
                                "holds NaN, an infinite number or one beyond 1e12"))
    norm = np.linalg.norm(rots, axis=-1)
    if np.any(np.abs(norm - 1) > 1e-3):
        raise LoadError(Problem(file, str(anim_query.GetPrim().GetPath()), "a rotation is not "
                                "a unit quaternion (more than 1e-3 from length 1)"))
    rots /= norm[..., None]
    times = np.array(codes, dtype=float) / tcps
    size = max(float(np.abs(np.array([r[0] for r in rest])).sum()), 1e-9)
    rotations = {j: Track(times, rots[:, c]) for c, (_k, j) in enumerate(cols)}
    translations: dict[int, Track] = {}
    moved: set[int] = set()
    for c, (_k, j) in enumerate(cols):
        if np.max(np.abs(trans[:, c] - rest[j][0])) > 1e-6 * size:
            moved.add(j)
            translations[j] = Track(times, trans[:, c])
    name = clean_joint_name(anim_query.GetPrim().GetName()) or "clip"
    return [Clip(name, rotations, translations)], moved, set(rotations)


def _skin(stage: Any, cache: Any, root: Any, skel: Any, query: Any, order: list[str],
          file: str) -> Skin | None:
    from pxr import Usd, UsdGeom

    bind = skel.GetBindTransformsAttr().Get()
    if bind is None or len(bind) != len(order):
        return None
    inverse_bind = np.linalg.inv(np.array([_matrix(m) for m in bind]))
    parts: list[dict[str, np.ndarray]] = []
    for binding in cache.ComputeSkelBindings(root, Usd.TraverseInstanceProxies()):
        if binding.GetSkeleton().GetPath() != skel.GetPath():
            continue
        for target in binding.GetSkinningTargets():
            mesh = UsdGeom.Mesh(target.GetPrim())
            if not mesh or not target.HasJointInfluences():
                continue
            part = _mesh_part(mesh, target, order, file)
            if part is not None:
                parts.append(part)
    if not parts:
        return None
    offsets = np.cumsum([0] + [len(p["points"]) for p in parts])
    return Skin(points=np.concatenate([p["points"] for p in parts]),
                faces=np.concatenate([p["faces"] + o for p, o in zip(parts, offsets,
                                                                      strict=False)]),
                bind_joints=np.arange(len(order)), inverse_bind=inverse_bind,
                influences=np.concatenate([p["influences"] for p in parts]),
                weights=np.concatenate([p["weights"] for p in parts]),
                colors=np.concatenate([p["colors"] for p in parts]), source=Path(file).name)


def _mesh_part(mesh: Any, target: Any, skel_order: list[str], file: str
               ) -> dict[str, np.ndarray] | None:
    n_joints = len(skel_order)
    where = str(mesh.GetPath())
    points = mesh.GetPointsAttr().Get()
    counts = mesh.GetFaceVertexCountsAttr().Get()
    indices = mesh.GetFaceVertexIndicesAttr().Get()
    if points is None or counts is None or indices is None:
        return None
    pts = np.array(points, dtype=float).reshape(-1, 3)
    geom = _matrix(target.GetGeomBindTransform())
    pts = pts @ geom[:3, :3].T + geom[:3, 3]
    faces = _triangles(np.array(counts, dtype=np.int64), np.array(indices, dtype=np.int64),
                       len(pts), file, where)
    ji, jw = target.ComputeJointInfluences()
    k = target.GetNumInfluencesPerComponent()
    ji = np.array(ji, dtype=np.int64).reshape(-1, k)
    jw = np.array(jw, dtype=float).reshape(-1, k)
    if target.GetInterpolation() == "constant":
        ji, jw = np.repeat(ji, len(pts), axis=0), np.repeat(jw, len(pts), axis=0)
    if len(ji) != len(pts):
        raise LoadError(Problem(file, where, f"{len(ji)} joint influences for {len(pts)} "
                                "points"))
    local_order = target.GetJointOrder()
    if local_order:
        # The mesh names its own joint order (skel:joints): map it onto the skeleton's.
        where_in = {name: i for i, name in enumerate(skel_order)}
        table = np.array([where_in.get(str(t), -1) for t in local_order], dtype=np.int64)
        if np.any((ji < 0) | (ji >= table.size)):
            raise LoadError(Problem(file, where, "joint indices past its skel:joints"))
        ji = table[ji]
    if np.any((ji < 0) | (ji >= n_joints)) or not np.all(np.isfinite(jw)) or np.any(jw < 0):
        raise LoadError(Problem(file, where, "joint influences out of range (or weights that "
                                "are not finite and >= 0)"))
    top = np.argsort(-jw, axis=1, kind="stable")[:, :INFLUENCES]
    ji = np.take_along_axis(ji, top, axis=1)
    jw = np.take_along_axis(jw, top, axis=1)
    if jw.shape[1] < INFLUENCES:
        pad = INFLUENCES - jw.shape[1]
        ji = np.pad(ji, ((0, 0), (0, pad)))
        jw = np.pad(jw, ((0, 0), (0, pad)))
    total = jw.sum(axis=1)
    jw[total <= 0, 0] = 1.0
    jw /= jw.sum(axis=1, keepdims=True)
    colors = np.tile(_GREY, (len(pts), 1))
    primvar = mesh.GetDisplayColorPrimvar()
    value = primvar.Get() if primvar and primvar.HasValue() else None
    if value is not None and len(value):
        c = np.clip(np.array(value, dtype=float).reshape(-1, 3), 0, 1)
        colors = np.tile(c[0], (len(pts), 1)) if len(c) != len(pts) else c
    return {"points": pts, "faces": faces, "influences": ji, "weights": jw, "colors": colors}


def _triangles(counts: np.ndarray, indices: np.ndarray, n_points: int, file: str,
               where: str) -> np.ndarray:
    if counts.sum() != indices.size or np.any(counts < 3):
        raise LoadError(Problem(file, where, "faceVertexCounts do not match "
                                "faceVertexIndices"))
    if indices.size and (indices.min() < 0 or indices.max() >= n_points):
        raise LoadError(Problem(file, where, "a face names a point the mesh does not have"))
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    fans = [np.stack([np.full(c - 2, indices[s]), indices[s + 1:s + c - 1],
                      indices[s + 2:s + c]], axis=1) for s, c in zip(starts, counts, strict=True)]
    return np.concatenate(fans) if fans else np.zeros((0, 3), dtype=np.int64)
