"""Benchmark of the 3D viewer: time to first frame, frame time and allocation in the frame loop.

What the issue asks, in headless Chromium with software GL (ANGLE on SwiftShader), on the mannequin
model, for the viewer (``/samples/{id}?model=mannequin&spin=model``, shading classic and cloth) and,
in the same run, a plain three.js scene with the same geometry and a standard normal-mapped
material (``/bench.html``, web/src/bench/plainScene.ts: the issue's baseline) and the same scene with
three.js's physical material and a sheen lobe, the cloth shading's model (``&material=physical-sheen``):

* navigation → first rendered frame: the ``selvedge:first-frame`` performance mark (and the viewer's
  ``selvedge:full-resolution``), first visit in a fresh browser (cold HTTP, code and shader caches)
  and a repeat visit in the same browser, several repetitions, median and range; with when the
  scripts, the sample's JSON and the textures arrived (the viewer's map worker fetches its maps: the
  page lists those fetches in ``window.selvedgeViewer.mapFiles()``, which this adds to the page's
  resource timing);
* frame time at a 1280 × 720 viewport with the model spinning: intervals between
  requestAnimationFrame timestamps over a window after warm-up (median, p95, fps), the renderer's
  main-thread task time per frame (CDP ``Performance.getMetrics``), the CPU of the renderer and
  GPU processes per frame (``/proc``), draw calls per frame; the baseline also at the viewer's
  canvas size (the viewer shares its page with a side panel);
* allocation in the frame loop: V8's sampling heap profiler (CDP ``HeapProfiler.startSampling``,
  every allocation, objects later collected by minor and major GC included) after the frame
  window, and in two more browsers whose V8 tiers up 100 times sooner (with and without inlining)
  at a small viewport, so the frame loop runs optimised code; attributed through the build's
  sourcemaps to the page's own code, three.js or other, for the stacks under three.js's
  animation-frame callback, and split into recurring (every frame) and one-off allocation sites.

The catalogue is ``selvedge demo DIR --no-serve --size N`` (cached in ``bench/out/``), served by
``selvedge serve`` on 127.0.0.1 with the built front end (``npm run build`` in web/; ``--build``
runs it first). Results go to stdout, ``bench/viewer/results.md`` and ``bench/viewer/results.json``.

Usage::

    .venv/bin/python bench/viewer/run.py              # full (~4 min once the catalogue exists; +2.5 min once)
    .venv/bin/python bench/viewer/run.py --quick      # 2 repetitions, short windows (~2.5 min)
    .venv/bin/python bench/viewer/run.py --baseline-only
    .venv/bin/python bench/viewer/run.py --quick --startup-only --no-write   # first frame only (~1 min)
    .venv/bin/python bench/viewer/run.py --from-json bench/viewer/results.json   # re-render results.md
"""

from __future__ import annotations

import argparse
import bisect
import hashlib
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import time
import urllib.request
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCH = HERE.parent
REPO = BENCH.parent
WEB = REPO / "web"
sys.path.insert(0, str(BENCH))

from machine import busy_seconds, catalogue_bench, host_info, source_hash  # noqa: E402


_cat = catalogue_bench()
Server, free_port, serve_command = _cat.Server, _cat.free_port, _cat.serve_command

VENV_BIN = Path(sys.executable).parent
SELVEDGE = VENV_BIN / "selvedge"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-background-networking", "--disable-component-update", "--no-first-run"]
VIEWPORT = {"width": 1280, "height": 720}
#: V8's tier-up thresholds divided by 100 (defaults: Maglev after 400 calls, TurboFan 3000, OSR 500/100,
#: 500 calls after a feedback change): the same compilers and code, reached in tens of frames rather
#: than the minutes it takes at software GL's frame rate.
FAST_TIERING = ["--js-flags=--invocation-count-for-maglev=4 --invocation-count-for-maglev-with-delay=6 "
                "--invocation-count-for-turbofan=30 --invocation-count-for-osr=5 --invocation-count-for-maglev-osr=1 "
                "--minimum-invocations-after-ic-update=5"]
#: The same without inlining: slower code, but every function is its own stack frame, so an allocation
#: is attributed to the function that made it (V8 reports inlined code as its physical frame's function).
FAST_TIERING_NO_INLINING = [FAST_TIERING[0] + " --no-turbo-inlining --no-maglev-inlining"]
#: Viewport of the optimised allocation windows: the page's JavaScript per frame does not depend on it,
#: and small frames rasterise fast enough to reach the optimising tiers in seconds.
ALLOC_VIEWPORT = {"width": 320, "height": 180}

#: The pages measured: what to open and how each tells it is done (a data attribute on <body>).
PAGES = {
    "baseline": {"label": "plain three.js (MeshStandardMaterial)",
                 "path": "/bench.html?sample={id}&model=mannequin&spin=model", "state": "bench"},
    # The cloth shading's model as three.js draws it: MeshPhysicalMaterial with a sheen lobe, same maps.
    "physical-sheen": {"label": "plain three.js (MeshPhysicalMaterial + sheen)",
                       "path": "/bench.html?sample={id}&model=mannequin&spin=model&material=physical-sheen",
                       "state": "bench"},
    "classic": {"label": "viewer, shading=classic",
                "path": "/samples/{id}?model=mannequin&spin=model&shading=classic&panel=off", "state": "viewer"},
    "cloth": {"label": "viewer, shading=cloth",
              "path": "/samples/{id}?model=mannequin&spin=model&shading=cloth&panel=off", "state": "viewer"},
    # Frame time only: the baseline with its canvas at the viewer's canvas size (the viewer shares its
    # page with a side panel), so per-frame costs compare at equal pixel counts.
    "baseline-fit": {"label": "plain three.js at the viewer's canvas size",
                     "path": "/bench.html?sample={id}&model=mannequin&spin=model&width={width}&height={height}",
                     "state": "bench"},
}
VIEWER_PAGES = ("classic", "cloth")
#: The plain three.js pages, each a baseline the viewer's pages are compared with.
BASELINE_PAGES = ("baseline", "physical-sheen")


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _pct(values: list[float], p: float) -> float:
    """Linear-interpolated percentile (numpy's default method); NaN for no values."""
    if not values:
        return float("nan")
    ordered = sorted(values)
    rank = (len(ordered) - 1) * p / 100.0
    low = math.floor(rank)
    high = min(low + 1, len(ordered) - 1)
    return ordered[low] + (ordered[high] - ordered[low]) * (rank - low)


def _spread(values: list[float | None]) -> dict:
    values = [v for v in values if v is not None]
    if not values:
        return {"n": 0, "median": None, "min": None, "max": None}
    return {"n": len(values), "median": statistics.median(values), "min": min(values), "max": max(values)}


# --------------------------------------------------------------------------- inputs


