"""glTF 2.0 binary export: Khronos-validator clean, a correct GLB container, physical scale, glTF's frame."""

from __future__ import annotations

import json
import shutil
import struct
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from selvedge.errors import InputError
from selvedge.interchange.gltf import SHEEN_COLOR, SHEEN_ROUGHNESS, glb_bytes, write_glb
from selvedge.interchange.material import Material, roughness_from_gloss

from ..conftest import REPO

WEB = REPO / "web"
VALIDATE = WEB / "tools" / "validate-gltf.mjs"

_COMPONENTS = {5126: np.float32, 5123: np.uint16, 5125: np.uint32}
_WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def make_material(*, alpha: bool = False, gloss: bool = True, repeat: tuple[float, float] | None = (12.5, 10.0),
                  size: tuple[int, int] = (64, 48), seed: int = 0) -> Material:
    """A small material with random maps (normals unit, +z), ``size`` = (width, height) px at 0.25 mm."""
    w, h = size
    rng = np.random.default_rng(seed)
    albedo = rng.integers(0, 256, (h, w, 4 if alpha else 3), dtype=np.uint8)
    if alpha:
        albedo[..., 3] = 255
        albedo[: h // 4, :, 3] = 0  # a cut-out band along the top
    n = rng.normal(0.0, 0.2, (h, w, 3))
    n[..., 2] = 1.0
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    normal = np.rint((n + 1.0) / 2.0 * 65535.0).astype(np.uint16)
    return Material(
        albedo=albedo, normal=normal, height=rng.normal(0, 0.1, (h, w)).astype(np.float32),
        gloss=rng.integers(0, 256, (h, w), dtype=np.uint8) if gloss else None,
        pixel_size_mm=0.25, repeat_mm=repeat,
        metadata={"name": "Oat rib", "construction": "Knit", "weight_gsm": np.float64(240.0), "tags": ("a", "b")},
        sample_id="0f8c2a52-4a0e-4c4e-9f7b-2d1e3c4b5a69")


def read_glb(data: bytes) -> tuple[dict, bytes]:
    """The JSON document and the BIN chunk, checking the container on the way (GLB 2, 4-byte chunks)."""
    magic, version, length = struct.unpack_from("<III", data, 0)
    assert (magic, version, length) == (0x46546C67, 2, len(data))
    json_length, json_type = struct.unpack_from("<II", data, 12)
    assert json_type == 0x4E4F534A and json_length % 4 == 0
    text = data[20:20 + json_length]
    document = json.loads(text.decode("utf-8"))
    assert len(text) - len(text.rstrip(b" ")) <= 3  # padded with (at most 3) spaces
    offset = 20 + json_length
    bin_length, bin_type = struct.unpack_from("<II", data, offset)
    assert bin_type == 0x004E4942 and bin_length % 4 == 0
    binary = data[offset + 8:offset + 8 + bin_length]
    assert offset + 8 + bin_length == len(data)
    used = document["buffers"][0]["byteLength"]
    assert 0 <= bin_length - used <= 3 and not binary[used:].strip(b"\0")  # padded with zeros
    return document, binary


def view_bytes(document: dict, binary: bytes, index: int) -> bytes:
    view = document["bufferViews"][index]
    assert view["byteOffset"] % 4 == 0
    assert view["byteOffset"] + view["byteLength"] <= len(binary)
    return binary[view["byteOffset"]:view["byteOffset"] + view["byteLength"]]


def accessor(document: dict, binary: bytes, index: int) -> np.ndarray:
    acc = document["accessors"][index]
    raw = view_bytes(document, binary, acc["bufferView"])
    dtype = np.dtype(_COMPONENTS[acc["componentType"]]).newbyteorder("<")
    width = _WIDTHS[acc["type"]]
    array = np.frombuffer(raw, dtype, count=acc["count"] * width, offset=acc.get("byteOffset", 0))
    return array.reshape(acc["count"], width) if width > 1 else array


def image(document: dict, binary: bytes, texture_index: int) -> np.ndarray:
    """The texture's PNG decoded, RGB(A) order, its bit depth kept."""
    source = document["images"][document["textures"][texture_index]["source"]]
    assert source["mimeType"] == "image/png"
    decoded = cv2.imdecode(np.frombuffer(view_bytes(document, binary, source["bufferView"]), np.uint8),
                           cv2.IMREAD_UNCHANGED)
    assert decoded is not None
    if decoded.ndim == 3:
        decoded = cv2.cvtColor(decoded, cv2.COLOR_BGR2RGB if decoded.shape[2] == 3 else cv2.COLOR_BGRA2RGBA)
    return decoded


def validate(paths: list[Path]) -> dict:
    """The Khronos validator's report (web/tools/validate-gltf.mjs) over ``paths``: fails, never skips,
    when Node.js or the pinned package is missing."""
    node = shutil.which("node")
    assert node, "node is not on PATH: the glTF validator needs Node.js >= 20.19 (run `make install`)"
    assert (WEB / "node_modules" / "gltf-validator").is_dir(), \
        "web/node_modules/gltf-validator is missing: run `make install` (npm ci in web/)"
    result = subprocess.run([node, str(VALIDATE), *map(str, paths)], capture_output=True, text=True, timeout=120)
    assert result.returncode in (0, 1), f"the validator could not run ({result.returncode}):\n{result.stderr}"
    return json.loads(result.stdout)


VARIANTS = {
    "alpha-gloss-repeat": dict(alpha=True, gloss=True, repeat=(12.5, 10.0)),
    "opaque-matte-whole": dict(alpha=False, gloss=False, repeat=None),
    "alpha-matte-whole": dict(alpha=True, gloss=False, repeat=None),
    "opaque-gloss-repeat-npot": dict(alpha=False, gloss=True, repeat=(7.0, 9.0), size=(100, 60)),
}


def test_every_export_is_validator_clean(tmp_path):
    paths = []
    for key, options in VARIANTS.items():
        material = make_material(**options)
        paths.append(write_glb(material, tmp_path / f"{key}.glb"))
    paths.append(write_glb(make_material(), tmp_path / "swatch-300x150.glb", size_mm=(300, 150), segments=3))
    paths.append(write_glb(make_material(), tmp_path / "one-cell.glb", segments=1))
    paths.append(write_glb(make_material(alpha=True), tmp_path / "normal16.glb", normal_bits=16))
    report = validate(paths)
    assert report["validator"] == "2.0.0-dev.3.10"
    for result in report["files"]:
        problems = [m for m in result["messages"] if m["severity"] in ("error", "warning")]
        assert result["errors"] == 0 and result["warnings"] == 0, (result["file"], problems)
        # The only remarks the validator makes: textures that are not a power of two in size (info).
        assert {m["code"] for m in result["messages"]} <= {"IMAGE_NPOT_DIMENSIONS"}, result["messages"]
        assert result["info"]["extensionsUsed"] == ["KHR_materials_sheen", "KHR_texture_transform"]
    assert report["ok"] is True


def test_validator_reports_errors(tmp_path):
    """The tool itself: an invalid file (an accessor past its buffer view) exits 1 with the error listed."""
    document, binary = read_glb(glb_bytes(make_material()))
    document["accessors"][0]["count"] *= 2
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    data = struct.pack("<III", 0x46546C67, 2, 28 + len(text) + len(binary)) + struct.pack("<II", len(text), 0x4E4F534A) \
        + text + struct.pack("<II", len(binary), 0x004E4942) + binary
    broken = tmp_path / "broken.glb"
    broken.write_bytes(data)
    report = validate([broken])
    assert report["ok"] is False and report["files"][0]["errors"] > 0
    node = shutil.which("node")
    assert subprocess.run([node, str(VALIDATE), str(broken)], capture_output=True).returncode == 1


@pytest.mark.parametrize("repeat", [(12.5, 10.0), None])
def test_physical_scale(repeat):
    material = make_material(repeat=repeat)
    document, _ = read_glb(glb_bytes(material))
    repeat_mm = repeat if repeat is not None else material.size_mm  # 16 × 12 mm when the maps are whole
    expected = [200.0 / repeat_mm[0], 200.0 / repeat_mm[1]]
    gltf_material = document["materials"][0]
    infos = [gltf_material["pbrMetallicRoughness"]["baseColorTexture"], gltf_material["normalTexture"],
             gltf_material["pbrMetallicRoughness"]["metallicRoughnessTexture"]]
    for info in infos:
        assert info["extensions"]["KHR_texture_transform"]["scale"] == pytest.approx(expected)
    assert len({info["index"] for info in infos}) == 3
    # One repeat on the swatch, in metres: the swatch's side (m) over the scale, = the repeat (mm) / 1000.
    extent = document["accessors"][document["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]
    side_m = np.subtract(extent["max"], extent["min"])[:2]
    assert side_m / np.array(expected) == pytest.approx(np.array(repeat_mm) / 1000.0)
    for sampler in document["samplers"]:
        assert sampler["wrapS"] == sampler["wrapT"] == 10497  # REPEAT


def test_swatch_size_option():
    document, _ = read_glb(glb_bytes(make_material(repeat=(10.0, 10.0)), size_mm=(300, 150)))
    scale = document["materials"][0]["normalTexture"]["extensions"]["KHR_texture_transform"]["scale"]
    assert scale == pytest.approx([30.0, 15.0])
    extent = document["accessors"][0]
    assert extent["min"] == pytest.approx([-0.15, -0.075, 0.0]) and extent["max"] == pytest.approx([0.15, 0.075, 0.0])
    document, _ = read_glb(glb_bytes(make_material(), size_mm=50))
    assert document["accessors"][0]["max"] == pytest.approx([0.025, 0.025, 0.0])


def test_geometry_in_metres_with_a_glTF_tangent_frame():
    segments = 4
    document, binary = read_glb(glb_bytes(make_material(), segments=segments))
    primitive = document["meshes"][0]["primitives"][0]
    attributes = {name: accessor(document, binary, index) for name, index in primitive["attributes"].items()}
    position, normal = attributes["POSITION"], attributes["NORMAL"]
    tangent, uv = attributes["TANGENT"], attributes["TEXCOORD_0"]
    assert position.shape == ((segments + 1) ** 2, 3)
    # 200 mm = 0.2 m square in the x–y plane (z = 0), centred: metres, not millimetres.
    assert position[:, :2].min(axis=0) == pytest.approx([-0.1, -0.1])
    assert position[:, :2].max(axis=0) == pytest.approx([0.1, 0.1])
    assert np.all(position[:, 2] == 0)
    assert document["accessors"][primitive["attributes"]["POSITION"]]["min"] == pytest.approx([-0.1, -0.1, 0])
    # Facing the default camera (+z); tangents unit, w = ±1, orthogonal to the normals.
    assert np.allclose(normal, [0, 0, 1])
    assert np.allclose(np.linalg.norm(tangent[:, :3], axis=1), 1.0)
    assert set(np.unique(tangent[:, 3])) <= {-1.0, 1.0}
    assert np.allclose(np.einsum("ij,ij->i", tangent[:, :3], normal), 0.0)
    # glTF texture coordinates: (0, 0) at the image's top-left = the swatch's top-left (−x, +y) corner.
    top_left = np.argmin(np.hypot(uv[:, 0], uv[:, 1]))
    assert position[top_left, :2] == pytest.approx([-0.1, 0.1])
    assert uv.min() == 0.0 and uv.max() == 1.0
    # The tangent runs along +u and the bitangent cross(N, T)·w along −v, the image's up (+y), which is
    # where the normal map's green points: T = dP/du, B = −dP/dv (MikkTSpace with glTF's sign).
    dp_du = np.linalg.lstsq(np.c_[uv, np.ones(len(uv))], position, rcond=None)[0]
    bitangent = np.cross(normal, tangent[:, :3]) * tangent[:, 3:]
    assert np.allclose(tangent[:, :3], dp_du[0] / np.linalg.norm(dp_du[0]))
    assert np.allclose(bitangent, -dp_du[1] / np.linalg.norm(dp_du[1]))
    assert np.allclose(bitangent, [0, 1, 0])
    # Triangles counter-clockwise seen from +z (glTF's front faces), and covering the square once.
    triangles = accessor(document, binary, primitive["indices"]).reshape(-1, 3)
    assert primitive.get("mode", 4) == 4 and len(triangles) == 2 * segments**2
    p = position[triangles]
    z = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2]
    assert np.all(z > 0) and z.sum() / 2 == pytest.approx(0.2 * 0.2)


def test_material_and_images():
    material = make_material(alpha=True, gloss=True)
    document, binary = read_glb(glb_bytes(material))
    gltf_material = document["materials"][0]
    pbr = gltf_material["pbrMetallicRoughness"]
    assert gltf_material["alphaMode"] == "MASK" and gltf_material["alphaCutoff"] == 0.5
    assert pbr["metallicFactor"] == 0.0 and pbr.get("roughnessFactor", 1.0) == 1.0
    assert np.array_equal(image(document, binary, pbr["baseColorTexture"]["index"]), material.albedo)
    roughness = image(document, binary, pbr["metallicRoughnessTexture"]["index"])
    assert np.array_equal(roughness[..., 1], roughness_from_gloss(material.gloss, material.gloss.shape))  # G
    assert not roughness[..., 2].any()  # B: metalness 0
    normal8 = image(document, binary, gltf_material["normalTexture"]["index"])
    assert normal8.dtype == np.uint8
    assert np.abs(normal8.astype(float) - material.normal / 257.0).max() <= 0.5 + 1e-9
    sheen = gltf_material["extensions"]["KHR_materials_sheen"]
    assert sheen == {"sheenColorFactor": list(SHEEN_COLOR), "sheenRoughnessFactor": SHEEN_ROUGHNESS}
    assert document["extensionsUsed"] == ["KHR_materials_sheen", "KHR_texture_transform"]
    assert "extensionsRequired" not in document  # without them the swatch still shows, at another scale
    for texture in document["textures"]:
        assert texture["sampler"] == 0
    # 16-bit normals on request, kept exactly.
    document, binary = read_glb(glb_bytes(material, normal_bits=16))
    assert np.array_equal(image(document, binary, document["materials"][0]["normalTexture"]["index"]),
                          material.normal)


def test_opaque_and_matte():
    material = make_material(alpha=False, gloss=False)
    document, binary = read_glb(glb_bytes(material))
    gltf_material = document["materials"][0]
    pbr = gltf_material["pbrMetallicRoughness"]
    assert "alphaMode" not in gltf_material and "alphaCutoff" not in gltf_material  # OPAQUE
    assert "metallicRoughnessTexture" not in pbr
    assert pbr["roughnessFactor"] == pytest.approx(roughness_from_gloss(None, (1, 1))[0, 0] / 255)
    assert len(document["images"]) == len(document["textures"]) == 2
    # An alpha channel that is opaque everywhere is dropped: the albedo is written as RGB, OPAQUE.
    opaque = make_material(alpha=True)
    opaque.albedo[..., 3] = 255
    document, binary = read_glb(glb_bytes(opaque))
    assert "alphaMode" not in document["materials"][0]
    assert image(document, binary, 0).shape[2] == 3


def test_asset_names_the_sample():
    material = make_material()
    document, _ = read_glb(glb_bytes(material))
    asset = document["asset"]
    assert asset["version"] == "2.0" and asset["generator"].startswith("Selvedge ")
    extras = asset["extras"]
    assert extras["name"] == "Oat rib" and extras["sample_id"] == material.sample_id
    assert extras["repeat_mm"] == [12.5, 10.0] and extras["swatch_mm"] == [200.0, 200.0]
    assert extras["metadata"]["weight_gsm"] == 240.0 and extras["metadata"]["tags"] == ["a", "b"]
    assert document["nodes"][0]["name"] == document["materials"][0]["name"] == "Oat rib"
    assert document["scene"] == 0 and document["scenes"][0]["nodes"] == [0]


def test_write_glb_is_atomic(tmp_path, monkeypatch):
    target = tmp_path / "out" / "swatch.glb"
    assert write_glb(make_material(), target) == target
    first = target.read_bytes()
    read_glb(first)
    write_glb(make_material(seed=1), target)  # replaces
    assert target.read_bytes() != first
    assert sorted(p.name for p in target.parent.iterdir()) == ["swatch.glb"]

    def broken(self, data):
        raise OSError("disk full")

    monkeypatch.setattr(Path, "write_bytes", broken)
    with pytest.raises(OSError, match="disk full"):
        write_glb(make_material(), tmp_path / "out" / "other.glb")
    monkeypatch.undo()
    assert sorted(p.name for p in target.parent.iterdir()) == ["swatch.glb"]  # nothing half-written left


@pytest.mark.parametrize("options, fragment", [
    ({"size_mm": 0}, "positive"), ({"size_mm": (100, float("nan"))}, "positive"), ({"size_mm": "big"}, "number"),
    ({"size_mm": (1, 2, 3)}, "number"), ({"segments": 0}, "segments"), ({"segments": 2.5}, "segments"),
    ({"segments": 5000}, "segments"), ({"normal_bits": 12}, "normal_bits"),
])
def test_bad_options(options, fragment):
    with pytest.raises(InputError, match=fragment):
        glb_bytes(make_material(), **options)


@pytest.mark.slow
def test_2048_export_holds_every_map():
    """A 2048² sample with alpha and gloss exports whole (its time is in bench/interchange/run.py)."""
    n = 2048
    rng = np.random.default_rng(3)
    y, x = np.mgrid[0:n, 0:n].astype(np.float32)
    relief = np.sin(x / 7.0) * np.cos(y / 5.0) + 0.1 * rng.standard_normal((n, n), dtype=np.float32)
    gy, gx = np.gradient(relief)
    normals = np.dstack([-gx, gy, np.ones_like(relief)])
    normals /= np.linalg.norm(normals, axis=2, keepdims=True)
    albedo = np.clip(128 + 40 * relief[..., None] + rng.normal(0, 8, (n, n, 3)), 0, 255).astype(np.uint8)
    albedo = np.dstack([albedo, np.full((n, n), 255, np.uint8)])
    albedo[:64, :64, 3] = 0
    material = Material(albedo=albedo, normal=np.rint((normals + 1) / 2 * 65535).astype(np.uint16), height=relief,
                        gloss=np.clip(100 + 50 * relief, 0, 255).astype(np.uint8), pixel_size_mm=0.05,
                        repeat_mm=(20.0, 20.0), metadata={"name": "Big"})
    data = glb_bytes(material)
    document, _ = read_glb(data)
    assert [img["name"] for img in document["images"]] == ["albedo", "metallicRoughness", "normal"]
