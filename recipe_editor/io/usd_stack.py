"""Every layer an OpenUSD shot brings in, checked before OpenUSD composes the stage.

A stage reads more than the file it is opened on: its subLayers, the layers its prims
reference or payload, and value clips. Each of those is checked here the way the root
file is, before OpenUSD reads a byte of it (``docs/robustness.md``):

- the asset path must be a local file (``http://...`` and other URLs are refused) that
  resolves (a missing file is refused, naming the arc and the path);
- it must be a regular file (a FIFO would block the reader forever, a device never ends);
- the shot and all its layers together stay within the shot size limit;
- it must open as an OpenUSD layer (``/etc/passwd`` does not);
- no layer may reach itself again through its arcs (a cycle), and a stage holds at
  most :data:`MAX_LAYERS` layers;
- binary (crate) layers are first opened, with the whole stage, in a child process:
  OpenUSD can crash, not raise, on a damaged one, and a crash in the editor would take
  the animator's unsaved work with it. Text layers go through OpenUSD's checked parser.

:meth:`LayerStack.compose` then composes the stage from exactly these layers and turns every
composition error OpenUSD reports into a problem. Every problem names the file the user
gave, so a shot's messages all start with its name.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from recipe_editor.core.limits import MAX_LAYERS
from recipe_editor.io.errors import LoadError, Problem
from recipe_editor.io.files import not_regular_message, read_regular

#: Set in the guard child's environment: it opens crate layers itself.
PROBE_ENV = "_RECIPE_EDITOR_USD_PROBE"
#: The guard child prints this before each step that may crash, so the parent can say which.
_MARK = "@@recipe-editor-opening:"
_CRATE_MAGIC = b"PXR-USDC"
#: Crate layers (real path, mtime, size) a guard process read without a crash, in this
#: process: a character check and then the shot read start one guard, not two.
_PROBED: set[tuple[str, int, int]] = set()
#: The problem a guard process's crash gave, by the shot's crates (and root) as they were.
_CRASHED: dict[tuple[tuple[str, int, int], ...], Problem] = {}
_URL = re.compile(r"[A-Za-z][A-Za-z0-9+.\-]+:")
_MB = 1024 * 1024


@dataclass(frozen=True)
class LayerUse:
    """One layer of a shot's stage: its file and the arc that brought it in.

    ``arc`` is ``"root"``, ``"subLayer"``, ``"reference"``, ``"payload"`` or ``"clip"``;
    ``asset`` the asset path as authored, ``parent`` the file of the layer that names it.
    """

    path: str
    arc: str
    asset: str
    parent: str
    size: int
    key: str = ""  # the real path (symlinks followed): one file, one layer

    def describe(self) -> str:
        """``subLayer @./anim.usda@ (/shots/anim.usda)``: the arc, as authored and resolved."""
        return f"{self.arc} @{self.asset}@ ({self.path})"


@dataclass
class _Walk:
    root: str
    open_crates: bool
    uses: list[LayerUse] = field(default_factory=list)
    problems: list[Problem] = field(default_factory=list)
    unopened_crates: list[LayerUse] = field(default_factory=list)
    total: int = 0
    over_budget: bool = False


class LayerStack:
    """The checked layers of one shot; holds them open until the stage is composed."""

    def __init__(self, root: str) -> None:
        self.root = root
        self._layers: dict[str, Any] = {}  # resolved path -> Sdf.Layer, held open
        self._context: Any = None

    # ---------------------------------------------------------------- the walk

    def walk(self, *, open_crates: bool) -> _Walk:
        """Check every layer reachable from the root; crates are only opened when asked."""
        from pxr import Ar

        w = _Walk(self.root, open_crates)
        if self._context is None:
            self._context = Ar.GetResolver().CreateDefaultContextForAsset(self.root)
        with Ar.ResolverContextBinder(self._context):
            root_use = self._check_file(w, self.root, "root", "", "")
            if root_use is None:
                return w
            # Depth first, keeping each layer's chain of subLayers for the cycle check.
            todo: list[tuple[LayerUse, tuple[str, ...]]] = [(root_use, ())]
            seen = {root_use.key}
            while todo:
                use, chain = todo.pop()
                w.uses.append(use)
                if w.over_budget:
                    continue  # refused already: parsing more layers would only cost time
                layer = self._open(w, use)
                if layer is None:
                    continue
                chain = (*chain, use.key)
                fresh: list[LayerUse] = []
                for dep in self._arcs(w, use, layer, chain):
                    if dep.key in seen:
                        continue
                    if len(seen) >= MAX_LAYERS:
                        w.problems.append(self._problem(dep, f"is one layer too many: a shot may "
                                                        f"bring in at most {MAX_LAYERS} layers"))
                        w.over_budget = True
                        break
                    seen.add(dep.key)
                    fresh.append(dep)
                todo.extend((dep, chain) for dep in reversed(fresh))
        return w

    def _arcs(self, w: _Walk, use: LayerUse, layer: Any, chain: tuple[str, ...]
              ) -> list[LayerUse]:
        """The checked layers ``layer`` names, in the order it names them."""
        from pxr import Ar, Sdf, Tf, UsdUtils

        sublayers = [p for p in layer.subLayerPaths if p]
        composition = [p for p in layer.GetCompositionAssetDependencies() if p]
        try:
            with Tf.DiagnosticTrap() as trap:
                try:
                    _, other_assets, payload_list = UsdUtils.ExtractExternalReferences(use.path)
                finally:
                    trap.ClearWarnings()
                    trap.ClearStatuses()
        except Tf.ErrorException:
            other_assets, payload_list = [], []
        payloads = set(payload_list)
        arcs: list[tuple[str, str]] = [("subLayer", p) for p in sublayers]
        arcs += [("payload" if p in payloads else "reference", p) for p in composition
                 if p not in sublayers]
        # Value clips (and their manifests) are layers the stage opens when values are read;
        # asset-valued attributes that name a USD file are checked the same way.
        arcs += [("clip", p) for p in other_assets
                 if p not in composition and _looks_like_layer(p)]
        out: list[LayerUse] = []
        for arc, asset in dict.fromkeys(arcs):
            if _URL.match(asset):
                w.problems.append(self._arc_problem(use, arc, asset, "is not a local file "
                                                    "(only files on disk are read, never URLs)"))
                continue
            if Ar.IsPackageRelativePath(asset):
                w.problems.append(self._arc_problem(use, arc, asset, "is inside a package; "
                                                    "layers in .usdz packages are not read"))
                continue
            try:
                anchored = Sdf.ComputeAssetPathRelativeToLayer(layer, asset)
                resolved = str(Ar.GetResolver().Resolve(anchored))
            except Tf.ErrorException as exc:
                w.problems.append(self._arc_problem(use, arc, asset, "cannot be resolved: "
                                                    f"{first_line(exc)}"))
                continue
            if not resolved:
                where = anchored if os.path.isabs(anchored) else (
                    f"{anchored} beside {use.path} and on OpenUSD's search path")
                w.problems.append(self._arc_problem(use, arc, asset, f"no such file (looked "
                                                    f"for {where})"))
                continue
            key = os.path.realpath(resolved)
            if key in chain:
                # Also for references: OpenUSD quietly drops some reference cycles, and a
                # layer reaching another prim of its own writes an internal reference (</p>).
                loop = " -> ".join(Path(p).name for p in (*chain[chain.index(key):], key))
                w.problems.append(self._arc_problem(use, arc, asset, f"makes a cycle of "
                                                    f"layers: {loop}"))
                continue
            dep = self._check_file(w, resolved, arc, asset, use.path)
            if dep is not None:
                out.append(dep)
        return out

    def _check_file(self, w: _Walk, path: str, arc: str, asset: str, parent: str
                    ) -> LayerUse | None:
        """Stat ``path`` (reading nothing): a regular file within the size budget, or None."""
        from recipe_editor.io.jsonload import MAX_SHOT_BYTES

        probe = LayerUse(path, arc, asset, parent, 0)
        try:
            st = os.stat(path)
        except (FileNotFoundError, NotADirectoryError):
            w.problems.append(self._problem(probe, "no such file"))
            return None
        except OSError as exc:
            w.problems.append(self._problem(probe, f"cannot read: {exc.strerror or exc}"))
            return None
        import stat

        if not stat.S_ISREG(st.st_mode):
            w.problems.append(self._problem(probe, not_regular_message(st.st_mode)))
            return None
        use = LayerUse(path, arc, asset, parent, st.st_size, os.path.realpath(path))
        if w.total + st.st_size > MAX_SHOT_BYTES:
            limit = f"{MAX_SHOT_BYTES / _MB:.3g} MB"
            if arc == "root":
                msg = f"file is {st.st_size / _MB:.3g} MB, over the {limit} limit for a shot"
            else:
                msg = (f"is {st.st_size / _MB:.3g} MB: the shot and its layers would come to "
                       f"{(w.total + st.st_size) / _MB:.3g} MB, over the {limit} limit for a "
                       "shot (which counts every layer)")
            w.problems.append(self._problem(use, msg))
            w.over_budget = True
            return None
        w.total += st.st_size
        return use

    def _open(self, w: _Walk, use: LayerUse) -> Any:
        """The opened layer of ``use`` (None when it is a crate not to be opened yet, or bad)."""
        from pxr import Sdf, Tf

        held = self._layers.get(use.path)
        if held is not None:
            return held
        try:
            head = read_regular(use.path, len(_CRATE_MAGIC), w.root)
        except LoadError as exc:
            w.problems.extend(self._problem(use, p.message) for p in exc.problems)
            return None
        if head == _CRATE_MAGIC and not w.open_crates and _crate_key(use) not in _PROBED:
            w.unopened_crates.append(use)
            return None
        if head == _CRATE_MAGIC:
            mark(use.path)
        try:
            with Tf.DiagnosticTrap() as trap:
                try:
                    stale = Sdf.Layer.Find(use.path)
                    layer = Sdf.Layer.FindOrOpen(use.path)
                    if stale is not None and layer is not None:
                        # The registry hands back a layer read earlier; the file may have been
                        # rewritten since.
                        layer.Reload(True)
                finally:
                    trap.ClearWarnings()
                    trap.ClearStatuses()
        except Tf.ErrorException as exc:
            what = "file" if use.arc == "root" else "layer"
            w.problems.append(self._problem(use, f"not a readable OpenUSD {what}: "
                                            f"{first_line(exc)}"))
            return None
        except UnicodeDecodeError:
            w.problems.append(self._problem(use, "not a readable OpenUSD file: it holds bytes "
                                            "that are not UTF-8 text"))
            return None
        if layer is None:
            w.problems.append(self._problem(use, "not a readable OpenUSD file"))
            return None
        self._layers[use.path] = layer
        return layer

    def _problem(self, use: LayerUse, message: str) -> Problem:
        if use.arc == "root":
            return Problem(self.root, "", message)
        return self._arc_problem_in(use.parent, use.arc, use.asset, message)

    def _arc_problem(self, parent: LayerUse, arc: str, asset: str, message: str) -> Problem:
        return self._arc_problem_in(parent.path, arc, asset, message)

    def _arc_problem_in(self, parent: str, arc: str, asset: str, message: str) -> Problem:
        where = "" if parent == self.root else f" in {parent}"
        return Problem(self.root, "", f"{arc} @{asset}@{where}: {message}")

    # ---------------------------------------------------------------- the guard

    def check(self) -> list[LayerUse]:
        """Walk the stack, crash-test its crates in a child, open them; LoadError if bad."""
        probe = bool(os.environ.get(PROBE_ENV))
        w = self.walk(open_crates=probe)
        if w.problems:
            raise LoadError(w.problems)
        if probe:
            self._touch_crates(w)
        elif w.unopened_crates:
            known = _CRASHED.get(self._crates_key(w))
            if known is not None:
                # These very bytes crashed a guard process a moment ago (a character check,
                # then the shot read): say so again without crashing another.
                raise LoadError(known)
            self._guard(w)
            w = self.walk(open_crates=True)
            if w.problems:
                raise LoadError(w.problems)
            for use in w.uses:
                if read_regular(use.path, len(_CRATE_MAGIC), w.root) == _CRATE_MAGIC:
                    _PROBED.add(_crate_key(use))
        return w.uses

    def _touch_crates(self, w: _Walk) -> None:
        """In the guard child: compose each crate layer alone and read its values, so that a
        crash (OpenUSD unpacks a crate lazily, while composing and reading) names it."""
        from pxr import Tf, Usd

        for use in w.uses:
            layer = self._layers.get(use.path)
            if layer is None or read_regular(use.path, len(_CRATE_MAGIC), w.root) != _CRATE_MAGIC:
                continue
            mark(use.path)
            try:
                with Tf.DiagnosticTrap() as trap:
                    try:
                        stage = Usd.Stage.Open(layer, None, self._context)
                        for prim in stage.TraverseAll():
                            for attr in prim.GetAuthoredAttributes():
                                if attr.HasSpline():
                                    attr.GetSpline()
                                for t in attr.GetTimeSamples():
                                    attr.Get(t)
                    finally:
                        trap.Clear()
            except (Tf.ErrorException, UnicodeDecodeError):
                continue  # a refusal, not a crash: the parent reports it

    def _guard(self, w: _Walk) -> None:
        """Read the whole shot in a child process; a crash there is a problem here."""
        code = ("import sys\n"
                "from recipe_editor.io.errors import LoadError\n"
                "from recipe_editor.io.usd import read_usd\n"
                "try:\n    read_usd(sys.argv[1])\n"
                "except LoadError:\n    pass\n")
        env = dict(os.environ, **{PROBE_ENV: "1"})
        try:
            result = subprocess.run([sys.executable, "-c", code, self.root], env=env,
                                    capture_output=True, timeout=300, check=False)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise LoadError(Problem(self.root, "", f"could not check the OpenUSD file: {exc}")
                            ) from None
        if 0 <= result.returncode <= 1:
            return
        marks = [line[len(_MARK):] for line in
                 result.stdout.decode("utf-8", "replace").splitlines() if line.startswith(_MARK)]
        last = marks[-1] if marks else self.root
        crashed = next((u for u in w.uses + w.unopened_crates if u.path == last), None)
        status = f"exit status {result.returncode}"
        if crashed is not None and crashed.arc != "root":
            problem = self._problem(crashed, f"damaged OpenUSD data: OpenUSD crashed reading "
                                    f"this layer ({crashed.path}, {status}); the shot was not "
                                    "opened")
        else:
            where = {"compose": "composing this stage", "read": "reading this stage's values"
                     }.get(last, "this file" if crashed is not None or last == self.root
                           else f"the layer {last}")
            problem = Problem(self.root, "", f"damaged OpenUSD data: OpenUSD crashed reading "
                              f"{where} ({status}); it was not opened")
        _CRASHED[self._crates_key(w)] = problem
        raise LoadError(problem)

    def _crates_key(self, w: _Walk) -> tuple[tuple[str, int, int], ...]:
        root = LayerUse(self.root, "root", "", "", 0, os.path.realpath(self.root))
        return tuple(sorted({_crate_key(u) for u in (root, *w.unopened_crates)}))

    # ---------------------------------------------------------------- the stage

    def compose(self) -> Any:
        """The stage on the checked layers; LoadError for every composition error."""
        from pxr import Tf, Usd

        root_layer = self._layers[self.root]
        mark("compose")
        # No session layer: nothing is edited here, and composition errors then name only
        # the shot's own layers (a session layer's name holds an address, new every run).
        try:
            # Composition errors come back below (GetCompositionErrors); OpenUSD also posts
            # each as a warning, which would be printed to the terminal.
            with Tf.DiagnosticTrap() as trap:
                try:
                    stage = Usd.Stage.Open(root_layer, None, self._context)
                finally:
                    trap.ClearWarnings()
                    trap.ClearStatuses()
        except Tf.ErrorException as exc:
            raise LoadError(Problem(self.root, "", f"cannot compose the OpenUSD stage: "
                                    f"{first_line(exc)}")) from None
        problems = [Problem(self.root, "", f"cannot compose the OpenUSD stage: "
                            f"{' '.join(str(e).split())}") for e in stage.GetCompositionErrors()]
        checked = {os.path.realpath(p) for p in self._layers}
        for layer in stage.GetUsedLayers():
            if layer.anonymous or os.path.realpath(layer.realPath) in checked:
                continue
            problems.append(Problem(self.root, "", f"the stage read a layer that was not "
                                    f"checked first: {layer.realPath or layer.identifier}"))
        if problems:
            raise LoadError(problems)
        mark("read")
        return stage


def _crate_key(use: LayerUse) -> tuple[str, int, int]:
    try:
        st = os.stat(use.path)
    except OSError:
        return (use.key, -1, -1)
    return (use.key, st.st_mtime_ns, st.st_size)


def mark(step: str) -> None:
    """In the guard child, say on stdout which step comes next (a crash leaves it last)."""
    if os.environ.get(PROBE_ENV):
        sys.stdout.write(f"{_MARK}{step}\n")
        sys.stdout.flush()


def _looks_like_layer(asset: str) -> bool:
    return Path(asset.split("[", 1)[0]).suffix.lower() in (".usd", ".usda", ".usdc", ".usdz")


def first_line(exc: Exception) -> str:
    """The commentary of the first Tf error in ``exc``, on one short line."""
    try:
        text = " ".join(str(exc).split())
    except UnicodeDecodeError:
        # Tf quotes the offending bytes of the file in its message, and they need not be UTF-8.
        return "it holds bytes that are not UTF-8 text"
    m = re.search(r" : '(.*?)'(?: Error in |$)", text)
    text = m.group(1) if m else text
    return text if len(text) <= 200 else text[:197] + "..."


def tf_error_messages(exc: Exception) -> list[str]:
    """The commentary of every Tf error in ``exc`` (OpenUSD puts them all in one message)."""
    try:
        text = str(exc)
    except UnicodeDecodeError:
        return ["it holds bytes that are not UTF-8 text"]
    found = re.findall(r"Error in '[^']*' at line \d+ in file [^:]* : '(.*?)'(?=\s*Error in |\s*$)",
                       text, flags=re.DOTALL)
    return [" ".join(m.split()) for m in found] or [" ".join(text.split())]