def _demo_sources() -> str:
    """SHA-1 of the code that decides what the demo's files are (ingest derivatives, maps, synth)."""
    digest = hashlib.sha1()
    root = REPO / "src" / "selvedge"
    paths = [root / "catalogue" / "ingest.py", root / "demo.py", *sorted((root / "maps").rglob("*.py")),
             *sorted((root / "synth").rglob("*.py"))]
    for path in paths:
        if path.is_file():
            digest.update(str(path.relative_to(root)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def ensure_demo(out: Path, size: int, *, rebuild: bool = False) -> dict:
    """``selvedge demo FOLDER --no-serve --size N``, reused while its manifest matches (size, sources)."""
    folder = out / f"viewer-demo-{size}"
    manifest_path = folder / "bench-manifest.json"
    want = {"command": ["selvedge", "demo", "FOLDER", "--no-serve", "--size", str(size)], "size": size,
            "sources": _demo_sources()}
    if not rebuild and (folder / "catalogue" / "catalogue.db").is_file() and manifest_path.is_file():
        try:
            manifest = json.loads(manifest_path.read_text())
        except ValueError:
            manifest = {}
        if {k: manifest.get(k) for k in want} == want:
            return {**manifest, "folder": folder, "reused": True}
    if folder.exists():
        shutil.rmtree(folder)
    log(f"catalogue: selvedge demo {folder} --no-serve --size {size} (a few minutes, once)")
    t0 = time.perf_counter()
    done = subprocess.run([str(SELVEDGE), "demo", str(folder), "--no-serve", "--size", str(size)],
                          capture_output=True, text=True, cwd=REPO)
    if done.returncode != 0:
        raise RuntimeError(f"selvedge demo failed ({done.returncode}): {(done.stderr or done.stdout)[-2000:]}")
    manifest = {**want, "build_s": time.perf_counter() - t0,
                "built": datetime.now(timezone.utc).isoformat(timespec="seconds")}
    manifest_path.write_text(json.dumps(manifest, indent=2))
    return {**manifest, "folder": folder, "reused": False}


def _get_json(port: int, path: str) -> dict:
    with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=30) as response:
        return json.loads(response.read())


def pick_sample(port: int, wanted: str | None) -> dict:
    """The sample to show: ``wanted``, else the first by name that has a repeat tile."""
    listing = _get_json(port, "/api/samples?per_page=100")["data"]
    candidates = [wanted] if wanted else [item["id"] for item in sorted(listing, key=lambda s: s["name"])]
    for sample_id in candidates:
        data = _get_json(port, f"/api/samples/{sample_id}")["data"]
        files = data.get("files") or {}
        if wanted or (data.get("repeat") and "tile/albedo" in files and "tile/normal" in files):
            return {"id": data["id"], "name": data["name"], "repeat": data.get("repeat"),
                    "physical": data.get("physical"),
                    "files": {role: {k: files[role].get(k) for k in ("width", "height", "bytes")}
                              for role in sorted(files) if role.startswith(("tile/", "web/", "map/albedo",
                                                                            "map/normal"))}}
    raise RuntimeError("no sample with a repeat tile (tile/albedo, tile/normal) in the demo catalogue")


def web_state(web_dist: Path) -> dict:
    """The built front end: its bundles, whether it is older than web/ sources, a hash of those sources."""
    digest = hashlib.sha1()
    newest = 0.0
    sources = sorted([*(WEB / "src").rglob("*.ts"), *WEB.glob("*.html"), WEB / "package-lock.json"])
    for path in sources:
        if path.is_file():
            digest.update(str(path.relative_to(WEB)).encode())
            digest.update(path.read_bytes())
            newest = max(newest, path.stat().st_mtime)
    built = web_dist / "index.html"
    assets = sorted(p.name for p in (web_dist / "assets").glob("*.js")) if (web_dist / "assets").is_dir() else []
    state = {"web_dist": str(web_dist), "web_sha1": digest.hexdigest()[:12], "assets": assets,
             "has_bench_page": (web_dist / "bench.html").is_file(),
             "maps": sum(1 for a in assets if (web_dist / "assets" / f"{a}.map").is_file())}
    if built.is_file():
        state["stale"] = built.stat().st_mtime < newest
    return state


def versions() -> dict:
    found: dict = {}
    try:
        from importlib import metadata

        found["playwright"] = metadata.version("playwright")
    except Exception:
        pass
    try:
        found["three"] = json.loads((WEB / "node_modules" / "three" / "package.json").read_text())["version"]
    except (OSError, ValueError, KeyError):
        pass
    return found


# --------------------------------------------------------------------------- processes


def _descendants(root: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            ppid = int(open(f"/proc/{entry}/stat").read().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    found, todo = [], [root]
    while todo:
        pid = todo.pop()
        for child in children.get(pid, []):
            found.append(child)
            todo.append(child)
    return found


def chromium_cpu() -> dict[int, tuple[str, float]]:
    """{pid: (kind, CPU seconds)} of this process's Chromium descendants (browser, renderer, gpu-process, ...)."""
    ticks = os.sysconf("SC_CLK_TCK")
    result = {}
    for pid in _descendants(os.getpid()):
        try:
            cmdline = open(f"/proc/{pid}/cmdline", "rb").read().replace(b"\0", b" ").decode(errors="replace")
            fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        # Chromium's children rewrite their argv into one space-separated string.
        if "chrom" not in Path(cmdline.split(" ", 1)[0]).name:
            continue
        kind = re.search(r"--type=([\w-]+)", cmdline)
        kind = kind.group(1) if kind else "browser"
        if kind == "utility":
            sub = re.search(r"--utility-sub-type=([\w.]+)", cmdline)
            kind = "utility:" + (sub.group(1).rsplit(".", 1)[-1] if sub else "?")
        result[pid] = (kind, (int(fields[11]) + int(fields[12])) / ticks)
    return result


def cpu_delta(before: dict, after: dict) -> dict[str, float]:
    """CPU seconds per process kind between two chromium_cpu() snapshots (processes alive at both)."""
    out: dict[str, float] = {}
    renderers = []
    for pid, (kind, seconds) in after.items():
        if pid in before:
            if kind == "renderer":
                renderers.append(seconds - before[pid][1])
            else:
                out[kind] = out.get(kind, 0.0) + seconds - before[pid][1]
    renderers.sort(reverse=True)
    if renderers:  # the busiest renderer is the page's; the others are spare or internal ones
        out["renderer"] = renderers[0]
        out["renderer:other"] = sum(renderers[1:])
    return out


# --------------------------------------------------------------------------- sourcemaps

_B64 = {c: i for i, c in enumerate("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/")}


def decode_mappings(mappings: str) -> list[list[tuple[int, int, int, int, int | None]]]:
    """Source map v3 ``mappings`` → per generated line, segments (col, source, line, col, name)."""
    lines = []
    src = oline = ocol = name = 0
    for text in mappings.split(";"):
        col = 0
        segments = []
        for seg in text.split(","):
            if not seg:
                continue
            values, shift, value = [], 0, 0
            for ch in seg:
                digit = _B64[ch]
                value += (digit & 31) << shift
                if digit & 32:
                    shift += 5
                else:
                    values.append(-(value >> 1) if value & 1 else value >> 1)
                    shift = value = 0
            col += values[0]
            if len(values) >= 4:
                src += values[1]
                oline += values[2]
                ocol += values[3]
                index = None
                if len(values) >= 5:
                    name += values[4]
                    index = name
                segments.append((col, src, oline, ocol, index))
        lines.append(segments)
    return lines


class SourceMap:
    def __init__(self, path: Path) -> None:
        data = json.loads(path.read_text())
        self.sources = data["sources"]
        self.contents = data.get("sourcesContent") or [None] * len(self.sources)
        self.names = data.get("names") or []
        self.lines = decode_mappings(data["mappings"])
        self._cols: dict[int, list[int]] = {}
        self._split: dict[int, list[str]] = {}

    def lookup(self, line: int, col: int) -> tuple[str, int, int, str | None, str] | None:
        """(source, line, col, name, source line text) of a 0-based generated position."""
        if not 0 <= line < len(self.lines) or not self.lines[line]:
            return None
        segments = self.lines[line]
        cols = self._cols.get(line)
        if cols is None:
            cols = self._cols[line] = [s[0] for s in segments]
        i = bisect.bisect_right(cols, col) - 1
        if i < 0:
            i = 0
        _, src, oline, ocol, name = segments[i]
        if src not in self._split:
            self._split[src] = (self.contents[src] or "").split("\n")
        text = self._split[src][oline] if oline < len(self._split[src]) else ""
        return self.sources[src], oline, ocol, self.names[name] if name is not None else None, text


_NAME_PATTERNS = (
    re.compile(r"^\s*(?:async\s+)?function\s*\*?\s*([\w$]+)"),  # at `function name(`
    re.compile(r"^\s*(?:static\s+|get\s+|set\s+|async\s+)*([\w$]+)\s*\("),  # at a method `name(`
)
_LEFT_PATTERNS = (
    re.compile(r"([\w$]+)\s*[:=]\s*(?:async\s*)?(?:function\s*\*?\s*)?$"),  # `name = function` / `name: (`
    re.compile(r"(?:function\s*\*?\s*|get\s+|set\s+)?([\w$]+)\s*$"),  # position at the `(` after a name
)


_ARROW = re.compile(r"^\s*(?:async\s*)?(?:\([^()]*\)|[\w$]+)\s*(?::\s*[\w$<>\[\]|. ]+)?=>")
_CALLEE = re.compile(r"([\w$]+)\s*\(\s*(?:[^()]*,\s*)?$")


def _original_name(text: str, col: int) -> str | None:
    right, left = text[col:], text[:col]
    back = next((k for k in range(0, 4) if col - k >= 0 and _ARROW.match(text[col - k:])), None)
    if back is not None:
        # An arrow function (the position may be on its first parameter): named by what it is
        # assigned to, else by the call it is passed to.
        left = text[:col - back]
        assigned = re.search(r"([\w$]+)\s*[:=]\s*(?:async\s*)?$", left)
        if assigned:
            return assigned.group(1)
        callee = _CALLEE.search(left)
        return f"({callee.group(1)} callback)" if callee else "(arrow function)"
    for pattern in _NAME_PATTERNS:
        match = pattern.match(right)
        if match and match.group(1) not in ("if", "for", "while", "switch", "return", "function"):
            return match.group(1)
    for pattern in _LEFT_PATTERNS:
        match = pattern.search(left)
        if match and match.group(1) not in ("return", "function", "new"):
            return match.group(1)
    return None


class Resolver:
    """Call frames of the heap profile → (category, readable name) through the built assets' sourcemaps."""

    def __init__(self, web_dist: Path) -> None:
        self.assets = web_dist / "assets"
        self.maps: dict[str, SourceMap | None] = {}
        self.cache: dict[tuple, dict] = {}
        self.missing: set[str] = set()

    def _map(self, url: str) -> SourceMap | None:
        name = url.rsplit("/", 1)[-1].split("?", 1)[0]
        if name not in self.maps:
            path = self.assets / f"{name}.map"
            self.maps[name] = SourceMap(path) if path.is_file() else None
            if self.maps[name] is None:
                self.missing.add(name)
        return self.maps[name]

    def resolve(self, frame: dict) -> dict:
        key = (frame["url"], frame["lineNumber"], frame["columnNumber"], frame["functionName"])
        if key in self.cache:
            return self.cache[key]
        url, fn = frame["url"], frame["functionName"] or "(anonymous)"
        info = {"name": fn, "where": "", "category": "other", "entry": False}
        if not url:
            # V8 builtins (Array.prototype.push, Math.cos, ...) and VM states ("(V8 API)", "(GC)", "(root)").
            info["category"] = "vm" if fn.startswith("(") else "builtin"
        elif "/assets/" not in url:
            info["where"] = url[:80]
        else:
            smap = self._map(url)
            found = smap.lookup(frame["lineNumber"], frame["columnNumber"]) if smap else None
            if found:
                source, oline, ocol, name, text = found
                short = source.split("node_modules/", 1)[1] if "node_modules/" in source else \
                    "web/" + source.split("/web/", 1)[1] if "/web/" in source else source.lstrip("./")
                info["where"] = f"{short}:{oline + 1}"
                info["name"] = _original_name(text, ocol) or name or fn
                if "node_modules/three/" in source:
                    info["category"] = "three.js"
                elif "node_modules/" not in source and "/src/" in "/" + source:
                    info["category"] = "app"
                info["entry"] = info["category"] == "three.js" and info["name"] == "onAnimationFrame"
            else:
                info["where"] = url.rsplit("/", 1)[-1]
        self.cache[key] = info
        return info


# --------------------------------------------------------------------------- heap profile analysis


def object_size(scaled: int, interval: int) -> int:
    """The allocated object's size from a sample's reported size (size × the rounded scale V8 applies)."""
    best = scaled
    for size in range(4, scaled + 1, 4):
        count = round(1.0 / (1.0 - math.exp(-size / interval)))
        if size * max(count, 1) == scaled:
            best = size  # the largest matching size wins (4- and 8-byte objects are rare)
    return best


#: Objects a site allocates per frame from which it counts as recurring (every frame or so) rather
#: than one-off (optimising compilers' output, feedback vectors, a list growing once).
RECURRING_PER_FRAME = 0.5


def analyse_heap(profile: dict, frames: int, resolver: Resolver, interval: int, *, top: int = 8) -> dict:
    """Bytes per frame under three.js's animation-frame callback, by category of the allocating code.

    An allocation *site* is a (stack, object size) pair; it is *recurring* when it allocates at least
    RECURRING_PER_FRAME objects per frame over the window, else *one-off*.
    """
    nodes, parents = {}, {}
    stack = [(profile["head"], None)]
    while stack:
        node, parent = stack.pop()
        nodes[node["id"]] = node
        parents[node["id"]] = parent
        stack += [(child, node["id"]) for child in node.get("children", [])]
    chains: dict[int, list[dict]] = {}

    def chain(node_id: int) -> list[dict]:  # resolved frames, innermost first, without (root)
        if node_id not in chains:
            frames_, cursor = [], node_id
            while cursor is not None and parents[cursor] is not None:
                frames_.append(resolver.resolve(nodes[cursor]["callFrame"]))
                cursor = parents[cursor]
            chains[node_id] = frames_
        return chains[node_id]

    total_bytes = 0
    outside: dict[str, float] = {}
    sites: dict[tuple[str, int], dict] = {}
    for sample in profile.get("samples", []):
        scaled = sample["size"]
        total_bytes += scaled
        frames_ = chain(sample["nodeId"])
        if not any(f["entry"] for f in frames_):
            top_frame = frames_[-1] if frames_ else {"name": "(no JS)", "where": ""}
            label = f"{top_frame['name']} {top_frame['where']}".strip()
            outside[label] = outside.get(label, 0) + scaled
            continue
        size = object_size(scaled, interval)
        located = next((f for f in frames_ if f["category"] in ("app", "three.js", "other")), None)
        category = located["category"] if located else "other"
        via = ""
        if category == "three.js":
            # Who called into three.js: the frame below the run of three.js frames that allocated.
            i = frames_.index(located)
            while i + 1 < len(frames_) and frames_[i + 1]["category"] in ("three.js", "builtin"):
                i += 1
            caller = frames_[i + 1] if i + 1 < len(frames_) else None
            via = frames_[i]["name"] + (f" ← {caller['category']} {caller['name']}" if caller else "")
        inner = [f for f in frames_ if f["category"] != "vm"][:7]
        text = " ← ".join(f["name"] + (f" ({f['where']})" if f["where"] else "") for f in inner)
        site = sites.setdefault((text, size), {"stack": text, "size": size, "category": category, "via": via,
                                               "bytes": 0.0, "objects": 0.0})
        site["bytes"] += scaled
        site["objects"] += scaled / size
    per = max(frames, 1)
    by_category: dict[str, dict] = {}
    for site in sites.values():
        site["bytes_per_frame"] = site["bytes"] / per
        site["objects_per_frame"] = site["objects"] / per
        site["recurring"] = site["objects_per_frame"] >= RECURRING_PER_FRAME
        site["boxed_number"] = site["size"] == 12  # a HeapNumber (map + float64 with pointer compression)
        cat = by_category.setdefault(site["category"], {"bytes_per_frame": 0.0, "objects_per_frame": 0.0,
                                                        "recurring_bytes_per_frame": 0.0,
                                                        "recurring_objects_per_frame": 0.0,
                                                        "boxed_numbers_bytes_per_frame": 0.0,
                                                        "recurring_boxed_bytes_per_frame": 0.0})
        cat["bytes_per_frame"] += site["bytes_per_frame"]
        cat["objects_per_frame"] += site["objects_per_frame"]
        if site["recurring"]:
            cat["recurring_bytes_per_frame"] += site["bytes_per_frame"]
            cat["recurring_objects_per_frame"] += site["objects_per_frame"]
            if site["boxed_number"]:
                cat["recurring_boxed_bytes_per_frame"] += site["bytes_per_frame"]
        if site["boxed_number"]:
            cat["boxed_numbers_bytes_per_frame"] += site["bytes_per_frame"]
    ranked = sorted(sites.values(), key=lambda s: -s["bytes"])
    recurring = [s for s in ranked if s["recurring"]]
    three_entry: dict[str, float] = {}
    for s in recurring:
        if s["category"] == "three.js":
            three_entry[s["via"]] = three_entry.get(s["via"], 0) + s["bytes_per_frame"]
    keep = ("stack", "size", "category", "via", "bytes_per_frame", "objects_per_frame", "recurring")
    return {
        "frames": frames, "interval": interval, "total_bytes": total_bytes,
        "samples": len(profile.get("samples", [])),
        "loop_bytes_per_frame": sum(c["bytes_per_frame"] for c in by_category.values()),
        "loop_recurring_bytes_per_frame": sum(c["recurring_bytes_per_frame"] for c in by_category.values()),
        "loop_boxed_numbers_bytes_per_frame": sum(c["boxed_numbers_bytes_per_frame"] for c in by_category.values()),
        "loop_recurring_boxed_bytes_per_frame": sum(c["recurring_boxed_bytes_per_frame"]
                                                    for c in by_category.values()),
        "by_category": by_category,
        "top_recurring": [{k: s[k] for k in keep} for s in recurring[:top]],
        "app_sites": [{k: s[k] for k in keep} for s in ranked if s["category"] == "app"][:top],
        "top_one_off": [{k: s[k] for k in keep} for s in ranked if not s["recurring"]][:top],
        "three_recurring_by_entry": dict(sorted(three_entry.items(), key=lambda kv: -kv[1])[:top]),
        "outside_loop_bytes": sum(outside.values()),
        "outside_loop_top": dict(sorted(outside.items(), key=lambda kv: -kv[1])[:5]),
    }


# --------------------------------------------------------------------------- browser

READY_JS = """([key, want]) => { const s = document.body && document.body.dataset[key];
    return s === want || s === 'error'; }"""
STATE_JS = "(key) => document.body && document.body.dataset[key]"
# Long tasks (> 50 ms on the main thread) from the start of the page, for the first-frame breakdown.
LONGTASK_JS = """window.__benchLongTasks = [];
try { new PerformanceObserver((list) => { for (const e of list.getEntries())
    window.__benchLongTasks.push([e.startTime, e.duration]); }).observe({ type: 'longtask', buffered: true });
} catch (e) {}"""
# Counts WebGL draw calls and the vertices/indices they draw (no allocation per call: fixed arguments).
DRAWS_JS = """(() => { const c = new Float64Array(2); window.__benchDraws = c;
    for (const proto of [WebGLRenderingContext.prototype, WebGL2RenderingContext.prototype]) {
        const de = proto.drawElements, da = proto.drawArrays;
        proto.drawElements = function (mode, count, type, offset) { c[0]++; c[1] += count;
            return de.call(this, mode, count, type, offset); };
        proto.drawArrays = function (mode, first, count) { c[0]++; c[1] += count; return da.call(this, mode, first, count); };
    } })();"""
DRAWS_READ_JS = "() => window.__benchDraws ? Array.from(window.__benchDraws) : null"
CANVAS_JS = """() => { const c = [...document.querySelectorAll('canvas')].sort((a, b) => b.width * b.height - a.width * a.height)[0];
    if (!c) return null; const g = c.getContext('webgl2') || c.getContext('webgl');
    const a = g && g.getContextAttributes ? g.getContextAttributes() : {};
    return { width: c.width, height: c.height, cssWidth: c.clientWidth, cssHeight: c.clientHeight,
             antialias: a ? a.antialias : null, webgl2: !!(g && g.texStorage2D) }; }"""
TIMING_JS = """() => {
    const mark = (n) => { const e = performance.getEntriesByName(n, 'mark')[0]; return e ? e.startTime : null; };
    const nav = performance.getEntriesByType('navigation')[0];
    const res = performance.getEntriesByType('resource').map((r) => [r.name.replace(location.origin, ''),
        r.initiatorType, r.startTime, r.responseEnd, r.encodedBodySize, r.transferSize]);
    // The viewer's map worker fetches the maps: not in the page's resource timing, so the page reports them.
    const viewer = window.selvedgeViewer;
    for (const f of (viewer && viewer.mapFiles ? viewer.mapFiles() : []))
        res.push([f.url.replace(location.origin, ''), 'worker', f.requested, f.received, f.bytes, f.bytes]);
    return { firstFrame: mark('selvedge:first-frame'), fullResolution: mark('selvedge:full-resolution'),
        responseEnd: nav ? nav.responseEnd : null, domContentLoaded: nav ? nav.domContentLoadedEventEnd : null,
        loadEvent: nav ? nav.loadEventEnd : null, resources: res, longTasks: window.__benchLongTasks || [] };
}"""
FRAMES_JS = """() => {
    if (window.selvedgeViewer && typeof window.selvedgeViewer.stats === 'function') {
        const s = window.selvedgeViewer.stats(); return { frames: s.frames, meanFrameMs: s.meanFrameMs ?? null };
    }
    if (window.benchScene) return { frames: window.benchScene.frames, meanFrameMs: null };
    return { frames: null, meanFrameMs: null };
}"""
# rAF timestamps into a preallocated typed array (allocates nothing per frame itself).
RAF_START_JS = """() => { const st = { buf: new Float64Array(1 << 16), n: 0, on: true };
    const tick = (t) => { if (!st.on) return; if (st.n < st.buf.length) st.buf[st.n++] = t; requestAnimationFrame(tick); };
    window.__benchRaf = st; requestAnimationFrame(tick); }"""
RAF_STOP_JS = "() => { const st = window.__benchRaf; st.on = false; return Array.from(st.buf.subarray(0, st.n)); }"
ERROR_JS = """() => (window.benchScene && window.benchScene.error) || (document.body ? document.body.innerText : '')
    .slice(0, 300)"""
GL_JS = """() => { const g = document.createElement('canvas').getContext('webgl2');
    if (!g) return null; const e = g.getExtension('WEBGL_debug_renderer_info');
    return { version: g.getParameter(g.VERSION), renderer: e ? g.getParameter(e.UNMASKED_RENDERER_WEBGL) : null,
             maxSamples: g.getParameter(g.MAX_SAMPLES) }; }"""


class Browser:
    """One Chromium (Debian's, software GL) per use: fresh profile, so caches start cold."""

    def __init__(self, playwright, extra_args: list[str] | None = None, viewport: dict | None = None) -> None:
        self.browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS + (extra_args or []))
        self.context = self.browser.new_context(viewport=viewport or VIEWPORT, device_scale_factor=1)

    def close(self) -> None:
        self.browser.close()


def open_page(browser: Browser, url: str, state_key: str, timeout_s: float):
    """Navigate; wait until the page says 'ready' (or 'error'). Returns (page, wall seconds)."""
    page = browser.context.new_page()
    t0 = time.perf_counter()
    page.goto(url, wait_until="commit")
    page.wait_for_function(READY_JS, arg=[state_key, "ready"], polling=100, timeout=timeout_s * 1000)
    wall = time.perf_counter() - t0
    if page.evaluate(STATE_JS, state_key) == "error":
        raise RuntimeError(f"{url}: the page reports an error: {page.evaluate(ERROR_JS)}")
    return page, wall


def timing_summary(raw: dict) -> dict:
    """The marks plus when the HTML, the sample JSON and the textures before the first frame arrived."""
    first = raw["firstFrame"]
    files = [r for r in raw["resources"] if r[0].startswith("/files/")]
    before = [r for r in files if first is not None and r[3] <= first]
    api = [r for r in raw["resources"] if r[0].startswith("/api/samples/")]
    scripts = [r for r in raw["resources"] if r[0].startswith("/assets/") and r[0].endswith(".js")]
    long_tasks = [t for t in raw.get("longTasks", []) if first is not None and t[0] < first]
    last_texture = max((r[3] for r in before), default=None)
    return {
        "first_frame_ms": first, "full_resolution_ms": raw["fullResolution"],
        "textures_requested_ms": min((r[2] for r in before), default=None),
        "first_frame_after_textures_ms": first - last_texture if first is not None and last_texture is not None
        else None,
        "long_tasks_before_first_frame_ms": sum(min(t[1], first - t[0]) for t in long_tasks),
        "long_tasks_after_textures_ms": sum(max(0.0, min(t[0] + t[1], first) - max(t[0], last_texture))
                                            for t in long_tasks) if last_texture is not None else None,
        "longest_task_before_first_frame_ms": max((t[1] for t in long_tasks), default=0.0),
        "html_ms": raw["responseEnd"], "dom_content_loaded_ms": raw["domContentLoaded"],
        "scripts_ms": max((r[3] for r in scripts), default=None),
        "sample_json_ms": min((r[3] for r in api), default=None),
        "textures_before_first_frame": len(before),
        "texture_bytes_before_first_frame": sum(r[4] for r in before),
        "last_texture_before_first_frame_ms": last_texture,
        "textures_total": len(files), "texture_bytes_total": sum(r[4] for r in files),
        "files": [[r[0][-16:], r[1], round(r[2], 1), round(r[3], 1), r[4]] for r in files],
    }


def measure_startup(playwright, base: str, pages: list[str], sample_id: str, reps: int, timeout_s: float) -> dict:
    """Per repetition and page (interleaved): a first visit in a fresh browser, then a repeat visit in it."""
    runs: dict[str, dict[str, list]] = {name: {"cold": [], "warm": []} for name in pages}
    for rep in range(reps):
        for name in pages:
            spec = PAGES[name]
            url = base + spec["path"].format(id=sample_id)
            browser = Browser(playwright)
            browser.context.add_init_script(LONGTASK_JS)
            try:
                for visit in ("cold", "warm"):
                    page, wall = open_page(browser, url, spec["state"], timeout_s)
                    summary = timing_summary(page.evaluate(TIMING_JS))
                    summary["wall_s"] = wall
                    runs[name][visit].append(summary)
                    page.close()
            finally:
                browser.close()
            cold, warm = runs[name]["cold"][-1], runs[name]["warm"][-1]
            full = f", full resolution {cold['full_resolution_ms']:.0f} ms" if cold["full_resolution_ms"] else ""
            log(f"  {rep + 1}/{reps} {name:8s}: first frame {cold['first_frame_ms']:.0f} ms{full}; "
                f"repeat visit {warm['first_frame_ms']:.0f} ms")
    summary = {}
    for name, visits in runs.items():
        summary[name] = {}
        for visit, items in visits.items():
            summary[name][visit] = {key: _spread([r[key] for r in items]) for key in (
                "first_frame_ms", "full_resolution_ms", "html_ms", "scripts_ms", "sample_json_ms",
                "textures_requested_ms", "last_texture_before_first_frame_ms", "first_frame_after_textures_ms",
                "long_tasks_before_first_frame_ms", "long_tasks_after_textures_ms",
                "longest_task_before_first_frame_ms")}
            summary[name][visit]["textures_before_first_frame"] = items[-1]["textures_before_first_frame"]
            summary[name][visit]["texture_bytes_before_first_frame"] = items[-1]["texture_bytes_before_first_frame"]
            summary[name][visit]["textures_total"] = items[-1]["textures_total"]
            summary[name][visit]["texture_bytes_total"] = items[-1]["texture_bytes_total"]
    return {"runs": runs, "summary": summary}


def heap_window(page, cdp, seconds: float, interval: int, resolver: Resolver) -> dict:
    before = page.evaluate(FRAMES_JS)
    cdp.send("HeapProfiler.startSampling", {"samplingInterval": interval,
                                            "includeObjectsCollectedByMajorGC": True,
                                            "includeObjectsCollectedByMinorGC": True})
    t0 = time.perf_counter()
    time.sleep(seconds)
    profile = cdp.send("HeapProfiler.stopSampling")["profile"]
    wall = time.perf_counter() - t0
    after = page.evaluate(FRAMES_JS)
    frames = (after["frames"] - before["frames"]) if after["frames"] is not None else 0
    result = analyse_heap(profile, frames, resolver, interval)
    result["seconds"] = wall
    result["frames_before"] = before["frames"]
    return result


def frame_window(page, cdp, seconds: float) -> dict:
    metrics = lambda: {m["name"]: m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]}  # noqa: E731
    page.evaluate(RAF_START_JS)
    d0 = page.evaluate(DRAWS_READ_JS)
    m0, c0, b0, t0 = metrics(), chromium_cpu(), busy_seconds(), time.perf_counter()
    time.sleep(seconds)
    m1, c1, b1, t1 = metrics(), chromium_cpu(), busy_seconds(), time.perf_counter()
    d1 = page.evaluate(DRAWS_READ_JS)
    stamps = page.evaluate(RAF_STOP_JS)
    intervals = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
    frames = max(len(intervals), 1)
    cpu = cpu_delta(c0, c1)
    chromium_total = sum(cpu.values())
    wall = t1 - t0
    return {
        "seconds": wall, "frames": len(intervals),
        "interval_ms": {"median": _pct(intervals, 50), "p95": _pct(intervals, 95), "p99": _pct(intervals, 99),
                        "max": max(intervals, default=float("nan")), "mean": statistics.fmean(intervals) if intervals
                        else float("nan")},
        "fps": len(intervals) / ((stamps[-1] - stamps[0]) / 1000) if len(stamps) > 1 else 0.0,
        "main_thread_ms_per_frame": {k: (m1[k] - m0[k]) * 1000 / frames for k in
                                     ("TaskDuration", "ScriptDuration", "ThreadTime", "LayoutDuration",
                                      "RecalcStyleDuration") if k in m0 and k in m1},
        "cpu_ms_per_frame": {k: v * 1000 / frames for k, v in sorted(cpu.items())},
        # the draws between the two reads belong to the len(stamps) frames the collector saw
        "draw_calls_per_frame": (d1[0] - d0[0]) / max(len(stamps), 1) if d0 and d1 else None,
        "triangles_per_frame": (d1[1] - d0[1]) / 3 / max(len(stamps), 1) if d0 and d1 else None,
        "chromium_cpu_cores": chromium_total / wall,
        "machine_cpu_cores": (b1 - b0) / wall,
        "other_cpu_cores": max(0.0, (b1 - b0) - chromium_total) / wall,
    }


def _app_recurring(h: dict) -> float:
    return h["by_category"].get("app", {}).get("recurring_bytes_per_frame", 0.0)


def measure_steady(playwright, base: str, name: str, sample_id: str, args, resolver: Resolver, *,
                   size: dict | None = None, alloc: bool = True) -> dict:
    """Three fresh browsers. Default V8: load, warm up, frame window, heap window. Fast tiering, with
    and without inlining, small viewport: load, animate until the frame loop is optimised, heap window."""
    spec = PAGES[name]
    url = base + spec["path"].format(id=sample_id, **(size or {}))
    result: dict = {}
    browser = Browser(playwright)
    browser.context.add_init_script(DRAWS_JS)
    try:
        page, _ = open_page(browser, url, spec["state"], args.timeout)
        cdp = browser.context.new_cdp_session(page)
        cdp.send("Performance.enable")
        cdp.send("HeapProfiler.enable")
        result["gl"] = page.evaluate(GL_JS)
        result["canvas"] = page.evaluate(CANVAS_JS)
        time.sleep(args.warmup)
        result["frames"] = frame_window(page, cdp, args.window)
        if alloc:
            result["heap_late"] = heap_window(page, cdp, args.heap_seconds, args.heap_interval, resolver)
        result["page_stats"] = page.evaluate(FRAMES_JS)
    finally:
        browser.close()
    f = result["frames"]
    if not alloc:
        log(f"  {name:8s}: frame interval median {f['interval_ms']['median']:.1f} ms, p95 "
            f"{f['interval_ms']['p95']:.1f} ms ({f['fps']:.1f} fps) at {_canvas(result.get('canvas'))}")
        return result
    for key, extra in (("heap_optimised", FAST_TIERING), ("heap_optimised_no_inlining", FAST_TIERING_NO_INLINING)):
        browser = Browser(playwright, extra, viewport=ALLOC_VIEWPORT)
        try:
            page, _ = open_page(browser, url, spec["state"], args.timeout)
            cdp = browser.context.new_cdp_session(page)
            cdp.send("HeapProfiler.enable")
            t0 = time.perf_counter()
            while time.perf_counter() - t0 < args.tier_timeout:
                frames = page.evaluate(FRAMES_JS)["frames"]
                if frames is None or frames >= args.tier_frames:
                    break
                time.sleep(0.25)
            result[key] = heap_window(page, cdp, args.heap_seconds, args.heap_interval, resolver)
            result[key]["warmup_s"] = time.perf_counter() - t0
        finally:
            browser.close()
    hl, ho = result["heap_late"], result["heap_optimised"]
    hn = result["heap_optimised_no_inlining"]
    log(f"  {name:8s}: frame interval median {f['interval_ms']['median']:.1f} ms, p95 {f['interval_ms']['p95']:.1f} ms "
        f"({f['fps']:.1f} fps); main thread {f['main_thread_ms_per_frame'].get('TaskDuration', float('nan')):.1f} "
        f"ms/frame; frame loop allocates {hl['loop_bytes_per_frame']:,.0f} "
        f"→ optimised {ho['loop_bytes_per_frame']:,.0f} B/frame (recurring {ho['loop_recurring_bytes_per_frame']:,.0f}; "
        f"own code recurring {_app_recurring(hl):,.0f} → {_app_recurring(ho):,.0f}, "
        f"without inlining {_app_recurring(hn):,.0f})")
    return result


def viewer_available(playwright, base: str, sample_id: str, timeout_s: float = 30.0) -> tuple[bool, str, dict | None]:
    """Does /samples/{id} run the viewer (sets body[data-viewer])? Waits up to timeout_s. Also its canvas."""
    browser = Browser(playwright)
    try:
        page = browser.context.new_page()
        page.goto(base + PAGES["classic"]["path"].format(id=sample_id), wait_until="commit")
        deadline = time.perf_counter() + timeout_s
        state = None
        while time.perf_counter() < deadline:
            state = page.evaluate(STATE_JS, "viewer")
            if state in ("ready", "error"):
                break
            if state is None and time.perf_counter() > deadline - timeout_s + 10:
                break  # nothing set after 10 s: no viewer on this page
            time.sleep(0.2)
        if state == "ready":
            return True, "ready", page.evaluate(CANVAS_JS)
        if state == "error":
            return False, f"the viewer reports an error: {page.evaluate(ERROR_JS)}", None
        text = page.evaluate("() => document.body ? document.body.innerText.slice(0, 120) : ''")
        return False, f"no viewer on /samples/{{id}} (body[data-viewer] = {state!r}; page text {text!r})", None
    finally:
        browser.close()


# --------------------------------------------------------------------------- report


def _ms(value) -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.0f}"


