"""Help > Getting Started: the editor in five minutes."""

from __future__ import annotations

GETTING_STARTED = """
<h2>Recipe Editor in five minutes</h2>
<p>The <b>white</b> curve is a hand-keyed <i>source</i> avar (a fish's <code>root.rz</code>);
the <b>coloured</b> curves are the <i>targets</i> the recipe authors from it, cyan at the
head to magenta at the tail. Targets are <i>driven</i>: their shape comes from the source
and their ingredient's scale, offset and shift, never from keys of their own.</p>
<ol>
<li><b>Select keys.</b> Click a key; Shift+click adds, Ctrl+click toggles, a drag on empty
space draws a marquee. Click a curve to select it (its table row lights up).</li>
<li><b>Move them.</b> Drag a selected key: every selected key moves, the targets and the 3D
view follow while you drag, and the whole drag is one undo step (Ctrl+Z). Shift locks one
axis; Escape or a right-click cancels. Arrow keys nudge by a frame or a value step. Keys
snap to whole frames (Key &gt; Snap to Frames, or the toolbar).</li>
<li><b>Retime.</b> Select the swim's keys, Key &gt; Scale Keys… and set the time to 80 %:
the swim plays 25 % faster and every target follows. Or press R and drag a selected key
(W goes back to moving).</li>
<li><b>Tune the chain.</b> In the Ingredients table, Shift/Ctrl+click several targets and
type into one of their numbers: a value sets them all, <code>+=2</code> or
<code>*1.1</code> changes each from its own value, spinning moves them all. Chain ▾
distributes a field from the first to the last selected target, or reverses it.</li>
<li><b>Filter.</b> A high-pass keeps the fast strokes and drops the slow turns; a ⚠ beside
the cutoff says when it is shorter than the strokes themselves.</li>
<li><b>Your own character.</b> Open a glTF, BVH or UsdSkel file (File &gt; Open Shot). The
Curves list holds its avars under their joints, top of the rig first, with the channels
that never move left out (tick <i>Static</i> to list them); type in the filter box
(<code>Tail .rz</code>) to narrow it. Select joints or avars there, or click a joint in
the 3D view (Shift adds, Ctrl toggles), and their curves are drawn. Select a chain of
joints, right-click and choose <i>Extract Recipe from Selection</i>: the first joint is the
source, the others the targets, in order down the chain.</li>
<li><b>Navigate.</b> Middle-drag or Alt+drag pans, the wheel or a right-drag zooms, F frames
the selection and A everything. In the 3D view: drag to orbit, middle-drag to pan,
right-drag or the wheel to zoom.</li>
<li><b>Save.</b> Ctrl+S saves the recipe, Ctrl+Alt+S the shot, Ctrl+E exports every target
as a regular OpenUSD spline.</li>
</ol>
<p>Help &gt; Keyboard Shortcuts (F1) lists every command.</p>
"""
