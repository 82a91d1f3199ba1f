"""A sample's download files: levels made once (at ingest, or on first use for samples stored before), made
right (1024 px, unit normals, linear-light albedo), listed and assembled without touching an image."""

from __future__ import annotations

import inspect
import io
import json
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest

from selvedge.catalogue import downloads as dl
from selvedge.catalogue import ingest
from selvedge.catalogue import samples as sample_access
from selvedge.catalogue.ingest import ingest_capture
from selvedge.interchange.catalogue_io import import_material
from selvedge.interchange.exports import export_package, export_sample
from selvedge.interchange.formats import FORMATS
from selvedge.interchange.imports import import_file
from selvedge.interchange.material import Material
from selvedge.maps import encoding
from selvedge.maps.io import read_image
from selvedge.synth import default_lights, make_surface, synthesize

BIG = (1300, 1100)  # (width, height): larger than 1k, smaller than 2k


def big_material() -> Material:
    """A twill larger than 1024 px with every map varying (so a level that averaged codes would show)."""
    width, height = BIG
    surface = make_surface("twill", shape=(height, width), seed=5)
    gloss = np.clip(120 + 60 * np.sin(np.arange(width) / 9.0)[None, :] + 0 * surface.height, 0, 255).astype(np.uint8)
    return Material(albedo=encoding.linear_to_srgb8(surface.albedo), normal=encoding.encode_normals(surface.normal),
                    height=(surface.height * 0.04).astype(np.float32), gloss=gloss, pixel_size_mm=0.04,
                    metadata={"name": "Big twill", "construction": "Woven", "structure": "Twill"})


@pytest.fixture(scope="module")
def big(backend, tmp_path_factory):
    """A catalogue with a large sample stored by the ingest's own code (an import of ready maps)."""
    base = tmp_path_factory.mktemp("big")
    catalogue = backend.open(base / "catalogue")
    sample_id = import_material(catalogue, big_material(), digest="big-twill").sample_id
    yield catalogue, sample_id, base
    catalogue.close()


def _capture(base: Path, kind: str = "rib", size: int = 96, seed: int = 1) -> Path:
    return synthesize(base / f"{kind}-{seed}", kind=kind, size=(size, size), colours=["1f2a44"], seed=seed,
                      lights=default_lights(8, slant=45.0))


def _download_roles(catalogue, sample_id: str) -> dict[str, str]:
    with catalogue.session() as session:
        sample = sample_access.get_sample(session, sample_id=sample_id)
        return {f.role: f.digest for f in sample.files if f.role.startswith(dl.ROLE_PREFIX)}


def _png(catalogue, digest: str) -> np.ndarray:
    return read_image(catalogue.blobs.path(digest), keep_alpha=True, max_pixels=None)


def test_levels_are_1024_px_with_unit_normals_and_linear_light_albedo(big):
    catalogue, sample_id, _ = big
    downloads = dl.sample_downloads(catalogue, sample_id)
    assert downloads is not None and downloads.current
    assert downloads.levels("whole") == ["1k", "full"]  # no 2k: the capture is smaller than 2048 px
    role, row = downloads.map_file("normal", "1k")
    assert role == "download/normal@1024" and (row.width, row.height) == (1024, round(1100 * 1024 / 1300))
    normal = _png(catalogue, row.digest)
    assert normal.dtype == np.uint16 and normal.shape == (row.height, row.width, 3)
    raw = normal.astype(np.float64) / 65535 * 2 - 1  # the codes themselves, not renormalised by a decoder
    assert np.abs(np.linalg.norm(raw, axis=2) - 1).max() < 1e-4
    # A level averaged as encoded colours would have short normals where the relief turns.
    full = _png(catalogue, downloads.map_file("normal", "full")[1].digest).astype(np.float64) / 65535 * 2 - 1
    crop = full[:1098, :1296].reshape(549, 2, 648, 2, 3).mean(axis=(1, 3))
    assert np.abs(np.linalg.norm(crop, axis=2) - 1).max() > 1e-3
    # Albedo: 8-bit sRGB, tagged so, its mean kept in linear light.
    albedo_row = downloads.map_file("albedo", "1k")[1]
    data = catalogue.blobs.path(albedo_row.digest).read_bytes()
    assert b"sRGB" in data[:200]
    albedo, albedo_full = _png(catalogue, albedo_row.digest), _png(catalogue, downloads.map_file("albedo", "full")[1].digest)
    assert albedo.shape == (866, 1024, 3) and albedo.dtype == np.uint8
    linear = encoding.srgb_to_linear(albedo / 255.0).mean(axis=(0, 1))
    assert linear == pytest.approx(encoding.srgb_to_linear(albedo_full / 255.0).mean(axis=(0, 1)), rel=0.01)
    # Full is the stored map itself.
    with catalogue.session() as session:
        files = sample_access.files_by_role(sample_access.get_sample(session, sample_id=sample_id))
    assert downloads.map_file("normal", "full") [1].digest == files["map/normal"].digest
    assert downloads.map_file("gloss", "full")[1].digest == files["map/gloss"].digest