def _ms1(value) -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.1f}"


def _per_mpx(ms: float | None, c: dict | None) -> str:
    return f" ({ms / (c['width'] * c['height'] / 1e6):.0f})" if ms and c and c.get("width") else ""


def _canvas(c: dict | None) -> str:
    if not c:
        return "–"
    return f"{c['width']} × {c['height']} ({'on' if c.get('antialias') else 'off'})"


def _range(s: dict) -> str:
    if not s or s.get("median") is None:
        return "–"
    return f"{s['median']:.0f} ({s['min']:.0f}–{s['max']:.0f})"


def _own_code_verdict(steady: dict) -> str:
    """What the page's own code allocates per frame once optimised (from both optimised windows)."""
    opt, raw = steady.get("heap_optimised"), steady.get("heap_optimised_no_inlining")
    if not opt:
        return "not measured"
    sites = [s for h in (opt, raw) if h for s in h["app_sites"] if s["recurring"]]
    objects = [s for s in sites if s["size"] != 12]
    app = opt["by_category"].get("app", {})
    total = app.get("recurring_bytes_per_frame", 0.0)
    if objects:
        top = max(objects, key=lambda s: s["bytes_per_frame"])
        return (f"**allocates objects every frame**: {top['objects_per_frame']:.1f} × {top['size']} B at "
                f"`{top['stack'][:160]}` (and {len(objects) - 1} more sites)")
    if total < 1:
        return "**nothing** (no recurring allocation in its own code)"
    return (f"no objects; {total:,.0f} B/frame of boxed numbers "
            f"({app.get('recurring_objects_per_frame', 0):.1f} per frame, in "
            + ", ".join(sorted({s["stack"].split(" ← ")[0] for s in opt["app_sites"] if s["recurring"]})) + ")")


