"""Avars by joint in the rig's hierarchy: the Curves list's groups, extraction's chain order,
static channels."""

from __future__ import annotations

import numpy as np

from recipe_editor.core.rig import Joint, Rig
from recipe_editor.model.hierarchy import (
    avar_groups,
    chain_order,
    depth_first,
    hierarchy_order,
    joint_of,
    static_avars,
)


def tailed_rig() -> Rig:
    """root -> spine -> tail1 -> tail2 -> tail3, and a fin on the spine, listed out of depth
    order (the fin before the tail) as files do."""
    return Rig("beast", (
        Joint("root", None, offset=[0, 0, 0]),
        Joint("spine", "root", offset=[1, 0, 0]),
        Joint("fin", "spine", offset=[0, 1, 0]),
        Joint("tail1", "spine", offset=[1, 0, 0]),
        Joint("tail2", "tail1", offset=[2, 0, 0]),
        Joint("tail3", "tail2", offset=[1, 0, 0]),
        Joint("Ear2.L", "root", offset=[0, 0, 1]),
    ))


def test_joint_of_splits_at_the_last_dot() -> None:
    assert joint_of("Ear2.L.rz") == "Ear2.L"
    assert joint_of("tail1.tx") == "tail1"
    assert joint_of("weight") == "weight"


def test_groups_follow_the_hierarchy_depth_first_channels_translate_then_rotate() -> None:
    rig = tailed_rig()
    assert [(rig.joints[j].name, d) for j, d in depth_first(rig)] == [
        ("root", 0), ("spine", 1), ("fin", 2), ("tail1", 2), ("tail2", 3), ("tail3", 4),
        ("Ear2.L", 1)]
    names = ["tail3.rz", "root.rz", "Ear2.L.ry", "tail1.rz", "root.tx", "tail1.rx",
             "mocap.weight", "fin.ry", "root.extra"]
    groups = avar_groups(names, rig)
    assert [(g.joint, g.depth, g.avars, g.in_rig) for g in groups] == [
        ("root", 0, ("root.tx", "root.rz", "root.extra"), True),
        ("fin", 2, ("fin.ry",), True),
        ("tail1", 2, ("tail1.rx", "tail1.rz"), True),
        ("tail3", 4, ("tail3.rz",), True),
        ("Ear2.L", 1, ("Ear2.L.ry",), True),
        ("mocap", 0, ("mocap.weight",), False),
    ]
    assert hierarchy_order(names, rig)[:3] == ["root.tx", "root.rz", "root.extra"]
    # Without a rig every joint is a group of its own, in the order its first avar comes.
    assert [g.joint for g in avar_groups(names, None)] == [
        "tail3", "root", "Ear2.L", "tail1", "mocap", "fin"]


def test_chain_order_goes_down_from_the_source_then_across_then_unknown_joints() -> None:
    rig = tailed_rig()
    ticked = ["unknown.rz", "tail3.rz", "root.rz", "tail1.rz", "fin.rz", "tail2.rz",
              "spine.ry"]
    assert chain_order(rig, "spine.rz", ticked) == [
        "spine.ry",                        # the source's own joint
        "fin.rz", "tail1.rz",             # one bone below (depth-first order between them)
        "tail2.rz", "tail3.rz",
        "root.rz",                         # above the source: after every joint below it
        "unknown.rz",                      # not in the rig: last, as ticked
    ]
    # No rig, or a source the rig lacks: the order ticked.
    assert chain_order(None, "spine.rz", ticked) == ticked
    assert chain_order(rig, "nowhere.rz", ticked) == ticked


def test_static_avars_by_channel_kind_and_the_rig_size() -> None:
    rig = tailed_rig()  # longest offset 2: translations within 2e-6 are static
    names = ["a.rz", "b.rz", "c.tx", "d.tx", "e.ry"]
    t = np.linspace(0.0, 1.0, 11)
    values = np.stack([
        5.0 + 0.0 * t,            # constant
        5.0 + 2e-3 * t,           # moves 2e-3 degree: not static
        1e-6 * t,                 # moves 1e-6 units: static
        1e-5 * t,                 # 1e-5 units: moves
        np.full(t.size, np.nan),  # nothing to read: static
    ])
    assert static_avars(names, values, rig) == {"a.rz", "c.tx", "e.ry"}
    assert static_avars([], np.zeros((0, 3)), rig) == set()
