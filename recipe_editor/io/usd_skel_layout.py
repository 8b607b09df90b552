"""The UsdSkel layout (``docs/spec/interchange.md`` §2): a shot as a skeleton sampled per frame.

Under the default prim (a ``SkelRoot``, the character) a ``Skeleton`` holds the rig's joints
(paths of escaped joint names, parents first), their rest and bind transforms; a
``SkelAnimation`` under it has one time sample per frame of every joint's local
translation, rotation and scale, so usdview, Blender and Houdini play the whole character.
When the rig has a skin its mesh is bound to the skeleton (``SkelBindingAPI``: joint
indices and weights per vertex, the geom bind transform). The avars themselves stay in the
file as well, in the avars layout under the ``RecipeEditorAvars`` scope, so reading our own
file gives the shot back knot for knot.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from recipe_editor.core.rig import Rig, forward_kinematics
from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.skinning import Skin
from recipe_editor.core.ts import Spline
from recipe_editor.io.errors import Problem
from recipe_editor.io.usd import author_avars, joint_to_prim_name
from recipe_editor.io.usd_layout import set_layer_axes

SKELETON = "Skeleton"
ANIMATION = "Animation"
MESH = "Mesh"
#: The scope keeping the shot's own avars (the avars layout) in a UsdSkel file.
AVARS_SCOPE = "RecipeEditorAvars"


def joint_tokens(rig: Rig) -> list[str]:
    """UsdSkel joint paths: each joint's escaped name after its ancestors', ``a/b/c``."""
    paths: dict[str, str] = {}
    for j in rig.joints:
        name = joint_to_prim_name(j.name)
        paths[j.name] = name if j.parent is None else f"{paths[j.parent]}/{name}"
    return [paths[j.name] for j in rig.joints]


def _values(shot: Shot, rig: Rig, times: np.ndarray) -> dict[str, np.ndarray]:
    return shot.sample_keyed([f"{j.name}.{c}" for j in rig.joints for c in j.channels], times)


def sample_times(shot: Shot) -> np.ndarray:
    """The time codes sampled: every whole frame of the shot's range, and its two ends (players
    step through whole frames, so a fractional start must not put every sample between them)."""
    whole = np.arange(np.ceil(shot.start), np.floor(shot.end) + 1.0)
    return np.unique(np.concatenate([[shot.start], whole, [shot.end]]))


def _local(rig: Rig, world: np.ndarray) -> np.ndarray:
    """Local matrices ``(frames, joints, 4, 4)`` from world ones: the parent's inverse times."""
    parents = rig.parents
    local = world.copy()
    child = parents >= 0
    local[:, child] = np.linalg.inv(world[:, parents[child]]) @ world[:, child]
    return local


def _gf_matrices(m: np.ndarray) -> Any:
    """``(n, 4, 4)`` column-vector matrices as a ``VtMatrix4dArray`` (row-vector, transposed)."""
    from pxr import Vt

    return Vt.Matrix4dArray.FromNumpy(np.ascontiguousarray(np.swapaxes(m, -1, -2)))