#: What each baseline is called next to a ratio to it.
BASELINE_SHORT = {"baseline": "standard", "physical-sheen": "physical + sheen"}
#: The issue's target: the viewer's frame interval within this factor of the standard baseline's.
FRAME_TARGET = 1.2


def _ratios(name: str, value: float | None, bases: dict[str, float | None]) -> str:
    """" (1.43× standard, 1.05× physical + sheen)": a viewer page against every baseline measured, the
    physical + sheen page against the standard one, nothing for the standard page."""
    wanted = [] if name == "baseline" else ["baseline"] if name in BASELINE_PAGES else list(BASELINE_PAGES)
    parts = [f"{value / bases[b]:.2f}× {BASELINE_SHORT[b]}" for b in wanted if value and bases.get(b)]
    return f" ({', '.join(parts)})" if parts else ""


def _summary(results: dict, labels: dict) -> list[str]:
    st = results.get("startup", {}).get("summary", {})
    steady = results.get("steady", {})
    if not st and not steady:
        return []
    lines = ["## Summary", "", "| page | first frame (median) | frame interval (median) | GPU process CPU per frame "
             "| frame loop, optimised: all / own code (bytes per frame) | own code in the frame loop |",
             "|---|---:|---:|---:|---:|---|"]
    base = {b: {"ff": st.get(b, {}).get("cold", {}).get("first_frame_ms", {}).get("median"),
                "fi": steady.get(b, {}).get("frames", {}).get("interval_ms", {}).get("median"),
                "gpu": steady.get(b, {}).get("frames", {}).get("cpu_ms_per_frame", {}).get("gpu-process")}
            for b in BASELINE_PAGES}
    of = lambda key: {b: base[b][key] for b in BASELINE_PAGES}  # noqa: E731
    verdicts = []
    for name in results["pages"]:
        ff = st.get(name, {}).get("cold", {}).get("first_frame_ms", {}).get("median")
        s = steady.get(name, {})
        fi = s.get("frames", {}).get("interval_ms", {}).get("median")
        gpu = s.get("frames", {}).get("cpu_ms_per_frame", {}).get("gpu-process")
        opt = s.get("heap_optimised")
        alloc = (f"{opt['loop_bytes_per_frame']:,.0f} / "
                 f"{opt['by_category'].get('app', {}).get('recurring_bytes_per_frame', 0):,.0f}") if opt else "–"
        lines.append(f"| {labels[name]} | {_ms(ff)} ms{_ratios(name, ff, of('ff'))} | "
                     f"{_ms1(fi)} ms{_ratios(name, fi, of('fi'))} | {_ms(gpu)} ms{_ratios(name, gpu, of('gpu'))} | "
                     f"{alloc} | {_own_code_verdict(s) if s else '–'} |")
        if name in VIEWER_PAGES and fi and base["baseline"]["fi"]:
            verdicts.append(_verdict(name, s, steady.get("baseline", {})))
    lines.append("")
    if verdicts:
        lines += [f"Target: the viewer's frame interval within {FRAME_TARGET:g}× the standard page's, same pixel ratio "
                  f"and maps — " + "; ".join(verdicts) + ". The median is a whole number of display refreshes "
                  "(6 against 5 is 1.2); the mean over the window is not quantised that way.", ""]
    return lines


