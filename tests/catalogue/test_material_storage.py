"""The fitted shading parameters: computed at ingest, kept in samples.material, shown by the API, carried in exports."""

from __future__ import annotations

import io
import json
import math
import zipfile

import pytest
from fastapi.testclient import TestClient

from selvedge.catalogue import samples as sample_access
from selvedge.catalogue.ingest import ingest_capture
from selvedge.interchange.catalogue_io import import_material, material_from_sample
from selvedge.interchange.exports import sample_export
from selvedge.server.app import create_app
from selvedge.server.settings import Settings
from selvedge.synth import synthesize

SIZE = (128, 128)
TWILL = dict(kind="twill", specular=0.25, shininess=50.0, anisotropy=0.7, anisotropy_angle=30.0)


def _glb_json(data: bytes) -> dict:
    length = int.from_bytes(data[12:16], "little")
    return json.loads(data[20:20 + length])


@pytest.fixture(scope="module")
def stored(backend, tmp_path_factory):
    base = tmp_path_factory.mktemp("material")
    catalogue = backend.open(base / "cat")
    twill = synthesize(base / "twill", size=SIZE, noise=0.002, seed=3, **TWILL)
    matte = synthesize(base / "matte", kind="jersey", size=SIZE, noise=0.002, seed=4)
    ids = {"twill": ingest_capture(catalogue, twill).sample_id, "matte": ingest_capture(catalogue, matte).sample_id}
    # An import: maps without photographs, so nothing to fit.
    ids["import"] = import_material(catalogue, material_from_sample(catalogue, ids["matte"]), digest="0" * 64,
                                    name="Imported").sample_id
    yield catalogue, ids, base
    catalogue.close()


def _material(catalogue, sample_id):
    with catalogue.session() as session:
        return sample_access.get_sample(session, sample_id=sample_id).material


def test_ingest_fits_and_stores_the_shading(stored):
    catalogue, ids, base = stored
    twill = _material(catalogue, ids["twill"])
    assert twill["model"] == "selvedge-shading-1"
    truth = json.loads((base / "twill" / "truth" / "truth.json").read_text())["material"]
    assert truth["anisotropy"] == 0.7 and truth["anisotropy_angle"] == 30.0
    # From the capture's own (photometric-stereo) normals and albedo: the highlight and its direction are found.
    assert twill["specular"] > 0.05 and twill["anisotropy"] > 0.15
    d = (twill["anisotropy_angle"] - 30.0) % 180.0
    assert min(d, 180.0 - d) < 10.0
    matte = _material(catalogue, ids["matte"])
    assert matte["specular"] == 0.0 and matte["sheen_colour"] == [0.0, 0.0, 0.0]
    assert _material(catalogue, ids["import"]) is None


def test_the_api_shows_the_material_and_documents_it(stored):
    catalogue, ids, _ = stored
    with TestClient(create_app(Settings(catalogue=catalogue.root, database_url=catalogue.url))) as client:
        body = client.get(f"/api/samples/{ids['twill']}").json()["data"]
        assert body["material"] == _material(catalogue, ids["twill"])
        assert client.get(f"/api/samples/{ids['import']}").json()["data"]["material"] is None
        schema = client.get("/openapi.json").json()["components"]["schemas"]["ShadingMaterial"]
    assert set(schema["properties"]) == {"model", "specular", "shininess", "roughness", "anisotropy",
                                         "anisotropy_angle", "sheen_colour", "sheen_roughness", "pixels",
                                         "observations", "rms_lambert", "rms"}
    assert all(prop.get("description") for prop in schema["properties"].values())


def test_glb_export_carries_the_fitted_lobes(stored):
    catalogue, ids, _ = stored
    fitted = _material(catalogue, ids["twill"])
    _, package = sample_export(catalogue, ids["twill"], fmt="glb", resolution="full")
    data = package.to_bytes()
    assert len(data) == package.size  # the listing's size is still the bytes sent
    document = _glb_json(data)
    material = document["materials"][0]
    extensions = material["extensions"]
    assert set(document["extensionsUsed"]) == {"KHR_materials_sheen", "KHR_materials_specular",
                                               "KHR_materials_anisotropy", "KHR_texture_transform"}
    assert extensions["KHR_materials_anisotropy"]["anisotropyStrength"] == pytest.approx(fitted["anisotropy"])
    assert extensions["KHR_materials_anisotropy"]["anisotropyRotation"] == \
        pytest.approx(math.radians(fitted["anisotropy_angle"]))
    alpha2 = 2.0 / (fitted["shininess"] + 2.0)
    assert extensions["KHR_materials_specular"]["specularFactor"] == \
        pytest.approx(min(1.0, 4 * alpha2 * fitted["specular"] / 0.04))
    assert material["extras"]["selvedge_shading"] == fitted
    # A sample without a fit exports as before: the viewer's sheen, nothing else.
    _, plain = sample_export(catalogue, ids["import"], fmt="glb", resolution="full")
    plain_doc = _glb_json(plain.to_bytes())
    assert plain_doc["extensionsUsed"] == ["KHR_materials_sheen", "KHR_texture_transform"]
    assert plain_doc["materials"][0]["extensions"] == {
        "KHR_materials_sheen": {"sheenColorFactor": [0.6, 0.6, 0.6], "sheenRoughnessFactor": 0.45}}
    assert "extras" not in plain_doc["materials"][0]


def test_u3m_export_carries_the_fitted_lobes(stored):
    catalogue, ids, _ = stored
    fitted = _material(catalogue, ids["twill"])
    _, package = sample_export(catalogue, ids["twill"], fmt="u3ma", resolution="full")
    data = package.to_bytes()
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        name = next(n for n in archive.namelist() if n.endswith(".u3m"))
        document = json.loads(archive.read(name))
    front = document["material"]["front"]
    assert front["anisotropy_value"]["constant"] == pytest.approx(fitted["anisotropy"], abs=1e-6)
    assert front["anisotropy_rotation"]["constant"] == pytest.approx(fitted["anisotropy_angle"] / 360.0, abs=1e-6)
    assert 0.0 <= front["specular_value"]["constant"] <= 1.0
    assert document["custom"]["Selvedge"]["shading"] == fitted
