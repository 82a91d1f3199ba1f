"""The viewer's first frame: drawn from the smallest map level with the GPU's own mipmaps before the
full-resolution maps (the worker's Gaussian mip chains) are in, then replaced by them; the view it
settles on is the full-resolution one, whatever the order the maps came in; no shader is compiled twice
on the way.

Nothing here measures time: the checks are on the order of events (the page's phases and performance
marks, the shader links) and on pictures, with bounded waits only. To hold the view at its first frame,
the page's requests to the map worker for mip chains are kept back (a wrapper on `Worker.postMessage`,
matching the request's `kind`, web/src/viewer/loading/mipWorker.ts) until the test lets them go.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from .conftest import STILL

# Records every shader program the page links: which canvas's context, whether the first frame had
# already been drawn (an order of events, not a time), and its sources.
_LINK_RECORDER = """
window.__links = [];
const link = WebGL2RenderingContext.prototype.linkProgram;
WebGL2RenderingContext.prototype.linkProgram = function (program) {
    const shaders = this.getAttachedShaders(program) || [];
    const sources = shaders.map((shader) => this.getShaderSource(shader)).join('\\n----\\n');
    window.__links.push({canvas: (this.canvas && this.canvas.className) || '', afterFirstFrame: performance.getEntriesByName('selvedge:first-frame', 'mark').length > 0, sources});
    return link.call(this, program);
};
"""

# Keeps the page's 'chains' requests to the map worker until window.__releaseChains() is called.
_CHAINS_HOLD = """
window.__heldChains = [];
window.__chainsReleased = false;
const post = Worker.prototype.postMessage;
Worker.prototype.postMessage = function (message, ...rest) {
    if (message && message.kind === 'chains' && !window.__chainsReleased) {
        window.__heldChains.push(() => post.call(this, message, ...rest));
        return;
    }
    return post.call(this, message, ...rest);
};
window.__releaseChains = () => {
    window.__chainsReleased = true;
    for (const send of window.__heldChains.splice(0)) send();
};
"""

# The page's own performance marks in the order they were made (the timeline lists them so), with details.
_MARKS = """() => performance.getEntriesByType('mark').filter((mark) => mark.name.startsWith('selvedge:'))
    .map((mark) => ({name: mark.name, detail: mark.detail}))"""


def _marks(page, name: str) -> list[dict]:
    return [mark for mark in page.evaluate(_MARKS) if mark["name"] == name]

#: The twill far away (as in test_far_away.py): 1.17 mm a pixel, 4.7 texels, where mip levels decide the picture.
FAR_MM = 1.17 * 360 / (2 * math.tan(math.radians(35.0 / 2)))
#: The viewer's background (#e9e8e4): what is not it is the swatch (or the light's marker).
BACKGROUND = (0xE9, 0xE8, 0xE4)


def _mip_count(width: int, height: int) -> int:
    return int(math.floor(math.log2(max(width, height)))) + 1


@pytest.mark.parametrize("shading", ["classic", "cloth"])
def test_first_frame_comes_before_the_full_resolution_maps(viewer, site, shading):
    page = viewer.page
    page.add_init_script(_LINK_RECORDER)
    viewer.open("rib", shading=shading, **STILL)

    # The phases in order: loading, a first frame (preview), then the full-resolution maps.
    states = viewer.states()
    assert "preview" in states and states.index("preview") < states.index("ready") == len(states) - 1, states
    marks = [mark["name"] for mark in page.evaluate(_MARKS)]
    assert marks.count("selvedge:first-frame") == 1 and marks.count("selvedge:full-resolution") == 1, marks
    assert marks.index("selvedge:first-frame") < marks.index("selvedge:full-resolution"), marks
    first = _marks(page, "selvedge:first-frame")
    # The first frame was drawn with the GPU's own mipmaps; the settled view with the worker's chains.
    assert first[0]["detail"] == {"mipmaps": "gpu"}, first
    maps = page.evaluate("() => window.selvedgeViewer.maps()")
    tile = site.samples["rib"]["files"]["tile/albedo"]
    for kind in ("albedo", "normal"):
        info = maps[kind]
        assert info["mipmaps"] == "chain" and info["lodBias"] == -0.5, maps
        assert (info["width"], info["height"]) == (tile["width"], tile["height"]), maps
        assert info["levels"] == _mip_count(tile["width"], tile["height"]), maps

    # Every shader the view draws with was compiled once, before its first frame: the stand-in compile
    # had the variant the maps and the sample's fit ask for, and the full-resolution maps changed none.
    links = [entry for entry in page.evaluate("() => window.__links") if entry["canvas"] == "viewer-canvas"]
    assert links, "the viewer linked no shader program"
    sources = [entry["sources"] for entry in links]
    assert len(set(sources)) == len(sources), f"{len(sources) - len(set(sources))} program(s) linked twice"
    late = [index for index, entry in enumerate(links) if entry["afterFirstFrame"]]
    assert not late, f"programs {late} of {len(links)} were linked after the first frame"


def test_the_settled_view_is_the_full_resolution_one(viewer, browser, site):
    page = viewer.page
    page.add_init_script(_CHAINS_HOLD)
    params = dict(model="swatch", shading="classic", cam=(0, 0, round(FAR_MM, 1)), **STILL)
    page.goto(viewer.url("twill", **params))

    # Held at the first frame: the small level with the GPU's mipmaps, and no full resolution however
    # many frames are drawn while the chains are kept back.
    assert viewer.wait_for_state("preview", "ready", "error") == "preview"
    viewer.rendered()
    preview = viewer.screenshot()
    for _ in range(3):
        viewer.rendered()
    assert page.evaluate("() => document.body.dataset.viewer") == "preview"
    assert _marks(page, "selvedge:full-resolution") == []
    maps = page.evaluate("() => window.selvedgeViewer.maps()")
    assert maps["albedo"]["mipmaps"] == "gpu" and maps["albedo"]["lodBias"] == 0, maps
    assert page.evaluate("() => window.__heldChains.length") == 1

    # Let the chains go: the view settles on the full-resolution maps.
    page.evaluate("() => window.__releaseChains()")
    viewer.wait_ready()
    assert page.evaluate("() => window.selvedgeViewer.maps().albedo.mipmaps") == "chain"
    settled = viewer.screenshot()

    # The same view loaded with nothing held: the settled picture is that one (the order the maps came
    # in leaves nothing behind), and far away it is not the first frame's (the levels matter there).
    context = browser.new_context(viewport=page.viewport_size, device_scale_factor=1)
    try:
        from .conftest import Viewer

        reference = Viewer(context.new_page(), site).open("twill", **params).screenshot()
    finally:
        context.close()
    settled_diff = np.abs(settled.astype(int) - reference.astype(int))
    assert settled_diff.max() <= 2, f"the settled view differs from a plain load's by up to {settled_diff.max()} levels"
    fabric = np.abs(reference.astype(int) - np.array(BACKGROUND)).max(axis=2) > 3
    assert fabric.mean() > 0.05, f"the swatch covers only {fabric.mean():.1%} of the view"
    swap = np.abs(settled.astype(float) - preview.astype(float))[fabric].mean()
    print(f"\nfar twill: the full-resolution maps moved the swatch's pixels by {swap:.2f} levels on average")
    assert swap > 2.0, f"the full-resolution maps changed the far swatch by only {swap:.2f} levels on average"
