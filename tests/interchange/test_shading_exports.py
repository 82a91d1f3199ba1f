"""A Material's fitted shading in the glTF and U3M exports: the KHR extensions, U3M's constants, and nothing for None."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from jsonschema import Draft7Validator

from selvedge.interchange import u3m
from selvedge.interchange.gltf import glb_bytes, shading_extensions, write_glb

from .test_gltf import make_material, read_glb, validate
from .test_u3m import schema  # noqa: F401 - the fixture

SHADING = {"model": "selvedge-shading-1", "specular": 0.25, "shininess": 50.0, "roughness": 0.44285,
           "anisotropy": 0.7, "anisotropy_angle": 30.0, "sheen_colour": [0.5, 0.45, 1.3], "sheen_roughness": 0.6,
           "pixels": 4000, "observations": 32000, "rms_lambert": 0.05, "rms": 0.002}


def test_extensions_follow_the_fit():
    ext = shading_extensions(SHADING)
    assert ext["KHR_materials_sheen"] == {"sheenColorFactor": [0.5, 0.45, 1.0], "sheenRoughnessFactor": 0.6}
    assert ext["KHR_materials_specular"]["specularFactor"] == pytest.approx(4 * (2 / 52) * 0.25 / 0.04)
    assert ext["KHR_materials_anisotropy"] == {"anisotropyStrength": 0.7, "anisotropyRotation": math.radians(30.0)}
    matte = {**SHADING, "specular": 0.0, "shininess": None, "anisotropy": 0.0, "anisotropy_angle": None,
             "sheen_colour": [0.0, 0.0, 0.0], "sheen_roughness": None}
    assert shading_extensions(matte) == {"KHR_materials_sheen": {"sheenColorFactor": [0.0, 0.0, 0.0],
                                                                 "sheenRoughnessFactor": 0.45}}


def test_glb_with_shading_is_validator_clean(tmp_path):
    path = write_glb(replace(make_material(), shading=SHADING), tmp_path / "shaded.glb")
    document, _ = read_glb(path.read_bytes())
    assert document["extensionsUsed"] == ["KHR_materials_anisotropy", "KHR_materials_sheen",
                                          "KHR_materials_specular", "KHR_texture_transform"]
    assert document["materials"][0]["extras"]["selvedge_shading"] == SHADING
    report = validate([path])
    result = report["files"][0]
    assert result["errors"] == 0 and result["warnings"] == 0, result["messages"]


def test_glb_without_shading_is_unchanged():
    material = make_material()
    assert glb_bytes(material) == glb_bytes(replace(material, shading=None))
    document, _ = read_glb(glb_bytes(material))
    assert document["extensionsUsed"] == ["KHR_materials_sheen", "KHR_texture_transform"]


def test_u3m_constants_follow_the_fit_and_stay_valid(schema):  # noqa: F811 - the fixture
    paths = {"normal": "textures/n.png"}
    shaded = u3m.u3m_document(replace(make_material(), shading=SHADING), texture_paths=paths)
    Draft7Validator(schema).validate(shaded)
    front = shaded["material"]["front"]
    assert front["anisotropy_value"]["constant"] == 0.7
    assert front["anisotropy_rotation"]["constant"] == pytest.approx(30.0 / 360.0, abs=1e-6)
    assert front["specular_value"]["constant"] == pytest.approx(min(1.0, 4 * (2 / 52) * 0.25 / 0.08), abs=1e-6)
    assert front["sheen_value"]["constant"] == 1.0 and front["sheen_tint"]["constant"] == 0
    assert shaded["custom"]["Selvedge"]["shading"] == SHADING
    plain = u3m.u3m_document(make_material(), texture_paths=paths)
    assert plain["material"]["front"]["specular_value"]["constant"] == u3m.SPECULAR_VALUE
    assert plain["material"]["front"]["sheen_value"]["constant"] == u3m.SHEEN_VALUE
    assert plain["custom"]["Selvedge"]["shading"] is None