def _verdict(name: str, page: dict, baseline: dict) -> str:
    """"cloth: median 1.20× (not met), mean 1.12× (met)": the frame interval's median and mean against the
    standard page's, each judged strictly against the target (the timestamps' 0.1 ms rounding included)."""
    parts = []
    for stat in ("median", "mean"):
        ratio = page["frames"]["interval_ms"][stat] / baseline["frames"]["interval_ms"][stat]
        parts.append(f"{stat} {ratio:.4f}× ({'met' if ratio <= FRAME_TARGET else 'not met'})")
    return f"{name}: " + ", ".join(parts)


def _heap_windows(steady: dict, pages, windows):
    """(page, window key, window label, heap figures) for every heap window measured, page by page."""
    for name in pages:
        for key, label in windows:
            figures = steady.get(name, {}).get(key)
            if figures:
                yield name, key, label, figures

def render_markdown(results: dict) -> str:
    m = results["machine"]
    pages = results["pages"]
    lines = ["# 3D viewer benchmark", ""]
    sample = results.get("sample", {})
    lines.append(f"Run {results['date']} ({'quick' if results['quick'] else 'full'}, {results['run_time_s']:.0f} s). "
                 f"Headless Chromium {m.get('chromium', '?')}, software GL ({(m.get('gl') or {}).get('renderer', '?')}), "
                 f"viewport {VIEWPORT['width']} × {VIEWPORT['height']} at device pixel ratio 1, mannequin model "
                 f"({results.get('triangles', '?')} triangles), sample “{sample.get('name', '?')}” "
                 f"(repeat {sample.get('repeat', {}).get('x_mm', '?')} × {sample.get('repeat', {}).get('y_mm', '?')} mm, "
                 f"`selvedge demo --size {results['catalogue']['size']}`).")
    lines.append("")
    if not results.get("viewer_available", True):
        lines += [f"**The viewer was not measured**: {results.get('viewer_note', '')}. Only the baseline's figures "
                  "are below.", ""]
    labels = {name: PAGES[name]["label"] for name in [*pages, "baseline-fit"]}
    lines += _summary(results, labels)

    st = results.get("startup", {}).get("summary", {})
    if st:
        reps = results["startup"]["reps"]
        lines += [f"## Navigation → first rendered frame (ms; median and range of {reps})", "",
                  "First visit: a fresh browser each time (empty HTTP, code and shader caches). Repeat visit: the same "
                  "page opened again in that browser.", "",
                  "| page | first frame | full resolution | repeat visit: first frame | scripts | sample JSON | "
                  "textures requested → received | first frame after the textures | main thread in long tasks "
                  "before the first frame (after the textures) |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for name in pages:
            cold, warm = st[name]["cold"], st[name]["warm"]
            lines.append(
                f"| {labels[name]} | **{_range(cold['first_frame_ms'])}** | {_range(cold['full_resolution_ms'])} | "
                f"{_range(warm['first_frame_ms'])} | {_ms(cold.get('scripts_ms', {}).get('median'))} | "
                f"{_ms(cold.get('sample_json_ms', {}).get('median'))} | {_ms(cold.get('textures_requested_ms', {}).get('median'))} → "
                f"{_ms(cold.get('last_texture_before_first_frame_ms', {}).get('median'))} "
                f"({cold['textures_before_first_frame']}, {cold['texture_bytes_before_first_frame'] / 1024:.0f} KiB) | "
                f"{_ms(cold.get('first_frame_after_textures_ms', {}).get('median'))} | "
                f"{_ms(cold.get('long_tasks_before_first_frame_ms', {}).get('median'))} "
                f"({_ms(cold.get('long_tasks_after_textures_ms', {}).get('median'))}) |")
        lines += ["", "Columns after the first three: first visit, medians, ms from navigation start: when the last "
                  "script, the sample's JSON and the textures drawn in the first frame arrived (last byte; requested "
                  "= first request sent), the gap from the last of those textures to the first frame, and the "
                  "main thread's time in long tasks (> 50 ms each) before the first frame.", ""]

    steady = results.get("steady", {})
    if steady:
        lines += [f"## Frame time at {VIEWPORT['width']} × {VIEWPORT['height']}, model spinning "
                  f"({results['options']['window']:g} s window after {results['options']['warmup']:g} s + "
                  f"{results['options']['heap_seconds']:g} s)", "",
                  "| page | frame interval median | p95 | fps | main thread per frame (tasks / script) | "
                  "renderer CPU per frame | GPU process CPU per frame (per megapixel) | Chromium cores busy | "
                  "canvas (antialias) | "
                  "draw calls / triangles per frame |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for name in [*pages, "baseline-fit"]:
            if name not in steady:
                continue
            f = steady[name]["frames"]
            mt = f["main_thread_ms_per_frame"]
            cpu = f["cpu_ms_per_frame"]
            lines.append(f"| {labels[name]} | **{_ms1(f['interval_ms']['median'])} ms** | {_ms1(f['interval_ms']['p95'])} ms | "
                         f"{f['fps']:.1f} | {_ms1(mt.get('TaskDuration'))} / {_ms1(mt.get('ScriptDuration'))} ms | "
                         f"{_ms1(cpu.get('renderer'))} ms | {_ms1(cpu.get('gpu-process'))} ms"
                         f"{_per_mpx(cpu.get('gpu-process'), steady[name].get('canvas'))} | "
                         f"{f['chromium_cpu_cores']:.2f} of {m['cores']} | {_canvas(steady[name].get('canvas'))} | "
                         f"{_ms1(f.get('draw_calls_per_frame'))} / {_ms(f.get('triangles_per_frame'))} |")
        lines += ["", "Frame interval: between requestAnimationFrame timestamps (vsync-aligned, so multiples of "
                  "~16.7 ms). Main thread: CDP `Performance.getMetrics` TaskDuration / ScriptDuration over the window "
                  "÷ frames. CPU: user + system time of each Chromium process (`/proc`) ÷ frames; with SwiftShader the "
                  "GPU process does the rasterisation on the CPU.", ""]

        windows = (("heap_late", "default V8"), ("heap_optimised", "optimised"),
                   ("heap_optimised_no_inlining", "optimised, no inlining"))
        lines += ["## Allocation in the frame loop (V8 heap sampling; bytes per frame)", "",
                  "*Recurring*: allocation sites (stack and object size) that allocate at least "
                  f"{RECURRING_PER_FRAME:g} objects per frame; the rest is *one-off* (optimised code, feedback "
                  "vectors, a list growing once). *Default V8*: at "
                  f"{VIEWPORT['width']} × {VIEWPORT['height']}, after the frame-time window. *Optimised*: "
                  "a separate browser with V8's tier-up thresholds divided by 100, at "
                  f"{ALLOC_VIEWPORT['width']} × {ALLOC_VIEWPORT['height']}, sampled after "
                  f"{results['options']['tier_frames']} frames, when the frame loop runs optimised code; "
                  "*no inlining*: the same with inlining off, so that each allocation is attributed to the function "
                  "that made it (with inlining, V8 reports code inlined into a caller as that caller, so the "
                  "*optimised* row's split between own code and three.js is not reliable; its total is).", "",
                  "| page | window | frames | all | recurring | recurring in own code (of it boxed numbers) | "
                  "recurring in three.js | recurring, other | one-off | outside the loop (whole window) |",
                  "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for name, _, label, h in _heap_windows(steady, pages, windows):
            cat = h["by_category"]
            rec = lambda c, cat=cat: cat.get(c, {}).get("recurring_bytes_per_frame", 0.0)  # noqa: E731
            app_boxed = cat.get("app", {}).get("recurring_boxed_bytes_per_frame", 0.0)
            lines.append(f"| {labels[name]} | {label} (after {h['frames_before']} frames) | {h['frames']} | "
                         f"{h['loop_bytes_per_frame']:,.0f} | {h['loop_recurring_bytes_per_frame']:,.0f} | "
                         f"**{rec('app'):,.0f}** ({app_boxed:,.0f}) | {rec('three.js'):,.0f} | "
                         f"{rec('other'):,.0f} | "
                         f"{h['loop_bytes_per_frame'] - h['loop_recurring_bytes_per_frame']:,.0f} | "
                         f"{h['outside_loop_bytes']:,.0f} B |")
        lines.append("")
        for name in pages:
            if name not in steady:
                continue
            for _, key, label, h in _heap_windows(steady, [name], windows):
                app = [site for site in h["app_sites"] if site["recurring"]]
                if app:
                    lines += [f"Own code allocating every frame, {labels[name]}, {label} window "
                              "(innermost frame first):", ""]
                    for site in app[:3 if key == "heap_late" else 5]:
                        kind = "boxed number" if site["size"] == 12 else f"{site['size']}-byte object"
                        lines.append(f"- {site['bytes_per_frame']:,.0f} B/frame ({site['objects_per_frame']:.1f} × "
                                     f"{kind}): `{site['stack'][:300]}`")
                    lines.append("")
            h = steady[name].get("heap_late")
            others = {k: v for k, v in (h or {}).get("outside_loop_top", {}).items()
                      if not re.fullmatch(r"\([A-Z0-9_ ]+\)", k)}  # not VM states such as (IDLE_EXTERNAL)
            if others:
                lines += [f"Outside the frame loop, {labels[name]}, default V8 window ({h['seconds']:.0f} s): "
                          + "; ".join(f"`{k}` {v:,.0f} B" for k, v in others.items()), ""]
            h = steady[name].get("heap_optimised_no_inlining")
            if h and h["three_recurring_by_entry"]:
                lines += [f"three.js's recurring allocation, {labels[name]}, optimised window without inlining, by "
                          "where it was "
                          "entered: " + "; ".join(f"`{k}` {v:,.0f} B" for k, v in
                                                  list(h["three_recurring_by_entry"].items())[:4]), ""]
    lines += ["## Method", ""]
    lines += [
        "- **Pages.** The viewer at `/samples/{id}?model=mannequin&spin=model&shading=classic|cloth`, and the "
        "baseline `/bench.html?sample={id}&model=mannequin` (web/src/bench/plainScene.ts): `WebGLRenderer` "
        "(antialias), the viewer's own mannequin geometry (`createCatalogueModel`), `MeshStandardMaterial` with the "
        "repeat tile as `map` (sRGB) and `normalMap` loaded with `TextureLoader`, one directional + one ambient light, "
        "`setAnimationLoop` turning the model; the second baseline (`&material=physical-sheen`) the same with "
        "`MeshPhysicalMaterial` and a sheen lobe at the viewer's fixed cloth defaults (sheen 1, #999999, roughness "
        "0.45), the model the cloth shading draws. Both at device pixel ratio 1, as the viewer. Served by "
        "`selvedge serve` on loopback from the built front end.",
        "- **First frame** is the page's `selvedge:first-frame` performance mark (set right after the first "
        "`renderer.render()` with the textures in use; the viewer's first frame draws the smallest map level with "
        "the GPU's own mipmaps, and `selvedge:full-resolution` follows once a frame with the full-resolution Gaussian "
        "mip chains is drawn), relative to navigation start. The viewer's maps are fetched by its map worker, whose "
        "requests are not in the page's resource timing: the page reports them (`selvedgeViewer.mapFiles()`) and "
        "they count as the viewer's textures. The browser (`--use-angle=swiftshader`) is launched afresh for each "
        "repetition; the pages are interleaved.",
        "- **Frame time** is measured by a requestAnimationFrame callback the benchmark adds (timestamps into a "
        "preallocated typed array) while the page animates on its own; CPU per frame from CDP and `/proc` over the "
        "same window.",
        f"- **Allocation**: `HeapProfiler.startSampling` with a {results['options']['heap_interval']}-byte mean "
        "sampling interval — at 1 byte every allocation is recorded with its size and stack (V8 scales samples to "
        "estimated bytes; at this interval the scale is 1) — and `includeObjectsCollectedByMajorGC/MinorGC`, so "
        "garbage is counted, not just survivors. A sample is *in the frame loop* when its stack passes through "
        "three.js's `onAnimationFrame` (`setAnimationLoop`'s requestAnimationFrame callback); it is attributed to "
        "the innermost frame with a source (builtins such as `Array.prototype.push` go to their caller), mapped "
        "through the build's sourcemaps: *own code* is web/src, *three.js* node_modules/three, *other* anything "
        "else. Frames per window from the page's own counter. 12-byte objects are heap numbers (boxed doubles): "
        "code still in V8's interpreter or baseline tier boxes floating-point results, and at software GL's frame "
        "rate the frame loop reaches the optimising tiers only after minutes (Maglev after 400 calls, TurboFan "
        "after 3000), hence the *optimised* window. Its browser runs with "
        f"`{FAST_TIERING[0]}`: the same compilers sooner, not different code. Without inlining "
        "(`--no-turbo-inlining --no-maglev-inlining`) every call is a real call, so a double passed as an argument "
        "is boxed: boxed numbers in that row can be the flag's own doing; other objects are real allocations.",
        "- **What the heap sampling cannot see**: memory outside the V8 JavaScript heap — ArrayBuffer backing "
        "stores (only the small JS wrapper is counted), Blink's own C++ objects (WebGL call bookkeeping, the "
        "requestAnimationFrame callback records), GPU process and driver memory, the compositor. It sees what "
        "JavaScript allocates, including what V8 builtins allocate on its behalf, and nothing that optimised code "
        "avoided allocating (escape analysis).",
    ]
    lines += ["", "## Machine", ""]
    ram = m.get("ram_bytes")
    lines += [f"- CPU: {m['cpu']}, {m['cores']} cores ({m['cores_usable']} usable), shared by Chromium's "
              "processes, the server and this script",
              f"- RAM: {ram / 1024**3:.1f} GiB" if ram else "- RAM: unknown",
              f"- Chromium {m.get('chromium', '?')} ({CHROMIUM}), flags `{' '.join(CHROMIUM_ARGS)}`",
              f"- WebGL: {(m.get('gl') or {}).get('version', '?')}, {(m.get('gl') or {}).get('renderer', '?')}",
              f"- three.js {m.get('three', '?')}, Playwright (Python) {m.get('playwright', '?')}, Python {m['python']}",
              f"- {m['platform']}; selvedge at {m.get('git', '?')} (Python sources {results.get('source_sha1', '?')}, "
              f"web sources {results['web'].get('web_sha1', '?')})"]
    for note in results.get("notes", []):
        lines.append(f"- note: {note}")
    lines.append("")
    return "\n".join(lines)


# --------------------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    started = time.perf_counter()
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="2 repetitions, 4 s frame window, 2 s heap windows")
    parser.add_argument("--size", type=int, default=256, help="swatch size of `selvedge demo` (default 256: the frames draw the repeat tile, the same at any capture size)")
    parser.add_argument("--reps", type=int, help="first-frame repetitions per page (default 5, quick 2)")
    parser.add_argument("--window", type=float, help="frame-time window, s (default 10, quick 4)")
    parser.add_argument("--warmup", type=float, help="animation before the first heap window, s (default 3, quick 2)")
    parser.add_argument("--heap-seconds", type=float, help="each heap-sampling window, s (default 3, quick 2)")
    parser.add_argument("--heap-interval", type=int, default=1,
                        help="heap sampling interval, bytes (default 1: every allocation is recorded)")
    parser.add_argument("--tier-frames", type=int,
                        help="frames animated with fast tiering before its heap window (default 120, quick 60)")
    parser.add_argument("--tier-timeout", type=float, help="at most this long, s (default 25, quick 15)")
    parser.add_argument("--pages", default="baseline,physical-sheen,classic,cloth",
                        help="pages to measure (default all four: baseline, physical-sheen, classic, cloth)")
    parser.add_argument("--baseline-only", action="store_true", help="only the plain three.js page")
    parser.add_argument("--startup-only", action="store_true",
                        help="only the first-frame measurement (no frame-time or allocation windows)")
    parser.add_argument("--sample", help="sample id (default: the first by name with a repeat tile)")
    parser.add_argument("--web-dist", type=Path, help="built front end to serve (default the package's)")
    parser.add_argument("--build", action="store_true", help="run `npm run build` in web/ first")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds a page may take to be ready")
    parser.add_argument("--rebuild-catalogue", action="store_true", help="run `selvedge demo` again")
    parser.add_argument("--out", type=Path, default=BENCH / "out", help="cache and scratch folder")
    parser.add_argument("--no-write", action="store_true", help="do not write results.md / results.json")
    parser.add_argument("--from-json", type=Path, metavar="RESULTS_JSON",
                        help="measure nothing: print (and write results.md from) an earlier results.json")
    args = parser.parse_args(argv)
    if args.from_json:
        markdown = render_markdown(json.loads(args.from_json.read_text()))
        print(markdown)
        if not args.no_write:
            (HERE / "results.md").write_text(markdown, encoding="utf-8")
        return 0
    args.reps = args.reps or (2 if args.quick else 5)
    args.window = args.window or (4.0 if args.quick else 10.0)
    args.warmup = args.warmup if args.warmup is not None else (2.0 if args.quick else 3.0)
    args.heap_seconds = args.heap_seconds or (2.0 if args.quick else 3.0)
    args.tier_timeout = args.tier_timeout or (15.0 if args.quick else 25.0)
    args.tier_frames = args.tier_frames or (60 if args.quick else 120)
    pages = ["baseline"] if args.baseline_only else [p.strip() for p in args.pages.split(",") if p.strip()]
    unknown = [p for p in pages if p not in (*BASELINE_PAGES, *VIEWER_PAGES)]
    if unknown:
        parser.error(f"unknown pages {unknown}; choose from {[*BASELINE_PAGES, *VIEWER_PAGES]}")

    if not SELVEDGE.is_file():
        log(f"error: {SELVEDGE} not found; run make install")
        return 2
    if not CHROMIUM.is_file():
        log(f"error: {CHROMIUM} not found (apt-get install chromium)")
        return 2
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        log("error: the playwright package is not installed in the venv (make install)")
        return 2
    if args.build:
        log("front end: npm run build")
        done = subprocess.run(["npm", "run", "build"], cwd=WEB, capture_output=True, text=True)
        if done.returncode != 0:
            log(f"error: npm run build failed:\n{(done.stderr or done.stdout)[-2000:]}")
            return 2
    from selvedge.server.settings import BUILT_FRONT_END

    web_dist = (args.web_dist or BUILT_FRONT_END).resolve()
    web = web_state(web_dist)
    if not web["has_bench_page"]:
        log(f"error: {web_dist} has no bench.html; build the front end (cd web && npm run build, or --build)")
        return 2
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    source_at_start = source_hash()
    machine = host_info()
    machine.update(versions())
    results: dict = {"date": datetime.now(timezone.utc).isoformat(timespec="seconds"), "quick": args.quick,
                     "source_sha1": source_at_start, "machine": machine, "web": web, "pages": pages, "notes": [],
                     "options": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}}
    if web.get("stale"):
        results["notes"].append("the built front end is older than web/ sources (rebuild with --build)")
        log("warning: the built front end is older than web/ sources")
    if not web["maps"]:
        results["notes"].append("the build has no sourcemaps: allocations cannot be attributed")

    demo = ensure_demo(out, args.size, rebuild=args.rebuild_catalogue)
    catalogue = demo["folder"] / "catalogue"
    results["catalogue"] = {"folder": str(demo["folder"].relative_to(REPO)) if demo["folder"].is_relative_to(REPO)
                            else str(demo["folder"]), "size": args.size, "reused": demo["reused"]}
    log(f"catalogue: {catalogue} ({'cached' if demo['reused'] else 'built'})")

    port = free_port()
    env_before = os.environ.get("SELVEDGE_WEB_DIST")
    os.environ["SELVEDGE_WEB_DIST"] = str(web_dist)  # the server (a child) serves this build
    server = Server(serve_command(catalogue, port), port, out / "viewer-serve.log")
    status = 0
    try:
        results["server_ready_s"] = server.wait_ready()
        base = f"http://127.0.0.1:{port}"
        results["sample"] = sample = pick_sample(port, args.sample)
        log(f"sample: {sample['name']} ({sample['id']}), repeat {sample['repeat']}")
        resolver = Resolver(web_dist)
        with sync_playwright() as playwright:
            probe = Browser(playwright)
            try:
                machine["chromium"] = probe.browser.version
                page = probe.context.new_page()
                page.goto(base + PAGES["baseline"]["path"].format(id=sample["id"]), wait_until="commit")
                page.wait_for_function(READY_JS, arg=["bench", "ready"], polling=100, timeout=args.timeout * 1000)
                machine["gl"] = page.evaluate(GL_JS)
                results["triangles"] = page.evaluate("() => window.benchScene.triangles")
            finally:
                probe.close()
            if any(p in VIEWER_PAGES for p in pages):
                ok, why, canvas = viewer_available(playwright, base, sample["id"])
                results["viewer_available"] = ok
                results["viewer_canvas"] = canvas
                if not ok:
                    results["viewer_note"] = why
                    log(f"warning: {why}; measuring the baseline only")
                    pages = [p for p in pages if p not in VIEWER_PAGES]
                    results["pages"] = pages
                    status = 1
            log(f"first frame: {args.reps} repetitions x {len(pages)} pages (fresh browser each)")
            results["startup"] = measure_startup(playwright, base, pages, sample["id"], args.reps, args.timeout)
            results["startup"]["reps"] = args.reps
            log(f"frame time and allocation: {args.warmup:g} s warm-up, {args.heap_seconds:g} s heap, "
                f"{args.window:g} s frames, {args.heap_seconds:g} s heap per page")
            results["steady"] = {} if args.startup_only else {
                name: measure_steady(playwright, base, name, sample["id"], args, resolver) for name in pages}
            canvas = results.get("viewer_canvas")
            if not args.startup_only and "baseline" in pages and canvas and (canvas["cssWidth"], canvas["cssHeight"]) != (
                    VIEWPORT["width"], VIEWPORT["height"]):
                results["steady"]["baseline-fit"] = measure_steady(
                    playwright, base, "baseline-fit", sample["id"], args, resolver, alloc=False,
                    size={"width": canvas["cssWidth"], "height": canvas["cssHeight"]})
        if resolver.missing:
            results["notes"].append(f"no sourcemap for {sorted(resolver.missing)}: their frames count as other")
    finally:
        server.stop()
        if env_before is None:
            os.environ.pop("SELVEDGE_WEB_DIST", None)
        else:
            os.environ["SELVEDGE_WEB_DIST"] = env_before

    source_at_end = source_hash()
    if source_at_end != source_at_start:
        results["notes"].insert(0, f"WARNING: src/selvedge changed during the run ({source_at_start} -> "
                                   f"{source_at_end})")
    if web_state(web_dist)["assets"] != web["assets"]:
        results["notes"].insert(0, "WARNING: the front end was rebuilt during the run; the figures mix builds")
    others = [s["frames"]["other_cpu_cores"] for s in results.get("steady", {}).values()]
    if others and max(others) > 0.2:
        results["notes"].append(f"processes other than Chromium used up to {max(others):.2f} cores during the frame "
                                "windows: the figures are disturbed")
    results["run_time_s"] = time.perf_counter() - started
    if not args.no_write:  # the figures first, so a failing report loses nothing
        (HERE / "results.json").write_text(json.dumps(results, indent=2, default=str), encoding="utf-8")
    markdown = render_markdown(results)
    print(markdown)
    if not args.no_write:
        (HERE / "results.md").write_text(markdown, encoding="utf-8")
        log(f"wrote {HERE / 'results.md'} and {HERE / 'results.json'}")
    log(f"run time {results['run_time_s']:.0f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())
