"""The sample page's map previews show each map as a person reads it: the normal map opaque (its file
carries the gloss in alpha, which an <img> shows as near-transparent), gloss and height as greyscale
images. Pixels are read from the preview images themselves and compared with the files the server
serves, decoded here."""

from __future__ import annotations

import base64

import cv2
import numpy as np


def _image_rgba(page, selector: str) -> np.ndarray:
    """An <img>'s pixels at its natural size, (H, W, 4) uint8 RGBA, drawn into a canvas in the page (exact
    for an opaque image; a transparent one shows as such in the alpha channel)."""
    url = page.evaluate("""(s) => {
        const img = document.querySelector(s);
        const canvas = document.createElement('canvas');
        canvas.width = img.naturalWidth; canvas.height = img.naturalHeight;
        canvas.getContext('2d').drawImage(img, 0, 0);
        return canvas.toDataURL('image/png');
    }""", selector)
    image = cv2.imdecode(np.frombuffer(base64.b64decode(url.split(",", 1)[1]), np.uint8), cv2.IMREAD_UNCHANGED)
    assert image is not None and image.ndim == 3 and image.shape[2] == 4, "the canvas did not decode as RGBA"
    return np.ascontiguousarray(image[..., [2, 1, 0, 3]])


def _file(site, url: str) -> np.ndarray:
    """A served image as stored (any depth), RGB(A) order."""
    response = site.client.get(url)
    assert response.status_code == 200, url
    image = cv2.imdecode(np.frombuffer(response.content, np.uint8), cv2.IMREAD_UNCHANGED)
    assert image is not None, url
    if image.ndim == 3:
        image = image[..., [2, 1, 0, 3]] if image.shape[2] == 4 else image[..., ::-1]
    return image


def test_normal_preview_is_opaque_and_gloss_and_height_are_greyscale(viewer, site):
    sample = site.samples["rib"]
    page = viewer.open("rib").page
    page.wait_for_function("() => ['normal', 'height', 'gloss'].every((k) => {"
                           " const f = document.querySelector(`.map-preview[data-map=\"${k}\"]`);"
                           " return f && f.dataset.preview === 'ready'; })")

    # The normal map's file is mostly transparent (gloss in alpha): the reason for the canvas.
    stored = _file(site, sample["files"]["web/normal"]["url"])
    assert stored.shape[2] == 4 and stored[..., 3].mean() < 200, "the web normal map has no gloss in alpha"

    normal = _image_rgba(page, '.map-preview[data-map="normal"] img')
    assert (normal[..., 3] == 255).all(), "the normal preview is not opaque"
    assert page.locator(".map-preview canvas").count() == 0  # drawn in a canvas, shown as an image
    rgb = normal[..., :3].astype(float)
    assert rgb.std() > 2 and rgb.max() > 0, "the normal preview is blank"
    # As stored: the file's RGB, not rounded away by its low alpha (a premultiplied copy would be).
    assert normal.shape[:2] == stored.shape[:2], (normal.shape, stored.shape)
    assert np.abs(rgb - stored[..., :3].astype(float)).max() <= 1, "the normal preview's RGB is not the file's"
    # Normals face the viewer: blue (z) mostly above half.
    assert rgb[..., 2].mean() > 128 + 40, rgb[..., 2].mean()

    for kind in ("gloss", "height"):
        pixels = _image_rgba(page, f'.map-preview[data-map="{kind}"] img')
        assert (pixels[..., 3] == 255).all(), f"the {kind} preview is not opaque"
        r, g, b = (pixels[..., k].astype(int) for k in range(3))
        assert (r == g).all() and (g == b).all(), f"the {kind} preview is not greyscale"
        # It shows the map: it follows the file's values.
        source = _file(site, sample["files"][f"map/{kind}"]["url"]).astype(float)
        if source.ndim == 3:
            source = source[..., 0]
        if source.max() > 255:
            source = source / 257.0
        if source.shape != r.shape:
            source = cv2.resize(source, (r.shape[1], r.shape[0]), interpolation=cv2.INTER_AREA)
        if source.std() > 0.5:
            assert np.corrcoef(source.ravel(), r.ravel())[0, 1] > 0.95, kind
            assert r.std() > 0.5, f"the {kind} preview is flat"
        else:
            assert np.abs(r - source).max() <= 1, kind

    # The albedo stays a picture of the file, and every preview links to its full map.
    assert page.locator('.map-preview[data-map="albedo"] img').count() == 1
    for kind in ("albedo", "normal", "height", "gloss"):
        href = page.locator(f'.map-preview[data-map="{kind}"] a').get_attribute("href")
        assert href == sample["files"][f"map/{kind}"]["url"], (kind, href)
