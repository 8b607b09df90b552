"""Regenerate the bundled rigs, example shots and recipes, deterministically.

    .venv/bin/python example_shots/make_examples.py

Writes ``resources/rigs/{fish,tentacle,dino_tail,human_spine}.json``,
``example_shots/{fish_swim_turns,tentacle_wave,dino_tail_walk,spine_breathing}.json``
and ``resources/recipes/{fish_swim,tentacle_wave,dino_tail_walk,spine_breathing}.json``,
plus rigs for the real-animation characters (``qfox_tail``, ``qhusky_tail``, ``qfox_earL``,
``khronosfox_tail``, ``cmu_spine``) so shots imported from those clips can be posed, and
the real character example ``example_shots/fox/`` (:func:`write_fox`): the Quaternius
fox's Gallop clip with the tail recipe ``resources/recipes/fox_gallop_tail.json``
extracted from its Walk clip.
Each shot is rough blocking: one to three hand-animated source avars, keyed
sparsely at the extremes of the motion with curve tangents, the way an animator
blocks a cycle.  The recipes duplicate them down the chain.  Nothing here is
random, so running the script twice writes identical bytes.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from recipe_editor.core.recipe_types import Filter, Ingredient, Recipe, Target
from recipe_editor.core.rig import ALL_CHANNELS, Body, Fin, Joint, Rig, Section
from recipe_editor.core.shot import Shot
from recipe_editor.core.ts import ExtrapMode, Extrapolation, Interp, Knot, Spline
from recipe_editor.io.recipe_json import save_recipe
from recipe_editor.io.rig_json import save_rig
from recipe_editor.io.shots import save_shot
from recipe_editor.resources import EXAMPLE_SHOTS, RESOURCES

FPS = 24.0

# --------------------------------------------------------------------------- keying helpers


def smoothstep(x: np.ndarray | float) -> np.ndarray:
    """0 -> 1 with zero slope at both ends (an animator's ease in / ease out)."""
    x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class Move:
    """A slow move of the base value: from ``start`` to ``end`` frame, by ``delta`` degrees."""

    start: float
    end: float
    delta: float

    def value(self, t: np.ndarray | float) -> np.ndarray:
        return self.delta * smoothstep((np.asarray(t, dtype=float) - self.start)
                                       / (self.end - self.start))

    def slope(self, t: float, h: float = 1e-3) -> float:
        return float((self.value(t + h) - self.value(t - h)) / (2 * h))


def cycle_keys(
    times: Sequence[float],
    amplitude: Callable[[float], float],
    base: Callable[[float], float] = lambda t: 0.0,
    base_slope: Callable[[float], float] = lambda t: 0.0,
    first_sign: float = 1.0,
) -> Spline:
    """A cycle blocked at its extremes: alternating +/- ``amplitude`` around a slowly moving
    ``base``.  At an extreme the cycle itself is flat, so each key's tangent slope is the
    base's slope; tangent widths are a third of the gap to the neighbouring key, as Ts's
    auto-ease gives for evenly spaced keys."""
    times = [float(t) for t in times]
    knots = []
    for i, t in enumerate(times):
        sign = first_sign * (1.0 if i % 2 == 0 else -1.0)
        value = base(t) + sign * amplitude(t)
        pre_w = (t - times[i - 1]) / 3.0 if i > 0 else (times[1] - t) / 3.0
        post_w = (times[i + 1] - t) / 3.0 if i + 1 < len(times) else pre_w
        s = base_slope(t)
        knots.append(Knot(time=t, value=round(value, 3), next_interp=Interp.CURVE,
                          pre_tan_width=round(pre_w, 4), pre_tan_slope=round(s, 4),
                          post_tan_width=round(post_w, 4), post_tan_slope=round(s, 4)))
    return Spline(tuple(knots))


def looping(spline: Spline, pre: ExtrapMode = ExtrapMode.LOOP_REPEAT,
            post: ExtrapMode = ExtrapMode.LOOP_REPEAT) -> Spline:
    """A blocked cycle that keeps cycling outside its keys, as an animator sets up a cycle: the
    joints down the chain read the source ``shift`` frames earlier, so before the first key
    they see the cycle's pre-roll instead of a held pose."""
    return spline.with_(pre_extrap=Extrapolation(pre), post_extrap=Extrapolation(post))


def chain_targets(
    joints: Sequence[str], attr: str, scales: Sequence[float], shifts: Sequence[float],
    offsets: Sequence[float] | None = None,
) -> tuple[Target, ...]:
    """One target per joint down the chain."""
    offsets = offsets if offsets is not None else [0.0] * len(joints)
    return tuple(Target(avar=f"{j}.{attr}", scale=round(s, 3), offset=round(o, 3),
                        shift=round(d, 3))
                 for j, s, d, o in zip(joints, scales, shifts, offsets, strict=True))


# --------------------------------------------------------------------------- the fish

FISH_SPINE = [f"spine{i}" for i in range(1, 7)]
FISH_CHAIN = ["root", *FISH_SPINE, "tail"]


def fish_rig() -> Rig:
    """A reef fish about one unit long, head along +X, Z up; ``root.rz`` is its heading."""
    joints = [Joint("root", None, [0, 0, 0], radius=0.05, channels=ALL_CHANNELS)]
    parent = "root"
    for name in FISH_SPINE:
        joints.append(Joint(name, parent, [-0.11, 0, 0], radius=0.035))
        parent = name
    joints.append(Joint("tail", parent, [-0.1, 0, 0], radius=0.025))
    # The dorsal fin hinges on top of spine2; it swings left and right with rz.
    joints.append(Joint("dorsal", "spine2", [0.0, 0, 0.16], radius=0.02))
    # Pectoral fins: turned so their local X points out of the body and local Y
    # runs along it; then ry flaps the fin up and down (both fins: + is down).
    joints.append(Joint("fin_l", "root", [-0.03, 0.08, -0.05], [0, 0, 90], radius=0.02))
    joints.append(Joint("fin_r", "root", [-0.03, -0.08, -0.05], [0, 0, -90], radius=0.02))
    sections = [
        Section("root", 0.085, 0.165),
        Section("spine1", 0.085, 0.18),
        Section("spine2", 0.075, 0.17),
        Section("spine3", 0.062, 0.14),
        Section("spine4", 0.047, 0.108),
        Section("spine5", 0.033, 0.075),
        Section("spine6", 0.021, 0.045),
        Section("tail", 0.012, 0.028),
    ]
    tail_fin = [[0, 0, 0], [0.0, 0, 0.028], [-0.2, 0, 0.2], [-0.25, 0, 0.15], [-0.14, 0, 0.0],
                [-0.25, 0, -0.15], [-0.2, 0, -0.2], [0.0, 0, -0.028]]
    dorsal_fin = [[0, 0, 0], [0.05, 0, -0.01], [-0.01, 0, 0.13], [-0.1, 0, 0.09],
                  [-0.17, 0, -0.01]]
    pectoral_l = [[0, 0, 0], [0.02, -0.02, 0], [0.12, 0.02, 0], [0.14, 0.07, 0],
                  [0.07, 0.1, 0], [0.0, 0.05, 0]]
    pectoral_r = [[x, -y, z] for x, y, z in pectoral_l]
    fins = [
        Fin("tail_fin", "tail", "tail", tail_fin),
        Fin("dorsal_fin", "dorsal", "dorsal", dorsal_fin),
        Fin("pectoral_l", "fin_l", "pectoral", pectoral_l),
        Fin("pectoral_r", "fin_r", "pectoral", pectoral_r),
    ]
    return Rig(
        name="fish", character="fish",
        description="Reef fish, head along +X, Z up. root.rz is the heading; spine1..spine6 and "
        "tail bend the body left/right (rz); dorsal.rz swings the dorsal fin; fin_l.ry and "
        "fin_r.ry flap the pectoral fins (+ is down).",
        joints=tuple(joints),
        body=Body(shape="fish", sections=tuple(sections), axis="x", nose=0.22, tip=0.0),
        fins=tuple(fins),
    )


#: Frames; the fish strokes every 16 frames (1.5 Hz), blocked at both extremes.
FISH_STROKE = 16.0
FISH_TURNS = (Move(57.0, 113.0, 70.0), Move(153.0, 209.0, -95.0))
FISH_END = 241.0


def _fish_heading(t: float) -> float:
    return float(sum(m.value(t) for m in FISH_TURNS))


def _fish_heading_slope(t: float) -> float:
    return sum(m.slope(t) for m in FISH_TURNS)


def _fish_amplitude(t: float) -> float:
    # The fish strokes harder while it turns.
    push = sum(float(np.sin(np.pi * np.clip((t - m.start) / (m.end - m.start), 0, 1)))
               for m in FISH_TURNS)
    return 9.0 + 4.0 * push


def fish_shot() -> Shot:
    """Ten seconds of a fish swimming, turning left then right: only ``root.rz`` is keyed."""
    times = np.arange(1.0, FISH_END + 0.5, FISH_STROKE / 2.0)
    root = cycle_keys(times, _fish_amplitude, _fish_heading, _fish_heading_slope)
    return Shot(fps=FPS, start=1.0, end=FISH_END, character="fish", avars={"root.rz": root},
                metadata={"description": "Rough blocking: root.rz alone carries the swim strokes "
                          "(every 8 frames, at the extremes) and two slow turns (+70 deg at "
                          "frames 57-113, -95 deg at 153-209).",
                          "generated_by": "example_shots/make_examples.py"})


def fish_recipe() -> Recipe:
    """The talk's three ingredients: the tail down the body, and the two pectoral fins."""
    hp = Filter("highpass", 40.0)
    n = len(FISH_CHAIN) - 1
    tail = Ingredient(
        name="tail", source="root.rz", filter=hp,
        targets=(*chain_targets(FISH_CHAIN[1:], "rz",
                                scales=[0.45 + 0.15 * i for i in range(n)],
                                shifts=[1.5 * (i + 1) for i in range(n)]),
                 Target("dorsal.rz", scale=0.6, offset=0.0, shift=3.0)),
    )
    left = Ingredient("left_fin", "root.rz", filter=hp,
                      targets=(Target("fin_l.ry", scale=-0.9, offset=12.0, shift=2.0),))
    right = Ingredient("right_fin", "root.rz", filter=hp,
                       targets=(Target("fin_r.ry", scale=0.9, offset=12.0, shift=2.0),))
    return Recipe(
        name="fish_swim", character="fish",
        description="Swim strokes travel down the body with growing lag and growing swing; "
        "the pectoral fins row in opposition. The high-pass (40 frames, between the 16-frame "
        "stroke and the turns) keeps the turns on the root so the tail does not spiral.",
        ingredients=(tail, left, right),
    )


# --------------------------------------------------------------------------- the tentacle

TENTACLE_SEGMENTS = [f"seg{i}" for i in range(1, 14)]


def tentacle_rig() -> Rig:
    """An octopus arm of 14 joints along +X, tapering from 0.11 to 0.012 units."""
    joints = [Joint("base", None, [0, 0, 0], radius=0.06,
                    channels=ALL_CHANNELS)]
    parent = "base"
    lengths = np.linspace(0.13, 0.07, len(TENTACLE_SEGMENTS))
    for name, length in zip(TENTACLE_SEGMENTS, lengths, strict=True):
        joints.append(Joint(name, parent, [round(float(length), 4), 0, 0], radius=0.03))
        parent = name
    chain = ["base", *TENTACLE_SEGMENTS]
    radii = np.linspace(0.11, 0.015, len(chain)) ** 1.0
    sections = [Section(j, round(float(r), 4), round(float(r), 4)) for j, r in zip(chain, radii,
                                                                                   strict=True)]
    return Rig(
        name="tentacle", character="tentacle",
        description="Octopus tentacle along +X, Z up: base + seg1..seg13. rz sweeps a joint "
        "sideways, ry curls it up (-) or down (+).",
        joints=tuple(joints),
        body=Body(shape="tube", sections=tuple(sections), axis="x", nose=0.0, tip=0.05),
    )


def tentacle_shot() -> Shot:
    """An arm waving side to side (base.rz, every 1.5 s) while it slowly lifts and lowers
    (base.ry)."""
    end = 193.0
    wave = looping(cycle_keys(np.arange(1.0, end + 0.5, 18.0), lambda t: 14.0))
    lift_times = [1.0, 49.0, 109.0, 161.0, end]
    lift = looping(cycle_keys(lift_times, lambda t: 8.0, base=lambda t: -4.0, first_sign=-1.0))
    return Shot(fps=FPS, start=1.0, end=end, character="tentacle",
                avars={"base.rz": wave, "base.ry": lift},
                metadata={"description": "Rough blocking: base.rz waves (keys every 18 frames), "
                          "base.ry lifts and lowers the arm on four slow keys.",
                          "generated_by": "example_shots/make_examples.py"})


def tentacle_recipe() -> Recipe:
    n = len(TENTACLE_SEGMENTS)
    wave = Ingredient("wave", "base.rz", targets=chain_targets(
        TENTACLE_SEGMENTS, "rz", scales=[0.5 + 0.06 * i for i in range(n)],
        shifts=[2.5 * (i + 1) for i in range(n)]))
    # A resting curl (offsets) that deepens toward the tip, riding on the lift.
    curl = Ingredient("curl", "base.ry", targets=chain_targets(
        TENTACLE_SEGMENTS, "ry", scales=[0.3 + 0.05 * i for i in range(n)],
        shifts=[3.0 * (i + 1) for i in range(n)],
        offsets=[1.0 + 0.6 * i for i in range(n)]))
    return Recipe(
        name="tentacle_wave", character="tentacle",
        description="The wave travels out to the tip, slower and wider; the arm curls "
        "more toward the tip and follows the lift with lag.",
        ingredients=(wave, curl),
    )


# --------------------------------------------------------------------------- the dinosaur tail

DINO_TAIL = [f"tail{i}" for i in range(1, 11)]


def dino_rig() -> Rig:
    """A big theropod's hips and ten-joint tail along -X, Z up."""
    joints = [Joint("hips", None, [0, 0, 1.6], radius=0.15,
                    channels=ALL_CHANNELS)]
    parent = "hips"
    lengths = np.linspace(0.42, 0.28, len(DINO_TAIL))
    for name, length in zip(DINO_TAIL, lengths, strict=True):
        joints.append(Joint(name, parent, [-round(float(length), 4), 0, 0], radius=0.08))
        parent = name
    chain = ["hips", *DINO_TAIL]
    widths = np.linspace(0.42, 0.05, len(chain))
    heights = np.linspace(0.5, 0.06, len(chain))
    sections = [Section(j, round(float(w), 4), round(float(h), 4))
                for j, w, h in zip(chain, widths, heights, strict=True)]
    return Rig(
        name="dino_tail", character="dino_tail",
        description="Theropod hips (1.6 units up) and a ten-joint tail along -X, Z up. rz swings "
        "a joint left/right; ry lifts it (+) or drops it (-).",
        joints=tuple(joints),
        body=Body(shape="tube", sections=tuple(sections), axis="x", nose=0.35, tip=0.25),
    )


def dino_shot() -> Shot:
    """A heavy walk: the hips sway once per stride (40 frames) and pitch twice (every step)."""
    end = 161.0
    sway = looping(cycle_keys(np.arange(1.0, end + 0.5, 20.0), lambda t: 5.0))
    pitch = looping(cycle_keys(np.arange(1.0, end + 0.5, 10.0), lambda t: 2.0,
                               base=lambda t: 1.0, first_sign=-1.0))
    return Shot(fps=FPS, start=1.0, end=end, character="dino_tail",
                avars={"hips.rz": sway, "hips.ry": pitch},
                metadata={"description": "Rough blocking of a walk: hips.rz sways +/-5 deg per "
                          "40-frame stride, hips.ry pitches +/-2 deg per 20-frame step.",
                          "generated_by": "example_shots/make_examples.py"})


def dino_recipe() -> Recipe:
    n = len(DINO_TAIL)
    sway = Ingredient("sway", "hips.rz", targets=chain_targets(
        DINO_TAIL, "rz", scales=[0.6 + 0.1 * i for i in range(n)],
        shifts=[2.0 * (i + 1) for i in range(n)]))
    bob = Ingredient("bob", "hips.ry", targets=chain_targets(
        DINO_TAIL, "ry", scales=[0.5 + 0.1 * i for i in range(n)],
        shifts=[1.5 * (i + 1) for i in range(n)],
        offsets=[0.6] * n))
    return Recipe(
        name="dino_tail_walk", character="dino_tail",
        description="Two axes, two ingredients: the side sway and the step bounce both "
        "travel down the tail, lagging and widening toward the tip; the tail is held up "
        "a little (offsets) against its weight.",
        ingredients=(sway, bob),
    )


# --------------------------------------------------------------------------- the human spine

VERTEBRAE = [f"spine{i}" for i in range(1, 6)]


def spine_rig() -> Rig:
    """A standing human's pelvis, five vertebra joints, neck and head, up +Z, facing +X."""
    joints = [Joint("pelvis", None, [0, 0, 1.0], radius=0.06,
                    channels=ALL_CHANNELS)]
    parent = "pelvis"
    for name, length in zip(VERTEBRAE, [0.1, 0.1, 0.1, 0.095, 0.09], strict=True):
        joints.append(Joint(name, parent, [0, 0, length], radius=0.035))
        parent = name
    joints.append(Joint("neck", parent, [0, 0, 0.11], radius=0.03))
    joints.append(Joint("head", "neck", [0, 0, 0.1], radius=0.04))
    sizes = {"pelvis": (0.13, 0.1), "spine1": (0.12, 0.09), "spine2": (0.12, 0.09),
             "spine3": (0.14, 0.1), "spine4": (0.16, 0.11), "spine5": (0.15, 0.1),
             "neck": (0.05, 0.05), "head": (0.085, 0.1)}
    # Axis z: a section's width lies along x (front-back), its height along y (side to side).
    sections = [Section(j, w, h) for j, (h, w) in sizes.items()]
    return Rig(
        name="human_spine", character="human_spine",
        description="Human torso up +Z, facing +X: pelvis, spine1..spine5, neck, head. ry bends "
        "a joint forward (+) or back (-); rx bends it sideways; rz twists it.",
        joints=tuple(joints),
        body=Body(shape="tube", sections=tuple(sections), axis="z", nose=0.0, tip=0.13),
    )


def spine_shot() -> Shot:
    """Calm breathing, about 16 breaths a minute, not quite regular: spine1.ry alone."""
    # Inhale extends the spine a little (ry < 0), exhale lets it settle forward.
    times = [1.0, 41.0, 92.0, 131.0, 185.0, 226.0]
    # Breaths are not regular, so the keys do not close a loop: before the first key the
    # breathing is mirrored (the first key is an extreme, so the mirror is smooth).
    breath = looping(cycle_keys(times, lambda t: 0.6, base=lambda t: 0.2, first_sign=1.0),
                     pre=ExtrapMode.LOOP_OSCILLATE, post=ExtrapMode.LOOP_OSCILLATE)
    return Shot(fps=FPS, start=1.0, end=226.0, character="human_spine",
                avars={"spine1.ry": breath},
                metadata={"description": "Rough blocking: spine1.ry keyed at the end of each "
                          "exhale and inhale (about 3.8 s a breath).",
                          "generated_by": "example_shots/make_examples.py"})


def spine_recipe() -> Recipe:
    chain = [*VERTEBRAE[1:], "neck", "head"]
    n = len(chain)
    ing = Ingredient("breath", "spine1.ry", targets=chain_targets(
        chain, "ry", scales=[0.6 + 0.12 * i for i in range(n)],
        shifts=[2.0 * (i + 1) for i in range(n)]))
    return Recipe(
        name="spine_breathing", character="human_spine",
        description="Each breath rolls up the spine into the neck and head, a little later "
        "and a little wider at each joint.",
        ingredients=(ing,),
    )


# --------------------------------------------------------------------------- real-chain rigs


def _chain_rig(character: str, joints: Sequence[str], lengths: Sequence[float],
               radii: Sequence[float], rest: Sequence[float], description: str,
               tip: float) -> Rig:
    """A straight chain whose bones run along local +Y (as Blender and glTF bones do), turned
    at its root by ``rest``; its rx/ry/rz are then about each bone's own rest axes, the way the
    real-chains CSVs measure them (rest-relative, R = Rz @ Ry @ Rx)."""
    out = [Joint(joints[0], None, [0, 0, 0], rest, radius=max(radii[0] * 0.4, 0.006))]
    for parent, name, length, r in zip(joints[:-1], joints[1:], lengths, radii[1:], strict=True):
        out.append(Joint(name, parent, [0, round(length, 4), 0], radius=max(r * 0.4, 0.006)))
    sections = [Section(j, round(r, 4), round(r, 4)) for j, r in zip(joints, radii, strict=True)]
    return Rig(name=character, character=character, description=description,
               joints=tuple(out),
               body=Body(shape="tube", sections=tuple(sections), axis="y", nose=0.0, tip=tip),
               metadata={"proportions": "approximate: the real-chains data set holds rotations "
                         "only, so bone lengths and thickness are estimates and the rest "
                         "pose is straight"})


#: Rigs for the characters of tests/data/real-chains (README there: provenance and
#: licences), so a shot imported from those CSVs can be posed: the chains' joint names as the
#: CSV headers spell them, with the static leading joint the CSVs leave out.
def real_chain_rigs() -> list[Rig]:
    # Tails point backward: local +Y onto world -X, local Z stays up, so rz swings the tail
    # sideways and rx lifts or drops it.  Ears and the spine point up: local +Y onto world +Z.
    back, up = [0.0, 0.0, 90.0], [90.0, 0.0, 0.0]
    fox = [f"Tail{i}" for i in range(1, 9)]
    husky = [f"Tail{i}" for i in range(1, 7)]
    ear = [f"Ear{i}.L" for i in range(1, 5)]
    khronos = ["b_Tail01_012", "b_Tail02_013", "b_Tail03_014"]
    cmu = ["Hips", "LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head"]
    return [
        _chain_rig("qfox_tail", fox, np.linspace(0.11, 0.07, 7).tolist(),
                   [0.035, 0.05, 0.065, 0.075, 0.075, 0.065, 0.05, 0.03],
                   back, "Quaternius fox (CC0), tail Tail1..Tail8 along -X, Z up: rz sways, "
                   "rx lifts.", tip=0.06),
        _chain_rig("qhusky_tail", husky, np.linspace(0.12, 0.08, 5).tolist(),
                   [0.04, 0.05, 0.055, 0.05, 0.04, 0.025],
                   back, "Quaternius husky (CC0), tail Tail1..Tail6 along -X, Z up: rz sways, "
                   "rx lifts.", tip=0.05),
        _chain_rig("qfox_earL", ear, [0.05, 0.045, 0.04],
                   [0.045, 0.035, 0.022, 0.01],
                   up, "Quaternius fox (CC0), left ear Ear1.L..Ear4.L pointing up +Z: rx tips "
                   "it forward and back.", tip=0.02),
        _chain_rig("khronosfox_tail", khronos, [0.2, 0.18],
                   [0.06, 0.07, 0.045],
                   back, "Khronos glTF sample Fox (animation CC-BY 4.0 @tomkranis), tail "
                   "b_Tail01_012..b_Tail03_014 along -X, Z up.", tip=0.12),
        _chain_rig("cmu_spine", cmu, [0.1, 0.12, 0.12, 0.12, 0.06, 0.1],
                   [0.12, 0.11, 0.12, 0.14, 0.05, 0.045, 0.09],
                   up, "CMU mocap subject 01 spine, Hips..Head up +Z: rx bends forward and "
                   "back.", tip=0.12),
    ]


# --------------------------------------------------------------------------- writing

#: (rig, shot, recipe, shot file stem, recipe file stem) for every example.
EXAMPLES = (
    (fish_rig, fish_shot, fish_recipe, "fish_swim_turns", "fish_swim"),
    (tentacle_rig, tentacle_shot, tentacle_recipe, "tentacle_wave", "tentacle_wave"),
    (dino_rig, dino_shot, dino_recipe, "dino_tail_walk", "dino_tail_walk"),
    (spine_rig, spine_shot, spine_recipe, "spine_breathing", "spine_breathing"),
)


def write_all(shots_dir: Path = EXAMPLE_SHOTS, resources: Path = RESOURCES) -> list[Path]:
    """Write every rig, shot and recipe; returns the paths written."""
    written = []
    (resources / "rigs").mkdir(parents=True, exist_ok=True)
    (resources / "recipes").mkdir(parents=True, exist_ok=True)
    shots_dir.mkdir(parents=True, exist_ok=True)
    for make_rig, make_shot, make_recipe, shot_stem, recipe_stem in EXAMPLES:
        rig = make_rig()
        rig_path = resources / "rigs" / f"{rig.character}.json"
        save_rig(rig, rig_path)
        shot = make_shot()
        shot_path = shots_dir / f"{shot_stem}.json"
        save_shot(replace(shot, name=shot_stem), shot_path)
        recipe_path = resources / "recipes" / f"{recipe_stem}.json"
        save_recipe(make_recipe(), recipe_path)
        written += [rig_path, shot_path, recipe_path]
    for rig in real_chain_rigs():
        rig_path = resources / "rigs" / f"{rig.character}.json"
        save_rig(rig, rig_path)
        written.append(rig_path)
    return written


#: The real character example: the artist's file (CC0, see ``fox/README.md``), the clip the
#: shot holds, the clip the recipe is learnt from, and the body sway that drives the tail.
FOX_FILE = "quaternius_fox.glb"
FOX_SHOT, FOX_RECIPE = "fox_gallop", "fox_gallop_tail"
FOX_SOURCE = "Torso2.rz"
FOX_TARGETS = tuple(f"Tail{i}.rz" for i in range(2, 9))


def fox_example(glb: Path) -> tuple[Shot, Rig, Recipe]:
    """The fox's Gallop as a looping shot (every key baked), its rig, and the tail recipe
    extracted from its Walk: the tail sways after the body (``Torso2.rz``), later and wider
    down the chain. Both clips are one cycle, so both shots loop."""
    from recipe_editor.core.extraction import extract_ingredient
    from recipe_editor.io.character import clip_shot, looping_shot, read_character

    character = read_character(glb)
    # Each clip closes its loop with its first pose again: one cycle is every key but that.
    walk = looping_shot(clip_shot(character, "Walk"))
    # The walk's sway cycle is 32 frames: the tail lags the body by about a quarter of it.
    extraction = extract_ingredient(walk, FOX_SOURCE, list(FOX_TARGETS), min_shift=0.0,
                                    max_shift=14.0, name="tail_sway")
    recipe = Recipe(name=FOX_RECIPE, ingredients=(extraction.ingredient,),
                    character=character.rig.character,
                    description="Extracted from the Quaternius fox's Walk clip: the tail "
                    "(Tail2-Tail8.rz) sways after the body's Torso2.rz.")
    gallop = looping_shot(clip_shot(character, "Gallop"))
    rig = character.rig
    rig_file = f"{rig.name}.rig.json"
    if rig.skin is not None:
        rig = replace(rig, skin=replace(rig.skin, source=glb.name))
    metadata = {**gallop.metadata, "source": {**gallop.metadata["source"], "file": glb.name},
                "rig": rig_file, "recipe": FOX_RECIPE,
                "credit": "Fox by Quaternius, Ultimate Animated Animal Pack (CC0 1.0)"}
    shot = replace(gallop, name=FOX_SHOT, metadata=metadata)
    return shot, rig, recipe


def write_fox(shots_dir: Path = EXAMPLE_SHOTS, resources: Path = RESOURCES,
              glb: Path | None = None) -> list[Path]:
    """Write the fox example's shot and rig into ``shots_dir/fox/`` (beside the artist's
    file, copied there when ``glb`` is another) and its recipe; returns the paths written."""
    import shutil

    folder = shots_dir / "fox"
    folder.mkdir(parents=True, exist_ok=True)
    source = glb or EXAMPLE_SHOTS / "fox" / FOX_FILE
    if source.resolve() != (folder / FOX_FILE).resolve():
        shutil.copyfile(source, folder / FOX_FILE)
    shot, rig, recipe = fox_example(folder / FOX_FILE)
    rig_path = folder / shot.metadata["rig"]
    save_rig(rig, rig_path)
    shot_path = folder / f"{FOX_SHOT}.json"
    save_shot(shot, shot_path)
    (resources / "recipes").mkdir(parents=True, exist_ok=True)
    recipe_path = resources / "recipes" / f"{FOX_RECIPE}.json"
    save_recipe(recipe, recipe_path)
    return [shot_path, rig_path, recipe_path]


if __name__ == "__main__":
    for p in [*write_all(), *write_fox()]:
        print(p, file=sys.stderr)
