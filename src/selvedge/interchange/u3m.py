"""U3M 1.1 and U3MA: the Unified 3D Material of Vizoo and Browzwear, written from and read into a Material.

The format is defined by the public repository ``vizoogmbh/u3m``: the JSON schema
``u3m1.1/spec/u3m_schema.json``, the notes ``u3m1.1/spec/u3m_additional_spec.txt`` (all formats: paths,
colour spaces, custom sections) and ``u3m_additional_spec_u3m.txt`` (texture formats, factor and offset,
normal encoding, constants), and ``spec/u3m_additional_spec_u3ma.txt`` (the U3MA: a restricted zip).

What is written (a folder from :func:`write_u3m`, the same names inside a U3MA from :func:`write_u3ma`)::

    <stem>.u3m                         the U3M 1.1 JSON (the U3MA's first entry)
    <stem>_preview.png                 preview: the maps relit from the top left, at most 512 px
    textures/<stem>_basecolor.png      8-bit sRGB RGB base colour (the albedo)
    textures/<stem>_alpha.png          8-bit transparency, only when the albedo has an alpha channel
    textures/<stem>_normal.png         16-bit tangent-space normals, (n + 1) / 2, OpenGL convention (+Y up)
    textures/<stem>_displacement.png   16-bit height over the range given by the JSON's factor and offset
    textures/<stem>_roughness.png      8-bit roughness from the gloss, only when the sample has a gloss map

How U3M expresses each part:

* **Sizes and seamless flag**: every texture's ``width`` and ``height`` are its physical size in mm (the
  material's repeat when the maps are one seamless repeat tile, else the size of its maps) and ``dpi`` is the
  matching pixel density; the repeat mode is ``normal`` (wrap in x and y), the only tiling U3M 1.1's schema
  has for a whole material.  U3M has no field for "seamless" or for the fabric's repeat when the textures are
  the whole capture: the custom section says both (``maps.is_repeat``, ``repeat_mm``).
* **Colour**: the base colour is sRGB, U3M's standard colour space; the other maps are data (no colour
  space).  Every map is written as an RGB PNG, since the spec's baseline formats (which every U3M reader must
  support) are 8/16-bit RGB/RGBA PNG; the scalar maps hold the same value in all three channels, which is how
  U3M reads a multi-channel scalar map (the average of the channels).
* **Normals**: ``(n + 1) / 2`` per the spec's ``encodeNormal``, in the OpenGL convention (x right, y up, z out
  of the surface): the spec text itself is silent on the sign of y; Vizoo settled it as OpenGL (issue #32 of
  the repository, fixed by pull request #40), which is also Selvedge's own convention, so the map is written
  unchanged.
* **Displacement**: U3M applies ``offset + value · factor`` to a scalar map's normalised value; U3M states
  lengths in mm, so factor and offset are mm: the 16 bits span the height's range (``factor``) and ``offset``
  puts the mean height at 0, so the material's surface is its mean plane and larger values stand out toward
  the viewer (the convention of issue #32).  The constant is 0, the texture's mean, as the spec asks.
* **Roughness** from the gloss with :func:`~selvedge.interchange.material.roughness_from_gloss` (the mapping
  of the viewer's cloth shading); without a gloss map only its constant is written.
* **Sheen**: U3M 1.1 has ``sheen_value`` and ``sheen_tint`` (a principled shader's sheen weight and its tint
  toward the base colour).  Selvedge measures no sheen; it writes the viewer's cloth sheen as constants: weight
  0.6, untinted (the viewer's white × 0.6 sheen colour).  U3M has no sheen roughness; the viewer's (0.45) is
  noted in the custom section.
* **Metadata**: name, description, id, weight (g/m²), fibre composition (ratios), construction (U3M
  ``material_type``) and structure (U3M ``construction``) go to their schema fields; article number,
  supplier, width, colour names, tags and other fields, which U3M has no place for, go to the ``Selvedge``
  custom section, with the scale and the map encodings.  The custom section is plain JSON (the spec only
  recommends encrypting one's custom section).
* **Licence and provenance** (U3M 1.1 has no field for either): the custom section's ``licence`` (SPDX id,
  name, URL) and ``provenance`` (the catalogue's sample id and the SHA-256 of every texture file, by path),
  by which an import of the file finds the sample it came from.

The same files make a U3MA (:func:`u3ma_package`) and a zip of the U3M folder (:func:`u3m_zip_package`: one
folder named after the material holding the .u3m, preview and ``textures/``), both deterministic zips
(:class:`~selvedge.interchange.package.ZipPackage`) assembled from the textures as they are stored.

:func:`read_u3ma` reads a U3MA (or a U3M folder's zip) made by Selvedge or elsewhere, treating it as untrusted
input (the zip checks of :mod:`selvedge.catalogue.uploads`): it needs a normal map; the other maps fall back to
their constants.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import struct
import tempfile
import uuid
import zipfile
from collections.abc import Callable, Mapping
from datetime import datetime, timezone
from pathlib import Path, PurePosixPath
from typing import Any, BinaryIO

import numpy as np

from selvedge.catalogue import uploads
from selvedge.catalogue.metadata import finite_json, normalise_metadata, parse_json_text
from selvedge.catalogue.uploads import UploadLimits
from selvedge.catalogue.vocabulary import canonical, to_u3m
from selvedge.errors import InputError
from selvedge.files import atomic_directory, atomic_file
from selvedge.interchange.material import Material
from selvedge.interchange.package import (  # noqa: F401 - the path expressions are part of this module's API
    RELATIVE_DIRECTORY_PATH,
    RELATIVE_FILE_PATH,
    Part,
    ZipMember,
    ZipPackage,
    dos_time,
)
from selvedge.interchange.textures import (  # noqa: F401 - height_encoding is part of this module's API
    GENERATOR,
    GLOSS_EFFECT,
    MATTE_ROUGHNESS,
    PREVIEW_SIZE,
    ExportInfo,
    MapFacts,
    MapSet,
    height_encoding,
    mapset_from_material,
    material_facts,
    provenance,
)
from selvedge.maps import encoding
from selvedge.maps.io import read_image

#: The U3M version written.
SCHEMA_VERSION = "1.1"
#: Versions read (U3M asks readers to load everything from 1.0 on).
SCHEMA_VERSIONS_READ = ("1.0", "1.1")
#: Our key in the document's ``custom`` section, and what its content is.
CUSTOM_KEY = "Selvedge"
CUSTOM_FORMAT = "selvedge-u3m"
CUSTOM_VERSION = 1
#: Folder of the textures, as in the repository's example U3M.
TEXTURE_FOLDER = "textures"
#: Texture roles :func:`u3m_document` knows.
TEXTURE_ROLES = ("basecolor", "alpha", "normal", "displacement", "roughness", "preview")
#: The viewer's cloth sheen (three.js Charlie sheen: colour white × 0.6, roughness 0.45).
SHEEN_VALUE = 0.6
SHEEN_TINT = 0.0
SHEEN_ROUGHNESS = 0.45
#: A textile fibre's refractive index, and the matching U3M specular value (0.5 = 4 % reflectance).
IOR = 1.5
SPECULAR_VALUE = 0.5

#: Texture files read (the spec's baseline formats are JPEG, PNG and TIFF).
IMAGE_SUFFIXES = frozenset({".png", ".jpg", ".jpeg", ".tif", ".tiff"})

#: Texture role in the document → the kind of file it is (:data:`selvedge.interchange.textures.KINDS`).
ROLE_KINDS = {"basecolor": "albedo", "alpha": "alpha-rgb", "normal": "normal", "displacement": "displacement",
              "roughness": "roughness", "preview": "preview"}
#: versionMadeBy, versionNeededToExtract and the flags a U3MA's records carry (:mod:`selvedge.interchange.package`).
U3MA_VERSION_MADE_BY = 0x003F
U3MA_VERSION_NEEDED = 0x14
U3MA_FLAGS = 0x0800

_SMALLER = "import a smaller U3MA"
_REAL = "import a real U3MA"


# ---------------------------------------------------------------------------------------------- export


def _stem(name: str) -> str:
    """A portable file-name stem from the material's name ([0-9A-Za-z._-], as U3M's 'portable posix')."""
    stem = re.sub(r"[^0-9A-Za-z._-]+", "_", name).strip("._-")[:64].strip("._-")
    return stem or "material"


def _material_id(sample_id: Any) -> str:
    """The U3M id: a UUID4.  The catalogue's id when it is one; else derived from it (stable across
    exports of one sample); else a fresh random one."""
    if sample_id:
        try:
            parsed = uuid.UUID(str(sample_id))
            if parsed.version == 4 and parsed.variant == uuid.RFC_4122:
                return str(parsed)
        except ValueError:
            pass
        digest = uuid.uuid5(uuid.NAMESPACE_URL, f"selvedge:{sample_id}").bytes
        return str(uuid.UUID(bytes=digest, version=4))
    return str(uuid.uuid4())


def _utc(created: datetime | None) -> datetime:
    if created is None:
        return datetime.now(timezone.utc).replace(microsecond=0)
    if created.tzinfo is None:
        raise ValueError("created must be timezone-aware (e.g. datetime.now(timezone.utc))")
    return created.astimezone(timezone.utc)


def texture_size_mm(material: Material) -> tuple[float, float]:
    """The physical size (x, y) in mm that the textures cover: the repeat when set, else the maps' size."""
    return tuple(float(v) for v in (material.repeat_mm or material.size_mm))  # type: ignore[return-value]


