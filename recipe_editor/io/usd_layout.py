"""The USD joint layout (``docs/spec/interchange.md`` §3): a shot with a rig as animated joints.

Every joint of the rig is an ``Xform`` prim, nested as the rig's hierarchy under the stage's
default prim (the character, also an ``Xform``). Its local transform is
``T(offset + t) * R_rest * Rz * Ry * Rx * S_rest``, written as the xform ops

    xformOp:translate:rest, xformOp:translateX/Y/Z, xformOp:orient:rest, xformOp:rotateZ/Y/X,
    xformOp:scale:rest (only for a joint whose rest scale is not 1)

where the channel ops are present only for the avars the shot has. A keyframed avar is its
op's spline (knot for knot), a baked one its time samples, so any tool that evaluates
``UsdGeomXformable`` at a time code poses the character with no knowledge of Recipe Editor.
Avars that are no transform channel of a rig joint keep the version-1 layout: a custom
``double`` attribute on the joint prim, or on a prim at the avar's own path when the rig
has no such joint.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from recipe_editor.core.rig import Joint, Rig, euler_matrices
from recipe_editor.core.shot import BakedAvar, Shot
from recipe_editor.core.ts import Spline
from recipe_editor.io.errors import Problem
from recipe_editor.io.usd import (
    author_avar,
    author_avars,
    avar_prim_path,
    collect_attributes,
    joint_to_prim_name,
    prim_name_to_joint,
    read_avar,
)

REST_TRANSLATE = "xformOp:translate:rest"
REST_ORIENT = "xformOp:orient:rest"
REST_SCALE = "xformOp:scale:rest"
#: Channel -> the op attribute carrying it.
CHANNEL_OPS = {
    "tx": "xformOp:translateX", "ty": "xformOp:translateY", "tz": "xformOp:translateZ",
    "rz": "xformOp:rotateZ", "ry": "xformOp:rotateY", "rx": "xformOp:rotateX",
}
OP_CHANNELS = {op: c for c, op in CHANNEL_OPS.items()}
_TRANSLATE_ORDER = ("tx", "ty", "tz")
_ROTATE_ORDER = ("rz", "ry", "rx")


def rest_quaternion(joint: Joint) -> tuple[float, float, float, float]:
    """The joint's rest rotation ``Rz * Ry * Rx`` as a unit quaternion ``(w, x, y, z)``."""
    from scipy.spatial.transform import Rotation

    m = euler_matrices(*joint.rest_rotation)
    x, y, z, w = Rotation.from_matrix(m).as_quat()
    return float(w), float(x), float(y), float(z)


def up_axis(rig: Rig) -> str:
    """``"Y"`` or ``"Z"``: the rig's ``metadata["up_axis"]`` (a glTF character is Y-up),
    default Z."""
    return "Y" if str(rig.metadata.get("up_axis", "Z")).upper() == "Y" else "Z"


def set_layer_axes(layer: Any, rig: Rig) -> None:
    """``upAxis`` from :func:`up_axis` and ``metersPerUnit`` 1 (glTF's metres; our rigs'), as
    ``UsdGeom.SetStageUpAxis`` and ``SetStageMetersPerUnit`` author them."""
    from pxr import UsdGeom

    layer.pseudoRoot.SetInfo(UsdGeom.Tokens.upAxis, up_axis(rig))
    layer.pseudoRoot.SetInfo(UsdGeom.Tokens.metersPerUnit, 1.0)


def joint_paths(rig: Rig, root_path: Any) -> dict[str, Any]:
    """Each joint's prim path: nested as the rig's hierarchy under ``root_path``."""
    paths: dict[str, Any] = {}
    for j in rig.joints:
        parent = root_path if j.parent is None else paths[j.parent]
        paths[j.name] = parent.AppendChild(joint_to_prim_name(j.name))
    return paths


