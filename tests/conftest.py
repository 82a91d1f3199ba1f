"""Shared fixtures: the external data folder and small capture folders with known truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selvedge.capture.lights import direction_from_tilt_slant
from selvedge.maps.io import write_png

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"

#: The ``backend`` fixture (SQLite and a throw-away PostgreSQL server per worker) for catalogue tests, and
#: the S3 server fixtures (``s3_server``; ``blob_url``: each blob test over the folder and the S3 store).
pytest_plugins = ["tests.pgserver", "tests.s3server"]


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` beside the repository (external data with ground truth)."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"external test data not found at {SHARED_DATA}")
    return SHARED_DATA


def dome_normals(size: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """Normals of a shallow spherical cap filling the image, and its height (pixel units).

    The cap's slope stays below 45° so no normal turns away from a 45°-slant light.
    """
    y, x = np.mgrid[0:size, 0:size].astype(np.float64)
    cx = cy = (size - 1) / 2
    X = x - cx
    Y = cy - y  # y up
    radius = 1.6 * size
    z = np.sqrt(radius**2 - X**2 - Y**2)
    normals = np.dstack([X, Y, z]) / radius
    return normals.astype(np.float32), (z - np.median(z)).astype(np.float32)


def render_lambert(normals: np.ndarray, albedo: np.ndarray, lights: np.ndarray) -> np.ndarray:
    """(K, H, W, 3) linear images i = ρ max(0, l·n)."""
    shading = np.maximum(np.einsum("kc,hwc->khw", lights, normals), 0.0)
    return shading[..., None] * albedo[None]


def write_toml_capture(
    folder: Path,
    images: np.ndarray,
    tilts,
    slants,
    *,
    bit_depth: int = 16,
    extra: str = "",
    image_extra: list[str] | None = None,
) -> Path:
    """Write images (K, H, W[, 3]) in [0, 1] and a capture.toml listing them."""
    folder.mkdir(parents=True, exist_ok=True)
    dtype = np.uint16 if bit_depth == 16 else np.uint8
    top = np.iinfo(dtype).max
    lines = ["version = 1", "pixel_size_mm = 0.1", extra, "[metadata]", 'name = "test swatch"', ""]
    for k, image in enumerate(images):
        name = f"img_{k:02d}.png"
        write_png(folder / name, np.rint(np.clip(image, 0, 1) * top).astype(dtype))
        lines += ["[[image]]", f'file = "{name}"', f"tilt = {float(tilts[k])!r}", f"slant = {float(slants[k])!r}"]
        if image_extra:
            lines.append(image_extra[k])
        lines.append("")
    (folder / "capture.toml").write_text("\n".join(lines), encoding="utf-8")
    return folder


@pytest.fixture
def dome_capture(tmp_path: Path):
    """A 48² Lambertian dome under 6 lights, as a capture.toml folder; returns (folder, normals, albedo, lights)."""
    normals, _ = dome_normals(48)
    rng = np.random.default_rng(3)
    albedo = np.clip(0.55 + 0.2 * rng.standard_normal((48, 48, 3)) * 0.3, 0.1, 0.9).astype(np.float32)
    tilts = np.arange(6) * 60.0 + 10.0
    slants = np.full(6, 40.0)
    lights = direction_from_tilt_slant(tilts, slants)
    images = render_lambert(normals, albedo, lights)
    folder = write_toml_capture(tmp_path / "dome", images, tilts, slants)
    return folder, normals, albedo, lights