def _image(path: str, size_mm: tuple[float, float], size_px: tuple[int, int], *, repeat: bool = True) -> dict:
    width_mm, height_mm = size_mm
    image: dict[str, Any] = {
        "path": path,
        "width": width_mm,
        "height": height_mm,
        "dpi": {"x": size_px[0] * 25.4 / width_mm, "y": size_px[1] * 25.4 / height_mm},
    }
    if repeat:
        image["repeat"] = {"mode": "normal", "rotation": 0}
    return image


def _number(constant: float, texture: dict | None = None) -> dict:
    return {"constant": constant, "texture": texture}


def _scalar(path: str | None, image: Callable[[str], dict], *, factor: float = 1.0, offset: float = 0.0):
    return None if path is None else {"factor": factor, "offset": offset, "image": image(path)}


def _check_texture_paths(texture_paths: Mapping[str, str]) -> dict[str, str]:
    paths = dict(texture_paths)
    unknown = sorted(set(paths) - set(TEXTURE_ROLES))
    if unknown:
        raise ValueError(f"unknown texture role(s) {', '.join(unknown)}; use {', '.join(TEXTURE_ROLES)}")
    for role, path in paths.items():
        if not isinstance(path, str) or not RELATIVE_FILE_PATH.match(path):
            raise ValueError(f"the {role} texture path {path!r} is not a U3M relative path (POSIX '/', no '.', "
                             "'..' or '~' parts, no reserved names like CON); give one such as 'textures/x.png'")
    if "normal" not in paths:
        raise ValueError("texture_paths needs a 'normal' path: a U3M written by Selvedge always has its normal map")
    return paths


def _enum_entry(field: str, value: Any) -> dict | None:
    """A U3M extensible enum (type, name): the vocabulary's value with name null; a value outside the
    vocabulary is 'other' with the value as its name (U3M: 'other' must have a name, the others none)."""
    if value is None or value == "":
        return None
    try:
        known = to_u3m(field, canonical(field, str(value)))  # U3M's own spelling (Polyamid, TafFeta)
    except InputError:
        return {"type": "other", "name": str(value)}
    return {"type": known, "name": str(value) if known == "other" else None}


def _composition(fibres: Any) -> dict | None:
    if not isinstance(fibres, list) or not fibres:
        return None
    parts = []
    for item in fibres:
        if not isinstance(item, Mapping) or "fibre" not in item:
            raise InputError(f"metadata fibres entries must be {{'fibre', 'percent'}} mappings, got {item!r}; fix "
                             "the sample's fibres")
        percent = item.get("percent")
        if isinstance(percent, bool) or not isinstance(percent, (int, float)) or not 0 < percent < math.inf:
            raise InputError(f"fibre {item['fibre']!r} needs a positive percent, got {percent!r}; fix the "
                             "sample's fibres")
        entry = _enum_entry("fibre", item["fibre"])
        assert entry is not None, f"fibre {item['fibre']!r} is blank; normalised metadata has named fibres"
        parts.append((entry, float(percent)))
    total = sum(percent for _, percent in parts)
    return {"parts": [{"ratio": percent / total, **entry} for entry, percent in parts]}