def _is_op_avar(joint: Joint, channel: str, avar: Spline | BakedAvar) -> bool:
    # An avar with no knot or sample has no value to pose a joint with (OpenUSD would read
    # the op as missing): it stays a custom attribute.
    empty = avar.times.size == 0 if isinstance(avar, BakedAvar) else not avar.knots
    return channel in joint.channels and not empty


def write_joint_layout(layer: Any, root: Any, shot: Shot, rig: Rig) -> None:
    """Author ``shot`` on ``layer`` as ``rig``'s joints under ``root`` (the default prim's spec).

    The specs are those ``UsdGeom.Xform.Define`` and its ``Add...Op`` calls author, in their
    order, made on the layer in one change block so the cost grows linearly with avars and
    knots. Raises ``ValueError``, authoring nothing, when an avar of a joint the rig lacks
    would land on a joint prim (its path is a joint's), which reading back could not tell
    apart.
    """
    from pxr import Gf, Sdf, Vt

    paths = joint_paths(rig, root.path)
    joint_prims = {p: name for name, p in paths.items()}
    custom: dict[str, list[str]] = {}
    handled: set[str] = set()
    for j in rig.joints:
        for c in j.channels:
            name = f"{j.name}.{c}"
            avar = shot.avars.get(name)
            if avar is not None and _is_op_avar(j, c, avar):
                handled.add(name)
    for name in shot.avars:
        if name not in handled:
            joint = name.rpartition(".")[0]
            if joint in paths:
                custom.setdefault(joint, []).append(name)
                handled.add(name)
    others = [(name, avar) for name, avar in shot.avars.items() if name not in handled]
    for name, _ in others:
        prim_path, _ = avar_prim_path(root.path, name)
        if prim_path in joint_prims:
            raise ValueError(f"avar {name!r} would be written on joint {joint_prims[prim_path]!r}"
                             "'s prim; rename it or write the 'avars' USD layout")

    set_layer_axes(layer, rig)
    root.typeName = "Xform"
    types = Sdf.ValueTypeNames
    with Sdf.ChangeBlock():
        for j in rig.joints:
            parent = layer.GetPrimAtPath(paths[j.name].GetParentPath())
            prim = Sdf.PrimSpec(parent, paths[j.name].name, Sdf.SpecifierDef, "Xform")
            ops = _XformOps(prim)
            ops.add(REST_TRANSLATE, types.Double3).default = Gf.Vec3d(*j.offset.tolist())
            for c in _TRANSLATE_ORDER:
                _author_channel(ops, j, c, shot)
            w, x, y, z = rest_quaternion(j)
            ops.add(REST_ORIENT, types.Quatd).default = Gf.Quatd(w, x, y, z)
            for c in _ROTATE_ORDER:
                _author_channel(ops, j, c, shot)
            if np.any(j.rest_scale != 1.0):
                ops.add(REST_SCALE, types.Double3).default = Gf.Vec3d(*j.rest_scale.tolist())
            ops.order.default = Vt.TokenArray(ops.names)
            for name in custom.get(j.name, ()):
                attr = Sdf.AttributeSpec(prim, name.rpartition(".")[2], types.Double,
                                         Sdf.VariabilityVarying, True)
                author_avar(attr, shot.avars[name])
    author_avars(layer, root.path, others)


class _XformOps:
    """A joint prim spec's xform op attributes, and its ``xformOpOrder`` made after the first
    op as ``UsdGeom.Xformable.AddXformOp`` makes it (its value is set once, at the end)."""

    def __init__(self, prim: Any) -> None:
        self.prim = prim
        self.names: list[str] = []
        self.order: Any = None

    def add(self, name: str, type_name: Any) -> Any:
        from pxr import Sdf, UsdGeom

        attr = Sdf.AttributeSpec(self.prim, name, type_name, Sdf.VariabilityVarying, False)
        self.names.append(name)
        if self.order is None:
            self.order = Sdf.AttributeSpec(self.prim, UsdGeom.Tokens.xformOpOrder,
                                           Sdf.ValueTypeNames.TokenArray,
                                           Sdf.VariabilityUniform, False)
        return attr


