"""Each model as the viewer draws it: its outline on the canvas, and the pictures in web/docs/models/.

With ``SELVEDGE_WRITE_SCREENSHOTS=1`` each test also writes its picture (the rib knit on the model, the
default camera and light) to ``web/docs/models/{model}.png``, which web/README.md shows. Without it the
tests only check the drawing: the model covers a sensible part of the canvas and its silhouette has the
model's shape — the mannequin is wider at the shoulders than at the neck and has an arm either side
of its torso with a gap between, the sleeve bends and tapers, the drape hangs taller than wide with
folds across it.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from .conftest import STILL, bounding_box, luminance

DOCS = Path(__file__).resolve().parents[2] / "web" / "docs" / "models"
WRITE = os.environ.get("SELVEDGE_WRITE_SCREENSHOTS") == "1"


def _runs(row: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) of the runs of True in a mask row, end exclusive."""
    padded = np.concatenate([[False], row, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return list(zip(edges[::2], edges[1::2], strict=True))


#: Larger than the other browser tests' view, so the pictures show the fabric's relief on the model.
PICTURE = {"width": 640, "height": 480}


#: The flat swatch opens with its texels 1:1 on screen (closer than the whole swatch); its picture is
#: taken from where the whole 200 mm square fits, as the other models' default framing shows them whole.
WHOLE_SWATCH = {"cam": "0,0,520"}


def _picture(viewer, model: str) -> tuple[np.ndarray, np.ndarray]:
    """The model's mask and the canvas as drawn (the rib, classic shading, the default view)."""
    viewer.page.set_viewport_size(PICTURE)
    viewer.open("rib", model=model, shading="classic", **STILL, **(WHOLE_SWATCH if model == "swatch" else {}))
    image = viewer.screenshot()
    if WRITE:
        DOCS.mkdir(parents=True, exist_ok=True)
        assert cv2.imwrite(str(DOCS / f"{model}.png"), np.ascontiguousarray(image[..., ::-1]))
    mask = viewer.model_mask(erode_px=1)
    return mask, image


def _coverage(mask: np.ndarray, model: str, low: float, high: float) -> None:
    share = mask.mean()
    assert low < share < high, f"{model} covers {share:.1%} of the canvas, expected {low:.0%}–{high:.0%}"
    top, bottom, left, right = bounding_box(mask)
    height, width = mask.shape
    assert top > 0 and left > 0 and bottom < height - 1 and right < width - 1, f"{model} is cut off by the canvas"


def test_swatch_is_a_square_seen_head_on(viewer):
    mask, _ = _picture(viewer, "swatch")
    _coverage(mask, "swatch", 0.1, 0.8)
    top, bottom, left, right = bounding_box(mask)
    assert 0.85 < (right - left + 1) / (bottom - top + 1) < 1.18
    assert mask[top:bottom + 1, left:right + 1].mean() > 0.95  # a full square, no holes


def test_mannequin_has_shoulders_a_neck_and_arms(viewer):
    mask, _ = _picture(viewer, "mannequin")
    _coverage(mask, "mannequin", 0.08, 0.7)
    top, bottom, left, right = bounding_box(mask)
    height = bottom - top + 1

    def width(fraction: float) -> int:
        """Width of the silhouette's row at this fraction of its height from the top."""
        row = mask[top + int(fraction * height)]
        columns = np.flatnonzero(row)
        return int(columns.max() - columns.min() + 1) if columns.size else 0

    neck, shoulders = width(0.05), width(0.2)
    assert shoulders > 2.5 * neck, f"shoulders {shoulders} px vs neck {neck} px"
    # Halfway down the arms: three runs (left arm, torso, right arm) with gaps between them, the arms
    # narrower than the torso and symmetric about it.
    runs = _runs(mask[top + int(0.42 * height)])
    assert len(runs) == 3, f"expected arm, torso, arm at 42 % of the height, got runs {runs}"
    (a0, a1), (t0, t1), (b0, b1) = runs
    assert a1 - a0 < 0.6 * (t1 - t0) and b1 - b0 < 0.6 * (t1 - t0)
    assert abs((a1 - a0) - (b1 - b0)) <= 4
    # Below the arms' cut only the torso: one run.
    assert len(_runs(mask[top + int(0.8 * height)])) == 1


def test_sleeve_tapers_and_bends_at_the_elbow(viewer):
    mask, _ = _picture(viewer, "sleeve")
    _coverage(mask, "sleeve", 0.03, 0.5)
    top, bottom, _, _ = bounding_box(mask)
    rows = np.arange(top + 3, bottom - 2)
    centres, widths = [], []
    for r in rows:
        columns = np.flatnonzero(mask[r])
        centres.append(0.5 * (columns.min() + columns.max()))
        widths.append(columns.max() - columns.min() + 1)
    centres, widths = np.array(centres), np.array(widths)
    n = len(rows)
    # Upper arm and forearm each straight, at an angle to each other: the forearm's line leaves the
    # upper arm's by well over a width at the cuff.
    upper = np.polyfit(rows[: n // 3], centres[: n // 3], 1)
    lower = np.polyfit(rows[-n // 3:], centres[-n // 3:], 1)
    angle = np.degrees(abs(np.arctan(upper[0]) - np.arctan(lower[0])))
    assert 15 < angle < 45, f"bend {angle:.0f}°"
    # Wider under the head than at the cuff (the silhouette's width across the arm, roughly).
    assert widths[: n // 6].mean() > 1.2 * widths[-n // 6:].mean()


def test_drape_hangs_in_folds(viewer):
    mask, image = _picture(viewer, "drape")
    _coverage(mask, "drape", 0.1, 0.8)
    top, bottom, left, right = bounding_box(mask)
    assert 1.2 < (bottom - top + 1) / (right - left + 1) < 1.8  # taller than wide
    assert mask[top:bottom + 1, left:right + 1].mean() > 0.85  # one sheet
    # Folds: across the middle the brightness rises and falls several times.
    row = luminance(image)[(top + bottom) // 2, left + 3:right - 2]
    smooth = np.convolve(row, np.ones(5) / 5, mode="valid")
    turns = np.flatnonzero(np.diff(np.sign(np.diff(smooth[::3]))) != 0)
    assert len(turns) >= 4, f"only {len(turns)} light/dark turns across the drape"


@pytest.mark.skipif(not WRITE, reason="set SELVEDGE_WRITE_SCREENSHOTS=1 to rewrite web/docs/models/")
def test_screenshots_were_written():
    for model in ("swatch", "drape", "sleeve", "mannequin"):
        assert (DOCS / f"{model}.png").is_file()