def _physics(metadata: Mapping[str, Any]) -> dict:
    weight = metadata.get("weight_gsm")
    return {
        "thickness": None,
        "weight": float(weight) if isinstance(weight, (int, float)) and not isinstance(weight, bool)
        and 0 < weight < math.inf else None,
        "composition": _composition(metadata.get("fibres")),
        "devices": {"fab": "null"},
        "material_type": _enum_entry("construction", metadata.get("construction")),
        "construction": _enum_entry("structure", metadata.get("structure")),
    }


#: Metadata fields that have a place in U3M's common section (the rest go to the custom section).
_COMMON_FIELDS = frozenset({"name", "description", "id", "weight_gsm", "fibres", "construction", "structure"})


def _custom(info: ExportInfo, facts: MapFacts, metadata: Mapping[str, Any], digests: Mapping[str, str]) -> dict:
    rest = {key: value for key, value in metadata.items()
            if key not in _COMMON_FIELDS and value not in (None, "", [], {})}
    return {
        "format": CUSTOM_FORMAT,
        "version": CUSTOM_VERSION,
        "generator": GENERATOR,
        "sample_id": info.sample_id,
        "metadata": rest,
        "licence": dict(info.licence) if info.licence is not None else None,
        # The fabric's repeat (the catalogue's); maps.is_repeat: the textures are one seamless repeat tile.
        "repeat_mm": list(info.repeat_mm) if info.repeat_mm is not None else None,
        "maps": {
            "size_px": list(facts.size_px),
            "pixel_size_mm": facts.pixel_size_mm,
            "is_repeat": facts.seamless,
            "normal": "tangent space, (n + 1) / 2, OpenGL convention (x right, y up, z out)",
            "displacement": "mm, relative to the mean height; larger is nearer the viewer",
            "roughness_from_gloss": {"matte": MATTE_ROUGHNESS, "gloss_effect": GLOSS_EFFECT},
            "sheen_roughness": SHEEN_ROUGHNESS if info.shading is None or info.shading.get("sheen_roughness") is None
            else info.shading["sheen_roughness"],
        },
        # The sample's fitted specular, anisotropy and sheen (selvedge.capture.material), None when not fitted.
        "shading": dict(info.shading) if info.shading is not None else None,
        "provenance": provenance(info, facts, digests),
    }


def _shading_fields(shading: Mapping[str, Any] | None) -> dict[str, Any]:
    """U3M's specular, sheen and anisotropy constants: the viewer's defaults, or the sample's fitted shading.

    From a fit (:mod:`selvedge.capture.material`): ``specular_value`` is the reflectance F0 = 4 α² s of the
    GGX highlight that peaks like the fitted one (as the glTF export's ``KHR_materials_specular``) on U3M's
    0–8 % scale, clamped to [0, 1] (the default 0.5, 4 %, without a highlight); ``sheen_value`` the
    brightest channel of the fitted sheen colour, ``sheen_tint`` 0 (U3M tints toward the base colour, not
    toward a colour of its own: the colour itself is in the custom section); ``anisotropy_value`` the
    strength and ``anisotropy_rotation`` its angle as U3M's fraction of a turn (degrees / 360).
    """
    if shading is None:
        return {"specular_value": _number(SPECULAR_VALUE), "specular_tint": _number(0),
                "sheen_value": _number(SHEEN_VALUE), "sheen_tint": _number(SHEEN_TINT),
                "anisotropy_value": _number(0), "anisotropy_rotation": _number(0)}
    specular = float(shading.get("specular") or 0.0)
    shininess = shading.get("shininess")
    value = SPECULAR_VALUE
    if specular > 0 and shininess:
        value = min(1.0, 4.0 * (2.0 / (float(shininess) + 2.0)) * specular / 0.08)
    sheen = max(0.0, min(1.0, max(float(v) for v in shading.get("sheen_colour") or (0.0,))))
    strength = float(shading.get("anisotropy") or 0.0) if specular > 0 else 0.0
    angle = shading.get("anisotropy_angle")
    rotation = (float(angle) % 360.0) / 360.0 if strength > 0 and angle is not None else 0.0
    return {"specular_value": _number(round(value, 6)), "specular_tint": _number(0),
            "sheen_value": _number(round(sheen, 6)), "sheen_tint": _number(0),
            "anisotropy_value": _number(round(min(1.0, strength), 6)), "anisotropy_rotation": _number(round(rotation, 6))}


def u3m_document(
    material: Material, *, texture_paths: Mapping[str, str], created: datetime | None = None
) -> dict[str, Any]:
    """The U3M 1.1 JSON document of ``material`` (valid against the U3M 1.1 schema).

    Parameters
    ----------
    material : Material
    texture_paths : mapping
        Role → path of the texture file relative to the .u3m file, for the roles written: ``normal``
        (required), ``basecolor``, ``alpha``, ``displacement``, ``roughness``, ``preview``.  A role
        left out has its constant only.  Paths must be U3M relative paths (:data:`RELATIVE_FILE_PATH`).
    created : datetime, optional
        Creation and modification time (timezone-aware); default now.

    Returns
    -------
    dict
        ``{"schema": "1.1", "material": {...}, "custom": {"Selvedge": {...}}}``: the front side's
        visualisation (back and side null: they take the front's), physics with the metadata that
        U3M's schema has fields for, and the rest in the custom section.

    Raises
    ------
    ValueError
        A texture path is not a U3M relative path, an unknown role, no normal path, or fibres
        without percentages.
    """
    when = _utc(created)
    return document_of(material_facts(material), ExportInfo.of(material, created=when),
                       texture_paths=texture_paths)