def _decompose(local: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Translations ``(n, 3)``, unit quaternions ``(n, 4)`` as ``(w, x, y, z)`` and scales
    ``(n, 3)`` of local matrices ``T @ R @ S`` (positive scales)."""
    from scipy.spatial.transform import Rotation

    t = local[:, :3, 3]
    m = local[:, :3, :3]
    s = np.linalg.norm(m, axis=1)
    r = m / s[:, None, :]
    x, y, z, w = Rotation.from_matrix(r).as_quat().T
    return t, np.stack([w, x, y, z], axis=-1), s


def write_skel_layout(layer: Any, root: Any, shot: Shot, rig: Rig) -> None:
    """Author ``shot`` on ``layer`` as UsdSkel under ``root`` (the default prim's spec): the
    skeleton through a stage, then, that stage closed, the avars on the layer alone
    (:func:`~recipe_editor.io.usd.author_avars`: linear in avars and knots)."""
    from pxr import Usd

    set_layer_axes(layer, rig)
    _author_skeleton(Usd.Stage.Open(layer), root.path, shot, rig)
    author_avars(layer, root.path.AppendChild(AVARS_SCOPE), shot.avars.items())


def _author_skeleton(stage: Any, root_path: Any, shot: Shot, rig: Rig) -> None:
    """The skeleton, its animation, the bound mesh and the (empty) avars scope on ``stage``."""
    from pxr import Gf, UsdGeom, UsdSkel, Vt

    root = stage.GetPrimAtPath(root_path)
    root.SetTypeName("SkelRoot")
    skel = UsdSkel.Skeleton.Define(stage, root.GetPath().AppendChild(SKELETON))
    joints = Vt.TokenArray(joint_tokens(rig))
    skel.CreateJointsAttr(joints)
    skel.CreateJointNamesAttr(Vt.TokenArray([joint_to_prim_name(j.name) for j in rig.joints]))
    rest_world = forward_kinematics(rig, {})[0]
    rest_local = _local(rig, rest_world[None])[0]
    skel.CreateRestTransformsAttr(_gf_matrices(rest_local))
    skel.CreateBindTransformsAttr(_gf_matrices(_bind_world(rig, rest_world)))

    anim = UsdSkel.Animation.Define(stage, skel.GetPath().AppendChild(ANIMATION))
    anim.CreateJointsAttr(joints)
    times = sample_times(shot)
    local = _local(rig, forward_kinematics(rig, _values(shot, rig, times)))
    t_attr = anim.CreateTranslationsAttr()
    r_attr = anim.CreateRotationsAttr()
    s_attr = anim.CreateScalesAttr()
    for f, time in enumerate(times.tolist()):
        t, q, s = _decompose(local[f])
        t_attr.Set(Vt.Vec3fArray.FromNumpy(t.astype(np.float32)), time)
        r_attr.Set(Vt.QuatfArray([Gf.Quatf(*row) for row in q.tolist()]), time)
        s_attr.Set(Vt.Vec3hArray.FromNumpy(s.astype(np.float16)), time)
    binding = UsdSkel.BindingAPI.Apply(skel.GetPrim())
    binding.CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    if rig.skin is not None:
        _bind_mesh(stage, root, skel, rig.skin)
    UsdGeom.Scope.Define(stage, root.GetPath().AppendChild(AVARS_SCOPE))


def _bind_world(rig: Rig, rest_world: np.ndarray) -> np.ndarray:
    """Each joint's bind-pose world matrix: the inverse of the skin's inverse bind matrix
    where the skin binds the joint, else its rest world matrix."""
    out = rest_world.copy()
    skin = rig.skin
    if skin is not None:
        for b, j in enumerate(skin.bind_joints.tolist()):
            out[j] = np.linalg.inv(skin.inverse_bind[b])
    return out


def _bind_mesh(stage: Any, root: Any, skel: Any, skin: Skin) -> None:
    """``skin`` as a ``Mesh`` bound to ``skel``: four influences per vertex, indexed
    into the skeleton's joints, its base colour as ``primvars:displayColor`` per vertex."""
    from pxr import Gf, UsdGeom, UsdSkel, Vt

    mesh = UsdGeom.Mesh.Define(stage, root.GetPath().AppendChild(MESH))
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(skin.points.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([3] * len(skin.faces)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(skin.faces.reshape(-1).tolist()))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    color = mesh.CreateDisplayColorPrimvar(UsdGeom.Tokens.vertex)
    color.Set(Vt.Vec3fArray.FromNumpy(skin.colors.astype(np.float32)))
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    indices = skin.bind_joints[skin.influences]
    binding.CreateJointIndicesPrimvar(False, skin.influences.shape[1]).Set(
        Vt.IntArray(indices.reshape(-1).tolist()))
    binding.CreateJointWeightsPrimvar(False, skin.weights.shape[1]).Set(
        Vt.FloatArray(skin.weights.reshape(-1).astype(np.float32).tolist()))
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))


def has_skel_avars(root: Any) -> bool:
    """True for a UsdSkel stage written by :func:`write_skel_layout` (it keeps the avars)."""
    scope = root.GetChild(AVARS_SCOPE)
    return bool(scope) and root.GetTypeName() == "SkelRoot"


def collect_skel_avars(root: Any, file: str, problems: list[Problem]
                       ) -> dict[str, Spline | BakedAvar]:
    """The avars a UsdSkel stage of ours keeps under its ``RecipeEditorAvars`` scope."""
    from recipe_editor.io.usd import collect_avars_under

    return collect_avars_under(root.GetChild(AVARS_SCOPE), file, problems)