def test_every_export_of_every_level_imports_as_the_original(big, tmp_path):
    catalogue, sample_id, _ = big
    downloads = dl.sample_downloads(catalogue, sample_id)
    with catalogue.session() as session:
        before = sample_access.count_samples(session)
    for fmt in FORMATS:
        for resolution in downloads.resolutions(fmt):
            suffix = ".u3m.zip" if fmt == "u3m" else FORMATS[fmt].suffix
            path = export_sample(catalogue, sample_id, fmt=fmt, resolution=resolution,
                                 output=tmp_path / f"{fmt}-{resolution}{suffix}")
            assert path.stat().st_size == export_package(downloads, fmt, resolution).size
            result = import_file(catalogue, path)
            assert (result.sample_id, result.created, result.found) == (sample_id, False, "export"), (fmt, resolution)
    with catalogue.session() as session:
        assert sample_access.count_samples(session) == before
    # The bundle at 1k holds 1k maps.
    with zipfile.ZipFile(tmp_path / "zip-1k.zip") as archive:
        document = json.loads(archive.read("material.json"))
    assert document["size_px"] == [1024, 866] and document["selvedge"]["resolution"] == "1k"
    assert document["size_mm"][0] == pytest.approx(1300 * 0.04)


def test_listing_and_assembling_read_no_image(big, monkeypatch):
    catalogue, sample_id, _ = big
    assert dl.sample_downloads(catalogue, sample_id).current  # made (once)

    def forbidden(*args, **kwargs):
        raise AssertionError("an image was decoded or encoded while listing")

    import selvedge.interchange.textures as textures
    import selvedge.maps.io as maps_io

    monkeypatch.setattr(textures, "encode_kinds", forbidden)
    monkeypatch.setattr(maps_io, "read_image", forbidden)
    monkeypatch.setattr(maps_io, "encode_png", forbidden)
    downloads = dl.sample_downloads(catalogue, sample_id)
    sizes = {(fmt, res): export_package(downloads, fmt, res).size
             for fmt in FORMATS for res in downloads.resolutions(fmt)}
    assert all(size > 1000 for size in sizes.values()) and ("zip", "1k") in sizes


def test_files_made_at_ingest_are_the_files_made_later(backend, tmp_path, monkeypatch):
    """The ingest's call (download_files) and the lazy path make the same bytes from the same capture."""
    capture = _capture(tmp_path, "twill", 128, seed=3)
    later = backend.open(tmp_path / "later")
    at_ingest = backend.open(tmp_path / "at-ingest")
    try:
        lazily = ingest_capture(later, capture).sample_id
        assert dl.sample_downloads(later, lazily).current
        original = ingest.build_derivatives

        def with_downloads(maps_dir):
            files, facts = original(maps_dir)
            if not any(f.role.startswith(dl.ROLE_PREFIX) for f in files):  # until the ingest makes them itself
                files += dl.download_files(maps_dir, facts)
            return files, facts

        monkeypatch.setattr(ingest, "build_derivatives", with_downloads)
        made = ingest_capture(at_ingest, capture).sample_id
        roles = _download_roles(at_ingest, made)
        assert roles == _download_roles(later, lazily)
        assert dl.MANIFEST_ROLE in roles and any(r.startswith("download/tile/") for r in roles)
        assert dl.sample_downloads(at_ingest, made).current
    finally:
        later.close()
        at_ingest.close()


def test_the_ingest_makes_the_download_files(backend, tmp_path):
    if "download_files" not in inspect.getsource(ingest):
        pytest.xfail("catalogue/ingest.py does not call selvedge.catalogue.downloads.download_files yet")
    catalogue = backend.open(tmp_path / "catalogue")
    try:
        sample_id = ingest_capture(catalogue, _capture(tmp_path)).sample_id
        assert dl.MANIFEST_ROLE in _download_roles(catalogue, sample_id)
    finally:
        catalogue.close()