def document_of(facts: MapFacts, info: ExportInfo, *, texture_paths: Mapping[str, str],
                digests: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The U3M 1.1 document of maps with these facts (see :func:`u3m_document`); ``digests``: the SHA-256
    of each texture file by its path, for the custom section's provenance."""
    paths = _check_texture_paths(texture_paths)
    size_mm = facts.size_mm
    size_px = facts.size_px

    def image(path: str) -> dict:
        return _image(path, size_mm, size_px)

    colour = dict(zip("rgb", facts.mean_colour, strict=True))
    flat = {"x": 0, "y": 0, "z": 1}
    preview = None
    if "preview" in paths:
        preview = _image(paths["preview"], size_mm, facts.preview_px, repeat=False)
    displacement = facts.displacement
    front = {
        "shader": "principled",
        "basecolor": {
            "constant": colour,
            "texture": None if "basecolor" not in paths else
            {"mode": "multiply", "factor": {"r": 1, "g": 1, "b": 1}, "image": image(paths["basecolor"])},
        },
        "alpha": _number(facts.alpha_mean, _scalar(paths.get("alpha") if facts.masked else None, image)),
        "normal": {"constant": flat, "texture": {"scale": 1.0, "image": image(paths["normal"])}},
        "displacement": _number(0.0, None if displacement is None else
                                _scalar(paths.get("displacement"), image, offset=displacement[0],
                                        factor=displacement[1])),
        "roughness": _number(facts.roughness_mean,
                             _scalar(paths.get("roughness") if facts.has_gloss else None, image)),
        "metalness": _number(0),
        **_shading_fields(info.shading),
        "ior": _number(IOR),
        "clearcoat_value": _number(0),
        "clearcoat_roughness": _number(0),
        "clearcoat_normal": {"constant": flat, "texture": None},
        "subsurface_value": _number(0),
        "subsurface_radius": _number(0),
        "subsurface_color": {"constant": colour, "texture": None},
        "transmission": _number(0),
        "preview": preview,
    }
    created = _utc(info.created)
    modified = _utc(info.modified) if info.modified is not None else created
    metadata = finite_json(dict(info.metadata))  # strict JSON even for data stored before NaN was refused
    description = metadata.get("description")
    return {
        "schema": SCHEMA_VERSION,
        "material": {
            "id": _material_id(info.sample_id or metadata.get("id")),
            "name": " ".join(str(metadata.get("name") or info.name).split()) or "Selvedge sample",
            "description": str(description) if description else "",
            "created": created.isoformat(),
            "modified": modified.isoformat(),
            "front": front,
            "back": None,
            "side": None,
            "physics": _physics(metadata),
            "metadata": None,
        },
        "custom": {CUSTOM_KEY: _custom(info, facts, metadata, digests or {})},
    }


def kinds(facts: MapFacts) -> tuple[str, ...]:
    """The kinds of file a U3M of maps with these facts holds."""
    return tuple(ROLE_KINDS[role] for role in _roles(facts))


def _roles(facts: MapFacts) -> list[str]:
    roles = ["basecolor"]
    if facts.masked:
        roles.append("alpha")
    roles.append("normal")
    if facts.displacement is not None:
        roles.append("displacement")
    if facts.has_gloss:
        roles.append("roughness")
    roles.append("preview")
    return roles


def _json_bytes(document: dict) -> bytes:
    try:
        text = json.dumps(document, indent=2, ensure_ascii=False, allow_nan=False)
    except ValueError:
        raise InputError("the material has a NaN or infinite value where U3M needs a number; check its maps "
                         "and pixel size") from None
    return (text + "\n").encode("utf-8")


def _contents(maps: MapSet, info: ExportInfo) -> tuple[str, Part, dict[str, Part]]:
    """(the .u3m file's name, its JSON, texture path → file): the U3M folder's files."""
    stem = _stem(info.name)
    paths = {role: (f"{stem}_preview.png" if role == "preview" else f"{TEXTURE_FOLDER}/{stem}_{role}.png")
             for role in _roles(maps.facts)}
    files = {path: maps.part(ROLE_KINDS[role]) for role, path in paths.items()}
    body = document_of(maps.facts, info, texture_paths=paths,
                       digests={path: part.sha256 for path, part in files.items()})
    return f"{stem}.u3m", Part.of(_json_bytes(body)), files


def _members(name: str, document: Part, files: Mapping[str, Part], *, folder: str = "") -> list[ZipMember]:
    """The .u3m first (deflated), then the preview, the ``textures/`` folder entry and the textures."""
    members = [ZipMember(folder + name, document, compress=True)]
    members += [ZipMember(folder + path, part) for path, part in files.items() if "/" not in path]
    members.append(ZipMember(f"{folder}{TEXTURE_FOLDER}/", None))
    members += [ZipMember(folder + path, part) for path, part in files.items() if "/" in path]
    return members


def _when(info: ExportInfo) -> datetime:
    return _utc(info.modified or info.created)


def u3ma_package(maps: MapSet, info: ExportInfo) -> ZipPackage:
    """The U3MA of ``maps`` (files of :func:`kinds`) as a deterministic zip (see :func:`write_u3ma`), every
    entry dated ``info.modified``."""
    name, document, files = _contents(maps, info)
    return ZipPackage(_members(name, document, files), when=_when(info))


def u3m_zip_package(maps: MapSet, info: ExportInfo) -> ZipPackage:
    """The U3M folder of ``maps`` as a zip: one folder named after the material holding the .u3m, its preview
    and ``textures/`` (the same files as the U3MA, for tools that open a folder rather than a U3MA)."""
    name, document, files = _contents(maps, info)
    folder = PurePosixPath(name).stem + "/"
    return ZipPackage([ZipMember(folder, None), *_members(name, document, files, folder=folder)], when=_when(info))


def write_u3m(material: Material, folder: Path, *, overwrite: bool = False, created: datetime | None = None) -> Path:
    """Write ``material`` as a U3M folder: the .u3m JSON, its textures and preview (see the module docstring).

    Parameters
    ----------
    material : Material
    folder : Path
        The folder to create; written atomically (nothing appears there on failure).
    overwrite : bool
        Replace an existing non-empty folder.
    created : datetime, optional
        Creation time recorded in the JSON (timezone-aware); default now.

    Returns
    -------
    Path
        The .u3m file inside ``folder``.
    """
    maps = mapset_from_material(material, kinds)
    name, document, files = _contents(maps, ExportInfo.of(material, created=_utc(created)))
    folder = Path(folder)
    with atomic_directory(folder, overwrite=overwrite) as staging:
        (staging / TEXTURE_FOLDER).mkdir()
        for path, part in files.items():
            (staging / path).write_bytes(part.read())
        (staging / name).write_bytes(document.read())
    return folder / name


def write_u3ma(material: Material, path: Path, *, created: datetime | None = None) -> Path:
    """Write ``material`` as a U3MA archive: the U3M folder's files in the zip subset the U3MA spec defines.

    The .u3m JSON is the first entry (deflated), then the preview, the ``textures/`` folder entry and the
    textures (PNG data stored: it is compressed already).  Every record follows
    ``spec/u3m_additional_spec_u3ma.txt``: version needed 0x14, version made by 0x003F, flags with only
    bit 11 (UTF-8 names) set, method 0 or 8, times in UTC, no extra fields, comments, attributes, data
    descriptors, encryption or zip64, nothing before the first entry or after the end record.

    Parameters
    ----------
    material : Material
    path : Path
        The .u3ma file; written atomically (replaced only when complete).
    created : datetime, optional
        Creation time in the JSON and the entries' times (timezone-aware); default now.

    Returns
    -------
    Path
        ``path``.
    """
    when = _utc(created)
    maps = mapset_from_material(material, kinds)
    name, document, files = _contents(maps, ExportInfo.of(material, created=when))
    members = [(member.name, member.part.read() if member.part is not None else None, member.compress)
               for member in _members(name, document, files)]
    path = Path(path)
    with atomic_file(path) as staging, open(staging, "wb") as out:
        write_u3ma_archive(out, members, when=when)
    return path


def _dos_time(when: datetime) -> tuple[int, int]:
    """(time, date) of an MS-DOS timestamp, in UTC, clamped to its 1980-2107 range."""
    return dos_time(when)


def write_u3ma_archive(out: BinaryIO, members: list[tuple[str, bytes | None, bool]], *, when: datetime) -> None:
    """Write a zip that obeys the U3MA restrictions to the binary file ``out`` (from its start).

    Parameters
    ----------
    out : binary file
        Written sequentially; nothing else may be in it.
    members : list of (name, data, compress)
        In archive order.  ``data`` None is a directory (``name`` ends with '/'); ``compress`` deflates
        the data (stored instead when deflate does not make it smaller).  Names must be U3M relative paths
        and unique.
    when : datetime
        Every entry's modification time (written in UTC).

    Raises
    ------
    ValueError
        A name that is not a U3M relative path or repeats, or sizes that need zip64 (which U3MA forbids).
    """
    package = ZipPackage([ZipMember(name, None if data is None else Part.of(data), compress)
                          for name, data, compress in members], when=when)
    for chunk in package.chunks():
        out.write(chunk)


# ---------------------------------------------------------------------------------------------- import


class _Archive:
    """An opened U3MA whose entries passed the upload checks; extracts and decodes textures on demand."""

    def __init__(self, archive: zipfile.ZipFile, limits: UploadLimits, scratch: Path) -> None:
        self.zip = archive
        self.limits = limits
        self.scratch = scratch
        self.written = 0
        self.decoded: dict[str, np.ndarray] = {}
        self.digests: dict[str, str] = {}  # SHA-256 of each texture file read, by its name in the archive
        self.entries = self._plan()

    def _plan(self) -> dict[str, uploads._Entry]:
        entries = uploads.check_entries(
            self.zip, self.limits, what="U3MA", empty="export the material again", smaller=_SMALLER, real=_REAL,
            classify=lambda parts, _: "image" if PurePosixPath(parts[-1].lower()).suffix in IMAGE_SUFFIXES else "text",
        )
        return {"/".join(entry.parts).casefold(): entry for entry in entries}

    def _extract(self, entry: uploads._Entry, target: Path) -> None:
        self.written += uploads._extract_entry(self.zip, entry, target, self.limits, self.written,
                                               smaller=_SMALLER, real=_REAL)

    def u3m(self) -> tuple[str, dict]:
        """The one .u3m entry's name and its JSON."""
        found = [key for key in self.entries if key.endswith(".u3m")]
        if not found:
            raise InputError("the U3MA holds no .u3m file; a U3MA is a zip of one .u3m file and its textures")
        if len(found) > 1:
            names = ", ".join(repr(self.entries[k].info.filename) for k in sorted(found)[:5])
            raise InputError(f"the U3MA holds {len(found)} .u3m files ({names}); a U3MA packs exactly one material")
        entry = self.entries[found[0]]
        name = "/".join(entry.parts)
        target = self.scratch / "material.u3m"
        self._extract(entry, target)
        try:
            text = target.read_bytes().decode("utf-8-sig")
        except UnicodeDecodeError:
            raise InputError(f"{name} is not UTF-8 text; a .u3m file is JSON in UTF-8") from None
        # Depth, number sizes, NaN and Infinity are refused before and while parsing: every number is finite.
        document = parse_json_text(text, what=name, fix="export the material again")
        return name, document

    def image(self, base: PurePosixPath, reference: Any, where: str) -> tuple[np.ndarray, str]:
        """Decode the texture that ``reference`` (the path at ``where`` in the JSON) names."""
        if not isinstance(reference, str) or not reference:
            raise InputError(f"{where} must be the path of a texture file relative to the .u3m file")
        if not RELATIVE_FILE_PATH.match(reference):
            raise InputError(f"{where} {reference!r} is not a U3M relative path (POSIX '/' separators, no '.', '..' "
                             "or '~' parts, no reserved names); fix the path in the .u3m file")
        name = "/".join((base / reference).parts)
        key = name.casefold()
        if key in self.decoded:
            return self.decoded[key], name
        entry = self.entries.get(key)
        if entry is None:
            raise InputError(f"{where} names {reference!r}, which is not in the U3MA; the archive must hold every "
                             "texture its .u3m file references")
        suffix = PurePosixPath(key).suffix
        if suffix not in IMAGE_SUFFIXES:
            raise InputError(f"{where} names {reference!r}, which is not a PNG, JPEG or TIFF image; U3M textures "
                             "must be one of those")
        if len(self.decoded) >= self.limits.max_images:
            raise InputError(f"the U3MA references more than {self.limits.max_images} textures; the limit is "
                             f"{self.limits.max_images}")
        target = self.scratch / f"texture-{len(self.decoded)}{suffix}"
        self._extract(entry, target)
        uploads._check_image(target, entry, self.limits)
        try:
            array = read_image(target, keep_alpha=True, max_pixels=self.limits.max_pixels)
        except InputError as exc:
            raise InputError(str(exc).replace(str(target), f"zip entry {name!r}")) from None
        self.digests[name] = hashlib.sha256(target.read_bytes()).hexdigest()
        target.unlink()
        self.decoded[key] = array
        return array, name


def _mapping(value: Any, where: str) -> dict:
    if not isinstance(value, dict):
        raise InputError(f"{where} must be a JSON object; the .u3m file is not a valid U3M")
    return value


def _finite(value: Any, where: str, *, default: float | None = None) -> float:
    if value is None and default is not None:
        return default
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{where} must be a number, got {value!r}; the .u3m file is not a valid U3M")
    return float(value)


def _normalised(array: np.ndarray) -> np.ndarray:
    """A texture's values in [0, 1] (float32), per channel."""
    if array.dtype == np.uint8:
        return array.astype(np.float32) / np.float32(255.0)
    if array.dtype == np.uint16:
        return array.astype(np.float32) / np.float32(65535.0)
    return array.astype(np.float32)


def _scalar_values(array: np.ndarray) -> np.ndarray:
    """U3M's grey value of a scalar map: the average of its three colour channels (the first of grey + alpha)."""
    values = _normalised(array)
    if values.ndim == 3:
        values = values[..., 0] if values.shape[2] < 3 else values[..., :3].mean(axis=2)
    return values


def _texture(visual: dict, key: str, where: str) -> tuple[dict | None, dict, str]:
    """(texture or None, the parameter, its JSON path) of a texture_and_* parameter."""
    parameter = visual.get(key)
    if parameter is None:
        return None, {}, f"{where}.{key}"
    parameter = _mapping(parameter, f"{where}.{key}")
    texture = parameter.get("texture")
    return (None if texture is None else _mapping(texture, f"{where}.{key}.texture")), parameter, f"{where}.{key}"


def _image_size_mm(texture: dict, where: str) -> tuple[float, float]:
    image = _mapping(texture.get("image"), f"{where}.texture.image")
    size = []
    for axis in ("width", "height"):
        value = image.get(axis)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
            raise InputError(f"{where}.texture.image.{axis} must be the texture's {axis} in mm (a positive number), "
                             f"got {value!r}")
        size.append(float(value))
    return size[0], size[1]


class _Maps:
    """The textures of one visualisation, checked for one pixel size and one physical size."""

    def __init__(self, archive: _Archive, base: PurePosixPath, visual: dict, where: str) -> None:
        self.archive, self.base, self.visual, self.where = archive, base, visual, where
        texture, parameter, self.normal_where = _texture(visual, "normal", where)
        if texture is None:
            raise InputError(f"the U3M has no normal map ({self.normal_where}.texture is missing or null); a sample "
                             "needs one, export the material with its normal map")
        self.size_mm = _image_size_mm(texture, self.normal_where)
        normal, self.normal_name = archive.image(base, texture["image"].get("path"),
                                                 f"{self.normal_where}.texture.image.path")
        self.shape = normal.shape[:2]
        self.normal = self._normal(normal, _finite(texture.get("scale"), f"{self.normal_where}.texture.scale",
                                                   default=1.0))
        image = texture["image"]
        repeat = image.get("repeat") if isinstance(image.get("repeat"), dict) else {}
        self.repeat_mode = repeat.get("mode", "normal")

    def _normal(self, image: np.ndarray, scale: float) -> np.ndarray:
        if image.ndim != 3 or image.shape[2] < 3:
            channels = 1 if image.ndim == 2 else image.shape[2]
            raise InputError(f"the normal map {self.normal_name!r} has {channels} channel(s); a normal map is an RGB "
                             "image (x, y, z as (n + 1) / 2)")
        rgb = image[..., :3]
        if rgb.dtype == np.uint8:
            normal = rgb.astype(np.uint16) * np.uint16(257)
        elif rgb.dtype == np.uint16:
            normal = np.ascontiguousarray(rgb)
        else:
            normal = encoding.quantize(np.clip(rgb, 0.0, 1.0), np.uint16)
        if scale != 1.0:  # U3M: x and y scaled, then renormalised
            vectors = encoding.decode_normals(normal)
            vectors[..., :2] *= np.float32(scale)
            vectors /= np.linalg.norm(vectors, axis=2, keepdims=True)
            normal = encoding.encode_normals(vectors)
        return normal

    def load(self, key: str) -> tuple[np.ndarray | None, dict, str]:
        """(decoded texture or None, the parameter, its JSON path) of the parameter ``key``, size-checked."""
        texture, parameter, where = _texture(self.visual, key, self.where)
        if texture is None:
            return None, parameter, where
        size_mm = _image_size_mm(texture, where)
        array, name = self.archive.image(self.base, texture["image"].get("path"), f"{where}.texture.image.path")
        if array.shape[:2] != self.shape:
            raise InputError(
                f"the {key} map {name!r} is {array.shape[1]} x {array.shape[0]} px but the normal map "
                f"{self.normal_name!r} is {self.shape[1]} x {self.shape[0]} px; all maps must have one size "
                "(export them at one resolution)")
        if any(abs(a - b) > 0.01 * b for a, b in zip(size_mm, self.size_mm, strict=False)):
            raise InputError(
                f"{where}.texture.image covers {size_mm[0]:g} x {size_mm[1]:g} mm but the normal map covers "
                f"{self.size_mm[0]:g} x {self.size_mm[1]:g} mm; all maps must cover one area")
        return array, {**parameter, "texture": texture}, where

    def constant(self, key: str, *, default: float) -> float:
        """The parameter's constant (``default`` when the parameter or its constant is missing)."""
        _, parameter, where = _texture(self.visual, key, self.where)
        return _finite(parameter.get("constant"), f"{where}.constant", default=default)

    def scalar(self, key: str, *, default: float) -> np.ndarray:
        """offset + value · factor of a scalar map, or its constant everywhere (float32)."""
        array, parameter, where = self.load(key)
        if array is None:
            return np.full(self.shape, self.constant(key, default=default), np.float32)
        texture = parameter["texture"]
        factor = _finite(texture.get("factor"), f"{where}.texture.factor", default=1.0)
        offset = _finite(texture.get("offset"), f"{where}.texture.offset", default=0.0)
        values = _scalar_values(array)
        values *= np.float32(factor)
        values += np.float32(offset)
        return values

    def has(self, key: str) -> bool:
        return _texture(self.visual, key, self.where)[0] is not None


def _rgb(channel: np.ndarray) -> np.ndarray:
    return np.repeat(channel[..., None], 3, axis=2)


def _colour(value: Any, where: str) -> np.ndarray:
    colour = _mapping(value, where)
    rgb = [_finite(colour.get(c), f"{where}.{c}") for c in ("r", "g", "b")]
    return np.clip(np.array(rgb, np.float32), 0.0, 1.0)


def _blend(linear: np.ndarray, factor: np.ndarray, mode: str, where: str) -> np.ndarray:
    """U3M's texture_and_color modes (a = texture, b = factor), in linear light."""
    a, b = linear, factor
    if mode == "add":
        return a + b
    if mode == "subtract":
        return a - b
    if mode == "multiply":
        return a * b
    if mode == "divide":
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(b == 0, np.float32(1.0), a / np.where(b == 0, np.float32(1.0), b))
    if mode == "max":
        return np.maximum(a, b)
    if mode == "min":
        return np.minimum(a, b)
    if mode == "overlay":
        return np.where(a < 0.5, 2 * a * b, 1 - 2 * (1 - a) * (1 - b))
    raise InputError(f"{where}.texture.mode {mode!r} is not a U3M blend mode (add, subtract, multiply, divide, max, "
                     "min, overlay)")


_IDENTITY = {"multiply": 1.0, "divide": 1.0, "add": 0.0, "subtract": 0.0, "max": 0.0, "min": 1.0}


def _basecolor(maps: _Maps) -> np.ndarray:
    array, parameter, where = maps.load("basecolor")
    if array is None:
        constant = _colour(parameter.get("constant", {"r": 1, "g": 1, "b": 1}), f"{where}.constant")
        return np.broadcast_to(encoding.quantize(constant, np.uint8), (*maps.shape, 3)).copy()
    texture = parameter["texture"]
    if array.ndim == 2:
        array = _rgb(array)
    elif array.shape[2] < 3:
        array = _rgb(array[..., 0])
    rgb = array[..., :3]
    if rgb.dtype == np.uint16:
        rgb = ((rgb.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
    elif rgb.dtype != np.uint8:
        rgb = encoding.quantize(np.clip(rgb, 0.0, 1.0), np.uint8)
    mode = texture.get("mode", "multiply")
    factor = _colour(texture.get("factor", {"r": 1, "g": 1, "b": 1}), f"{where}.texture.factor")
    if mode in _IDENTITY and bool(np.all(factor == _IDENTITY[mode])):
        return np.ascontiguousarray(rgb)
    table = encoding.decode_lut(np.uint8, srgb=True)
    assert table is not None, "uint8 is an integer type: it always has a table"
    blended = _blend(table[rgb], encoding.srgb_to_linear(factor), str(mode), where)
    return encoding.linear_to_srgb8(np.clip(blended, 0.0, 1.0))


def _custom_section(document: dict) -> dict:
    """Our own custom section when it is there and well formed, else {} (broken custom data is ignored)."""
    custom = document.get("custom")
    section = custom.get(CUSTOM_KEY) if isinstance(custom, dict) else None
    if isinstance(section, dict) and section.get("format") == CUSTOM_FORMAT:
        return section
    return {}


def _import_metadata(material: dict, custom: dict) -> dict[str, Any]:
    raw: dict[str, Any] = {}
    name = material.get("name")
    if isinstance(name, str) and name.strip():
        raw["name"] = name
    description = material.get("description")
    if isinstance(description, str) and description.strip():
        raw["description"] = description
    physics_value = material.get("physics")
    physics = physics_value if isinstance(physics_value, dict) else {}
    weight = physics.get("weight")
    if isinstance(weight, (int, float)) and not isinstance(weight, bool) and weight > 0:
        raw["weight_gsm"] = weight
    for key, field in (("material_type", "construction"), ("construction", "structure")):
        entry = physics.get(key)
        if isinstance(entry, dict) and isinstance(entry.get("type"), str) and entry["type"] != "unknown":
            raw[field] = entry["type"]
    composition = physics.get("composition")
    parts = composition.get("parts") if isinstance(composition, dict) else None
    if isinstance(parts, list) and parts:
        fibres = []
        for part in parts:
            if not (isinstance(part, dict) and isinstance(part.get("type"), str)
                    and isinstance(part.get("ratio"), (int, float)) and not isinstance(part.get("ratio"), bool)):
                raise InputError("material.physics.composition.parts entries need a fibre 'type' and a 'ratio'; "
                                 "the .u3m file is not a valid U3M")
            fibres.append({"fibre": part["type"], "percent": round(100.0 * part["ratio"], 2)})
        raw["fibres"] = fibres
    ours = custom.get("metadata")
    if isinstance(ours, dict):
        for key, value in ours.items():
            if key not in _COMMON_FIELDS and key not in raw:
                raw[key] = value
    try:
        return normalise_metadata(raw)
    except InputError as exc:
        raise InputError(f"the U3M's metadata cannot be stored: {exc}") from None


def read_u3ma(path: Path, *, limits: UploadLimits | None = None) -> Material:
    """Read a U3MA (from Selvedge or elsewhere) into a Material, treating it as untrusted input.

    The zip is checked as the catalogue checks uploads before anything is decoded: names that escape
    the archive (absolute, ``..``, drive letters, backslashes), links and special files, duplicates,
    encryption, unknown compression, too many entries, expanded sizes and ratios of zip bombs (declared
    and while reading), overlapping entries; each texture's header (pixel count, real image type) before
    it is decoded.  Then the .u3m: one per archive, U3M 1.0 or 1.1; its front visualisation (else back,
    else side) must have a normal map; every map must have the normal map's pixel size and cover its area
    in mm, with square pixels.  Maps follow U3M's rules: colour blended with its factor in linear light,
    scalar maps as ``offset + factor · value`` (the mean of three channels), normals scaled in x and y and
    renormalised; a missing map takes its constant.  The displacement becomes the height in mm, the
    roughness the gloss (the inverse of the export's mapping), the alpha map the albedo's alpha.

    Parameters
    ----------
    path : Path
        The .u3ma file.
    limits : UploadLimits, optional
        What the archive may hold (size, entries, textures, pixels, expanded bytes, ratio, JSON size);
        default :class:`~selvedge.catalogue.uploads.UploadLimits`.

    Returns
    -------
    Material
        With the metadata U3M's common section has (name, description, weight, fibres, construction,
        structure) and, from a Selvedge export, the rest from its custom section; ``repeat_mm`` the
        textures' size when they repeat in the normal mode.

    Raises
    ------
    InputError
        One sentence naming what is wrong and what to do; nothing is kept.
    """
    limits = limits or UploadLimits()
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    size = path.stat().st_size
    if size > limits.max_bytes:
        raise InputError(f"{path.name} is {uploads._size(size)}; a U3MA may be at most "
                         f"{uploads._size(limits.max_bytes)}")
    try:
        archive = zipfile.ZipFile(path)
    except zipfile.LargeZipFile:
        raise InputError(f"{path.name} needs zip64, which U3MA does not allow; export it again") from None
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, struct.error):
        raise InputError(f"{path.name} is not a zip archive, so not a U3MA (a zip of one .u3m file and its "
                         "textures); export the material again") from None
    with archive, tempfile.TemporaryDirectory(prefix="selvedge-u3ma-") as scratch:
        opened = _Archive(archive, limits, Path(scratch))
        name, document = opened.u3m()
        return _material_from_document(opened, PurePosixPath(name).parent, document, name)


def _material_from_document(archive: _Archive, base: PurePosixPath, document: Any, name: str) -> Material:
    if not isinstance(document, dict) or "material" not in document:
        raise InputError(f"{name} is not a U3M document (a JSON object with 'schema' and 'material')")
    schema = document.get("schema")
    if schema not in SCHEMA_VERSIONS_READ:
        raise InputError(f"{name} is U3M {schema!r}; Selvedge reads U3M {' and '.join(SCHEMA_VERSIONS_READ)}")
    material = _mapping(document["material"], "material")
    side = next((key for key in ("front", "back", "side") if material.get(key) is not None), None)
    if side is None:
        raise InputError("the U3M has no visualisation (material.front, back and side are all null); a sample needs "
                         "its maps")
    where = f"material.{side}"
    custom = _custom_section(document)
    metadata = _import_metadata(material, custom)  # before any texture is decoded: bad metadata fails fast
    maps = _Maps(archive, base, _mapping(material[side], where), where)
    width_mm, height_mm = maps.size_mm
    rows, cols = maps.shape
    pixel_x, pixel_y = width_mm / cols, height_mm / rows
    if abs(pixel_x - pixel_y) > 0.01 * max(pixel_x, pixel_y):
        raise InputError(f"the normal map is {cols} x {rows} px over {width_mm:g} x {height_mm:g} mm: its pixels are "
                         f"not square ({pixel_x:.4g} x {pixel_y:.4g} mm); Selvedge maps need square pixels")
    maps_value = custom.get("maps")
    mapping = maps_value if isinstance(maps_value, dict) else {}
    rough_value = mapping.get("roughness_from_gloss")
    rough = rough_value if isinstance(rough_value, dict) else {}
    matte = rough.get("matte", MATTE_ROUGHNESS)
    effect = rough.get("gloss_effect", GLOSS_EFFECT)
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v <= 1 for v in (matte, effect)):
        matte, effect = MATTE_ROUGHNESS, GLOSS_EFFECT  # broken custom data: ignored, as U3M asks

    albedo = _basecolor(maps)
    if maps.has("alpha") or maps.constant("alpha", default=1.0) < 1.0:
        alpha = encoding.quantize(np.clip(maps.scalar("alpha", default=1.0), 0.0, 1.0), np.uint8)
        if not bool(np.all(alpha == 255)):
            albedo = np.dstack([albedo, alpha])
    height = maps.scalar("displacement", default=0.0)
    gloss = None
    if maps.has("roughness") or abs(maps.constant("roughness", default=matte) - matte) > 0.5 / 255:
        roughness = np.clip(maps.scalar("roughness", default=matte), 0.0, 1.0)
        gloss = encoding.quantize(np.clip((1.0 - roughness / np.float32(matte)) / np.float32(effect), 0.0, 1.0),
                                  np.uint8)
    is_repeat = mapping.get("is_repeat", True) is not False and maps.repeat_mode == "normal"
    claimed = custom.get("sample_id")
    fabric = custom.get("repeat_mm")
    fabric_repeat = None
    if isinstance(fabric, list) and len(fabric) == 2 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0 for v in fabric):
        fabric_repeat = (float(fabric[0]), float(fabric[1]))
    return Material(
        albedo=albedo, normal=maps.normal, height=height, gloss=gloss, pixel_size_mm=(pixel_x + pixel_y) / 2,
        repeat_mm=(width_mm, height_mm) if is_repeat else None, fabric_repeat_mm=fabric_repeat,
        metadata=metadata, sample_id=claimed if isinstance(claimed, str) and 0 < len(claimed) <= 64 else None,
        file_digests=dict(archive.digests),
    )