def _author_channel(ops: _XformOps, joint: Joint, channel: str, shot: Shot) -> None:
    """Channel ``channel``'s op on ``joint``'s prim, carrying its avar, when it poses it."""
    from pxr import Sdf

    avar = shot.avars.get(f"{joint.name}.{channel}")
    if avar is not None and _is_op_avar(joint, channel, avar):
        author_avar(ops.add(CHANNEL_OPS[channel], Sdf.ValueTypeNames.Double), avar)


def is_joint_prim(prim: Any) -> bool:
    """True for a prim of the joint layout: its xform ops start with the rest offset."""
    from pxr import UsdGeom

    if not prim.IsA(UsdGeom.Xformable):
        return False
    order = prim.GetAttribute("xformOpOrder")
    ops = list(order.Get() or []) if order else []
    return bool(ops) and ops[0] == REST_TRANSLATE


def has_joint_layout(root: Any) -> bool:
    """True when some prim under ``root`` is a joint of the joint layout."""
    from pxr import Usd

    return any(is_joint_prim(p) for p in Usd.PrimRange(root) if p != root)


def collect_layout_avars(root: Any, file: str, problems: list[Problem]
                         ) -> dict[str, Spline | BakedAvar]:
    """Every avar of a shot stage in whichever layout it is: our UsdSkel file's kept avars,
    the joint layout's, or version 1's."""
    from recipe_editor.io.usd import collect_avars_under
    from recipe_editor.io.usd_skel_layout import collect_skel_avars, has_skel_avars

    if has_skel_avars(root):
        return collect_skel_avars(root, file, problems)
    if has_joint_layout(root):
        return collect_joint_avars(root, file, problems)
    return collect_avars_under(root, file, problems)


def collect_joint_avars(root: Any, file: str, problems: list[Problem]
                        ) -> dict[str, Spline | BakedAvar]:
    """Every avar of a joint-layout stage: the channel ops of joint prims (``joint.rz``),
    their custom ``double`` attributes, and version-1 attributes on other prims."""
    from pxr import Usd, UsdGeom

    found: dict[str, Spline | BakedAvar] = {}
    root_path = root.GetPath()
    for prim in Usd.PrimRange(root):
        if prim == root:
            continue
        if not is_joint_prim(prim):
            rel = prim.GetPath().MakeRelativePath(root_path).pathString.split("/")
            collect_attributes(prim, "/".join(prim_name_to_joint(s) for s in rel), file,
                               problems, found)
            continue
        joint = prim_name_to_joint(prim.GetName())
        ops = UsdGeom.Xformable(prim).GetOrderedXformOps()
        for op in ops:
            channel = OP_CHANNELS.get(op.GetOpName())
            if channel is None:
                continue
            avar = read_avar(op.GetAttr(), file, problems)
            if avar is not None:
                found[f"{joint}.{channel}"] = avar
        collect_attributes(prim, joint, file, problems, found, custom_only=True)
    return found


def joint_layout_world(stage: Any, rig: Rig, times: np.ndarray) -> np.ndarray:
    """World matrices ``(frames, joints, 4, 4)`` of ``rig``'s joints as OpenUSD's own
    ``UsdGeom.XformCache`` computes them on a joint-layout stage (column-vector convention)."""
    from pxr import UsdGeom

    paths = joint_paths(rig, stage.GetDefaultPrim().GetPath())
    prims = [stage.GetPrimAtPath(paths[j.name]) for j in rig.joints]
    out = np.empty((len(times), len(prims), 4, 4))
    for f, t in enumerate(np.asarray(times, dtype=float).tolist()):
        cache = UsdGeom.XformCache(t)
        for j, prim in enumerate(prims):
            # Gf matrices are row-vector: transpose to ours.
            out[f, j] = np.array(cache.GetLocalToWorldTransform(prim)).T
    return out