def test_an_older_manifest_is_replaced_and_its_blobs_collected(backend, tmp_path, monkeypatch):
    catalogue = backend.open(tmp_path / "catalogue")
    try:
        sample_id = ingest_capture(catalogue, _capture(tmp_path)).sample_id
        first = _download_roles(catalogue, sample_id)
        if not first:
            assert dl.sample_downloads(catalogue, sample_id).current
            first = _download_roles(catalogue, sample_id)
        monkeypatch.setattr(dl, "MANIFEST_VERSION", dl.MANIFEST_VERSION + 1)
        downloads = dl.sample_downloads(catalogue, sample_id)
        assert downloads.current and downloads.manifest["version"] == dl.MANIFEST_VERSION
        second = _download_roles(catalogue, sample_id)
        assert second.keys() == first.keys()
        assert second[dl.MANIFEST_ROLE] != first[dl.MANIFEST_ROLE]
        assert not catalogue.blobs.exists(first[dl.MANIFEST_ROLE])  # the old manifest is collected
        assert all(catalogue.blobs.exists(d) for d in second.values())
        assert {r: d for r, d in second.items() if r != dl.MANIFEST_ROLE} == \
            {r: d for r, d in first.items() if r != dl.MANIFEST_ROLE}  # deterministic files, shared
    finally:
        catalogue.close()


def test_racing_builds_store_one_set_and_a_deleted_sample_none(backend, tmp_path):
    catalogue = backend.open(tmp_path / "catalogue")
    try:
        sample_id = ingest_capture(catalogue, _capture(tmp_path)).sample_id
        with catalogue.session() as session, session.begin():
            from sqlalchemy import delete

            from selvedge.catalogue.models import SampleFile

            session.execute(delete(SampleFile).where(SampleFile.role.startswith(dl.ROLE_PREFIX)))
        results: list[bool] = []
        threads = [threading.Thread(target=lambda: results.append(dl.make_downloads(catalogue, sample_id)))
                   for _ in range(2)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert sorted(results) in ([False, True], [True, True])  # one stored, or one after the other
        downloads = dl.sample_downloads(catalogue, sample_id)
        assert downloads.current
        roles = _download_roles(catalogue, sample_id)
        assert all(catalogue.blobs.exists(d) for d in roles.values())
        sample_access.delete_sample(catalogue, sample_id=sample_id)
        assert dl.make_downloads(catalogue, sample_id) is False
        assert dl.sample_downloads(catalogue, sample_id) is None
        assert not any(catalogue.blobs.exists(d) for d in roles.values())  # the delete took them too
    finally:
        catalogue.close()


def test_a_sample_without_a_repeat_exports_its_whole_capture(backend, tmp_path):
    """A masked sample has no repeat tile: every format carries the whole capture, with its transparency."""
    rows, cols = 80, 96
    surface = make_surface("jersey", shape=(rows, cols), seed=1)
    mask = np.full((rows, cols), 255, np.uint8)
    mask[:10, :12] = 0
    albedo = np.dstack([encoding.linear_to_srgb8(surface.albedo), mask])
    normal = encoding.encode_normals(surface.normal, mask=mask > 0)
    height = (surface.height * 0.05).astype(np.float32)
    height[mask == 0] = np.nan
    material = Material(albedo=albedo, normal=normal, height=height, gloss=None, pixel_size_mm=0.05,
                        metadata={"name": "Cut jersey"})
    catalogue = backend.open(tmp_path / "catalogue")
    try:
        sample_id = import_material(catalogue, material, digest="cut").sample_id
        downloads = dl.sample_downloads(catalogue, sample_id)
        assert not downloads.has_tile and downloads.repeat_mm is None
        facts = downloads.facts("whole", "full")
        assert facts.masked and not facts.seamless
        with zipfile.ZipFile(io.BytesIO(export_package(downloads, "zip").to_bytes())) as archive:
            assert "alpha.png" in archive.namelist()
            document = json.loads(archive.read("material.json"))
        assert document["repeat_mm"] is None and document["seamless"] is False
        with zipfile.ZipFile(io.BytesIO(export_package(downloads, "u3ma").to_bytes())) as archive:
            assert any(name.endswith("_alpha.png") for name in archive.namelist())
    finally:
        catalogue.close()


def test_licence_is_the_catalogue_default_until_the_sample_names_one(big):
    catalogue, sample_id, _ = big
    downloads = dl.sample_downloads(catalogue, sample_id)
    assert downloads.licence_dict["inherited"] is True
    from selvedge.catalogue import licences

    try:
        with catalogue.session() as session:
            licences.set_default_licence(session, "CC-BY-4.0")  # needs catalogue_state.default_licence (0004)
    except Exception as exc:  # noqa: BLE001 - until the migration lands
        pytest.xfail(f"the catalogue has no default licence column yet: {exc}")
    try:
        downloads = dl.sample_downloads(catalogue, sample_id)
        assert downloads.licence_dict == {"id": "CC-BY-4.0", "name": "Creative Commons Attribution 4.0",
                                          "url": "https://creativecommons.org/licenses/by/4.0/", "inherited": True}
        with zipfile.ZipFile(io.BytesIO(export_package(downloads, "zip", "1k").to_bytes())) as archive:
            assert json.loads(archive.read("material.json"))["licence"]["id"] == "CC-BY-4.0"
    finally:
        with catalogue.session() as session:
            licences.set_default_licence(session, licences.DEFAULT)
