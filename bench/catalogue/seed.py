"""Seed a benchmark catalogue: N samples written directly as rows (no captures).

The catalogue is opened with :func:`selvedge.catalogue.store.open_catalogue`
(so the migrations run) and filled with ORM bulk inserts of the models in
batches; the full text is the server's own in-memory engine, built from
the rows (nothing to index here).

The metadata is generated to look like a real mill's catalogue, with skewed
frequencies (Zipf-like suppliers and tags, mostly woven and knit, cotton and
polyester most common, dark colours most common):

* names from word lists: ``[collection] [finish] [colour name] [fibre] [structure]``,
  e.g. "Alvena brushed midnight cotton twill"; the collection words are
  pseudo-words shared by ~5 samples each (the *rare* full-text terms);
* construction / structure / fibres from :mod:`selvedge.catalogue.vocabulary`,
  structure conditional on construction, compositions summing to 100 %;
* weights 60–450 g/m² around a per-structure mean; widths 140–180 cm;
* ~40 suppliers, ~60 tags (1–4 per sample);
* 1–4 dominant colours in CIE Lab with weights, the first one also in
  ``colour_l/a/b`` and ``colour_family`` (from :func:`descriptors.colour_family`);
* a surface descriptor of :data:`descriptors.SURFACE_DESCRIPTOR_SIZE` float32,
  L2-normalised, non-negative, clustered by structure (so "similar" finds
  siblings);
* the file rows a real 2048² ingest writes (36 roles: maps, web levels,
  thumbnail, tiles, photos), all pointing at one of two small shared blobs
  (a JPEG and a PNG), so ``/files/...`` serves something;
* a ``capture`` record shaped like a real one (method, statistics, 8 lights).

The folder is built in a staging folder beside the target and renamed into
place; ``bench-manifest.json`` records the parameters and the generator's
source hash, and a matching manifest means the folder is reused.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import math
import shutil
import sqlite3
import sys
import time
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np

MANIFEST = "bench-manifest.json"
#: Bump when the generated content changes meaning.
SEED_REVISION = 2

# --------------------------------------------------------------------------- word lists

CONSTRUCTION_WEIGHTS = {"Woven": 52, "Knit": 38, "Elastics": 3, "Leather": 2, "other": 4, "Artwork": 1}
STRUCTURE_WEIGHTS = {
    "Woven": {"Plain weave": 20, "Twill": 16, "Poplin": 8, "Satin": 7, "Oxford": 5, "Canvas": 6,
              "Twill - right hand (Z)": 6, "Twill - left hand (S)": 3, "Dobby": 5, "Jacquard": 6, "Ripstop": 3,
              "Taffeta": 3, "Doubleweave": 2, "other": 4},
    "Knit": {"Single jersey": 30, "1 x 1 rib": 10, "2 x 2 rib": 5, "4 x 2 rib": 1, "Interlock": 8, "Pique": 7,
             "French terry": 7, "Fleece": 6, "Polarfleece": 3, "Doubleknit": 4, "Mesh": 4, "Spacer": 2,
             "Tricot": 3, "Velour": 2, "Waffle": 2, "Terry loop": 3, "1 x 1 flatknit": 2},
    "Elastics": {"Tricot": 4, "Raschel": 4, "Mesh": 2},
    "Leather": {"other": 3, "unknown": 1},
    "other": {"other": 6, "Towel": 2, "Terry loop": 1, "Engineered": 1},
    "Artwork": {"other": 1},
}
#: Mean weight (g/m²) per structure; the default is 200.
STRUCTURE_WEIGHT_GSM = {
    "Single jersey": 165, "1 x 1 rib": 220, "2 x 2 rib": 240, "4 x 2 rib": 250, "Interlock": 210, "Pique": 200,
    "French terry": 290, "Fleece": 320, "Polarfleece": 300, "Doubleknit": 280, "Mesh": 120, "Spacer": 330,
    "Tricot": 150, "Velour": 280, "Waffle": 230, "Terry loop": 340, "1 x 1 flatknit": 260, "Raschel": 140,
    "Plain weave": 140, "Twill": 260, "Poplin": 110, "Satin": 105, "Oxford": 150, "Canvas": 350,
    "Twill - right hand (Z)": 300, "Twill - left hand (S)": 290, "Dobby": 150, "Jacquard": 250, "Ripstop": 120,
    "Taffeta": 80, "Doubleweave": 320, "Towel": 400, "Engineered": 220,
}
#: Primary fibres and their frequency; the second column is the chance of a second (blend) fibre.
PRIMARY_FIBRES = {
    "Cotton": (30, 0.35), "Polyester": (14, 0.4), "Organic cotton": (6, 0.25), "Wool": (6, 0.45),
    "Linen": (5, 0.4), "Rayon": (5, 0.4), "Polyamide": (5, 0.5), "Recycled polyester": (4, 0.3), "Silk": (3, 0.2),
    "Lyocell": (3, 0.4), "Modal": (2, 0.5), "Virgin wool": (2, 0.3), "Acrylic": (2, 0.5), "Cashmere": (1, 0.5),
    "Hemp": (1, 0.5), "Recycled cotton": (2, 0.7), "Acetate": (1, 0.4), "Cupro": (1, 0.3), "Alpaca": (1, 0.6),
    "Mohair": (1, 0.6), "Ramie": (1, 0.5), "Recycled polyamide": (1, 0.4), "Triacetate": (1, 0.3),
}
SECOND_FIBRES = {"Polyester": 10, "Cotton": 8, "Polyamide": 6, "Wool": 3, "Rayon": 3, "Linen": 2, "Acrylic": 2,
                 "Modal": 2, "Silk": 1, "Cashmere": 1, "Lyocell": 1}
STRETCH_CHANCE = {"Knit": 0.35, "Woven": 0.12, "Elastics": 0.95}

SUPPLIER_FIRST = ("Lanificio", "Tessitura", "Filatura", "Maglificio", "Seterie", "Tissage", "Weberei", "Textil",
                  "Mills", "Fabrics")
SUPPLIER_SECOND = ("Aurora", "Blu", "Nord", "Sole", "Como", "Biella", "Prato", "Lyon", "Vogt", "Harris", "Avon",
                   "Kaze", "Bergamo", "Alpina", "Riviera", "Rossi", "Marchetti", "Duval", "Hartmann", "Oro")
TAGS = (
    "basics", "t-shirt", "shirting", "suiting", "denim", "bottoms", "outerwear", "knitwear", "winter", "summer",
    "organic", "recycled", "stretch", "lustrous", "eveningwear", "upholstery", "outdoor", "sportswear",
    "lingerie", "workwear", "childrenswear", "bestseller", "new", "ss27", "aw27", "ss26", "aw26", "core",
    "sustainable", "gots", "oeko-tex", "bluesign", "water-repellent", "breathable", "brushed", "washed",
    "peached", "mercerised", "yarn-dyed", "piece-dyed", "printed", "melange", "heavyweight", "lightweight",
    "drapey", "crisp", "soft-hand", "textured", "sheer", "reversible", "dresses", "trousers", "jackets",
    "coats", "loungewear", "swimwear", "accessories", "home", "archive", "sample-sale",
)
FINISHES = ("brushed", "washed", "peached", "mercerised", "slub", "crinkle", "stretch", "heavy", "light", "soft",
            "crisp", "enzyme", "garment-dyed", "melange", "vintage", "compact", "fine", "chunky", "dry", "fluid")
STRUCTURE_WORDS = {
    "Single jersey": "jersey", "1 x 1 rib": "rib", "2 x 2 rib": "2x2 rib", "4 x 2 rib": "4x2 rib",
    "Plain weave": "plain weave", "Twill - right hand (Z)": "Z twill", "Twill - left hand (S)": "S twill",
    "Taffeta": "taffeta", "Terry loop": "terry", "1 x 1 flatknit": "flatknit", "other": "fabric",
    "unknown": "fabric",
}
#: Colour families with their frequency, a Lab centre (L, C, hue°) and spreads, and colour names.
COLOURS = {
    "navy": (14, (22, 28, 285), (5, 8, 12), ("navy", "midnight", "ink", "marine", "indigo")),
    "black": (12, (9, 2, 250), (3, 2, 90), ("black", "jet", "onyx", "raven")),
    "grey": (11, (55, 3, 240), (18, 2, 90), ("grey", "charcoal", "slate", "ash", "graphite", "silver")),
    "white": (7, (95, 2, 90), (2, 1.5, 60), ("white", "optic white", "snow", "chalk")),
    "beige": (12, (78, 14, 80), (8, 5, 10), ("beige", "ecru", "oatmeal", "sand", "camel", "stone", "cream")),
    "brown": (6, (38, 22, 65), (9, 7, 9), ("brown", "chocolate", "tobacco", "walnut", "rust", "cognac")),
    "blue": (8, (48, 35, 265), (10, 10, 15), ("blue", "cobalt", "denim", "sky", "cornflower", "chambray")),
    "red": (5, (42, 55, 30), (8, 10, 8), ("red", "scarlet", "burgundy", "brick", "cherry", "oxblood")),
    "green": (6, (45, 30, 140), (10, 10, 20), ("green", "olive", "forest", "sage", "bottle", "moss")),
    "pink": (4, (75, 25, 355), (7, 8, 12), ("pink", "rose", "blush", "dusty pink", "fuchsia")),
    "purple": (3, (35, 35, 320), (8, 8, 8), ("purple", "plum", "aubergine", "lilac", "violet")),
    "yellow": (3, (80, 65, 92), (6, 12, 8), ("yellow", "mustard", "lemon", "ochre", "saffron")),
    "orange": (3, (62, 55, 62), (7, 10, 6), ("orange", "terracotta", "tangerine", "copper")),
    "teal": (3, (50, 28, 200), (8, 8, 12), ("teal", "petrol", "aqua", "jade")),
}
#: A real 2048² capture's file roles (8 maps/records, web maps and levels, thumbnail, tiles, 8 photos twice).
FILE_ROLES = (
    ("map/albedo", "png", 6_200_000, 2048), ("map/normal", "png", 19_000_000, 2048),
    ("map/height", "png", 6_800_000, 2048), ("map/height-float", "tif", 16_800_000, 2048),
    ("map/gloss", "png", 400_000, 2048), ("map/confidence", "png", 5_100_000, 2048),
    ("capture/record", "json", 4_800, None), ("capture/report", "html", 2_400_000, None),
    ("web/normal", "png", 7_000_000, 2048), ("web/albedo", "png", 6_500_000, 2048),
    ("web/normal@256", "png", 150_000, 256), ("web/normal@512", "png", 560_000, 512),
    ("web/normal@1024", "png", 2_000_000, 1024), ("web/albedo@256", "png", 140_000, 256),
    ("web/albedo@512", "png", 520_000, 512), ("web/albedo@1024", "png", 1_900_000, 1024),
    ("thumbnail", "jpg", 34_000, 320), ("tile/albedo", "png", 400_000, 512), ("tile/normal", "png", 420_000, 512),
    ("tile/height", "png", 330_000, 512),
    *((f"photo/original/{k:02d}", "png", 22_000_000, None) for k in range(8)),
    *((f"photo/web/{k:02d}", "jpg", 330_000, 1600) for k in range(8)),
)
MEDIA_TYPES = {"png": "image/png", "jpg": "image/jpeg", "tif": "image/tiff", "json": "application/json",
               "html": "text/html"}


def _pseudo_words(rng: np.random.Generator, count: int) -> list[str]:
    """Pronounceable made-up words (collection names): the rare full-text terms."""
    onsets = ("b", "c", "d", "f", "g", "l", "m", "n", "p", "r", "s", "t", "v", "z", "br", "cr", "fl", "gr", "st", "tr")
    vowels = ("a", "e", "i", "o", "u", "ae", "ia", "io")
    codas = ("", "n", "r", "l", "s", "x", "th", "nd", "rt")
    words: set[str] = set()
    while len(words) < count:
        syllables = int(rng.integers(2, 4))
        word = "".join(str(rng.choice(onsets)) + str(rng.choice(vowels)) for _ in range(syllables))
        words.add(word + str(rng.choice(codas)))
    return sorted(words)


def _zipf_weights(count: int, exponent: float = 1.0) -> np.ndarray:
    weights = 1.0 / np.arange(1, count + 1) ** exponent
    return weights / weights.sum()


def _pick(rng: np.random.Generator, table: dict) -> str:
    keys = list(table)
    weights = np.array([v[0] if isinstance(v, tuple) else v for v in table.values()], float)
    return keys[int(rng.choice(len(keys), p=weights / weights.sum()))]


def _fibres(rng: np.random.Generator, construction: str) -> list[dict]:
    primary = _pick(rng, PRIMARY_FIBRES)
    parts = [primary]
    if rng.random() < PRIMARY_FIBRES[primary][1]:
        second = _pick(rng, {k: v for k, v in SECOND_FIBRES.items() if k != primary})
        parts.append(second)
    stretch = rng.random() < STRETCH_CHANCE.get(construction, 0.05)
    if stretch:
        parts.append("Elastane")
    percents: list[int] = []
    remaining = 100
    elastane = int(rng.choice([2, 3, 5, 8, 15, 20], p=[0.25, 0.2, 0.3, 0.1, 0.1, 0.05])) if stretch else 0
    main = parts[:-1] if stretch else parts
    remaining -= elastane
    if len(main) == 2:
        first = int(rng.choice([50, 55, 60, 65, 70, 80]))
        first = min(first, remaining - 5)
        percents = [first, remaining - first]
    else:
        percents = [remaining]
    if stretch:
        percents.append(elastane)
    fibres = [{"fibre": f, "percent": float(p)} for f, p in zip(parts, percents, strict=True)]
    assert abs(sum(p for p in percents) - 100) < 1e-9
    return fibres


def _lab(rng: np.random.Generator, family: str) -> list[float]:
    _, (L, C, h), (sL, sC, sh), _ = COLOURS[family]
    Lv = float(np.clip(rng.normal(L, sL), 1, 99))
    Cv = float(abs(rng.normal(C, sC)))
    hv = math.radians(rng.normal(h, sh))
    return [round(Lv, 3), round(Cv * math.cos(hv), 3), round(Cv * math.sin(hv), 3)]


def _dominant(rng: np.random.Generator, family: str, descriptors) -> list[dict]:
    count = int(rng.choice([1, 2, 3, 4], p=[0.3, 0.4, 0.2, 0.1]))
    weights = np.sort(rng.dirichlet(np.full(count, 1.5)))[::-1]
    if weights[0] < 0.4:  # the first colour is the dominant one
        weights[0] += 0.4
        weights /= weights.sum()
        weights = np.sort(weights)[::-1]
    labs = [_lab(rng, family)]
    for _ in range(count - 1):
        other = family if rng.random() < 0.4 else _pick(rng, COLOURS)
        labs.append(_lab(rng, other))
    return [{"lab": lab, "weight": round(float(w), 4), "hex": descriptors.lab_to_hex(lab),
             "family": descriptors.colour_family(lab)} for lab, w in zip(labs, weights, strict=True)]


def _descriptor(rng: np.random.Generator, prototype: np.ndarray) -> bytes:
    vector = np.abs(prototype + rng.normal(0.0, 0.12, prototype.shape))
    vector /= np.linalg.norm(vector)
    return vector.astype(np.float32).tobytes()


def _capture_record(rng: np.random.Generator, pixels: int) -> dict:
    lights = []
    for k in range(8):
        tilt = 45.0 * k
        direction = [round(math.cos(math.radians(tilt)) * 0.707106781, 9),
                     round(math.sin(math.radians(tilt)) * 0.707106781, 9), 0.707106781]
        lights.append({"image": f"img_{k:02d}.png", "direction": direction, "tilt_deg": tilt, "slant_deg": 45.0,
                       "intensity": None})
    residual = float(rng.uniform(0.003, 0.02))
    return {
        "method": "robust", "integration": "dct",
        "statistics": {"pixels": pixels, "residual_mean": residual, "residual_median": residual * 0.95,
                       "residual_p95": residual * 2.1, "images_used_mean": float(rng.uniform(6.5, 8.0)),
                       "shadowed_fraction": float(rng.uniform(0, 0.08)),
                       "highlight_fraction": float(rng.uniform(0, 0.06)), "saturated_fraction": 0.0,
                       "underdetermined_fraction": 0.0},
        "lights": lights, "warnings": [],
    }


def _shared_blobs(catalogue) -> dict[str, tuple[str, int]]:
    """Two small real images in the blob store: (digest, size) by extension; other types reuse the PNG."""
    import cv2

    image = np.zeros((64, 64, 3), np.uint8)
    image[:] = (120, 90, 40)
    image[::8] = (200, 180, 150)
    blobs = {}
    for extension in ("jpg", "png"):
        ok, data = cv2.imencode(f".{extension}", image)
        assert ok
        digest, _ = catalogue.blobs.put_bytes(data.tobytes())
        blobs[extension] = (digest, len(data))
    return blobs


class Vocab:
    """Everything drawn once per catalogue: suppliers, tag and collection frequencies, descriptor prototypes."""

    def __init__(self, rng: np.random.Generator) -> None:
        from selvedge.catalogue.descriptors import SURFACE_DESCRIPTOR_SIZE
        from selvedge.catalogue.vocabulary import STRUCTURES

        names = {f"{a} {b}" for a in SUPPLIER_FIRST for b in SUPPLIER_SECOND}
        self.suppliers = list(rng.permutation(sorted(names))[:40])
        self.supplier_p = _zipf_weights(len(self.suppliers), 0.9)
        self.tags = list(rng.permutation(TAGS))
        self.tag_p = _zipf_weights(len(self.tags), 0.8)
        self.prototypes = {s: np.abs(rng.normal(0.5, 0.35, SURFACE_DESCRIPTOR_SIZE)) for s in STRUCTURES}


def generate_rows(count: int, seed: int, *, blobs: dict, descriptors) -> tuple[list, list, list, list, list]:
    """Rows (dicts) for samples, fibres, tags, files and the full-text bodies."""
    from selvedge.catalogue import colournames
    from selvedge.catalogue.rows import searchable_text

    rng = np.random.default_rng(seed)
    vocab = Vocab(rng)
    collections = _pseudo_words(rng, max(10, count // 5))  # ~5 samples per collection word
    samples, fibres, tags, files, bodies = [], [], [], [], []
    start = datetime(2025, 1, 1, tzinfo=timezone.utc)
    span = 2 * 365 * 86400
    times = np.sort(rng.uniform(0, span, count))
    article_numbers = rng.permutation(np.arange(10000, 100000))[:count]
    for index in range(count):
        construction = _pick(rng, CONSTRUCTION_WEIGHTS)
        structure = _pick(rng, STRUCTURE_WEIGHTS[construction])
        if rng.random() < 0.02:
            construction = structure = None  # not every sample is described
        sample_fibres = _fibres(rng, construction or "other")
        family = _pick(rng, COLOURS)
        dominant = _dominant(rng, family, descriptors)
        primary = dominant[0]
        colour_word = str(rng.choice(COLOURS[family][3]))
        collection = str(rng.choice(collections))
        finish = str(rng.choice(FINISHES))
        fibre_word = sample_fibres[0]["fibre"].lower()
        structure_word = STRUCTURE_WORDS.get(structure or "other", (structure or "fabric").lower())
        name = f"{collection.capitalize()} {finish} {colour_word} {fibre_word} {structure_word}"
        mean = STRUCTURE_WEIGHT_GSM.get(structure or "", 200)
        weight = float(np.clip(round(rng.normal(mean, mean * 0.18)), 60, 450))
        supplier = str(rng.choice(vocab.suppliers, p=vocab.supplier_p)) if rng.random() < 0.97 else None
        sample_tags = sorted(set(rng.choice(vocab.tags, size=int(rng.integers(1, 5)), p=vocab.tag_p)))
        colour_names = [colour_word] + ([str(rng.choice(COLOURS[dominant[1]["family"]][3]))]
                                        if len(dominant) > 1 and rng.random() < 0.5 else [])
        sample_id = str(__import__("uuid").UUID(bytes=rng.bytes(16), version=4))
        created = start + timedelta(seconds=float(times[index]))
        pixel = float(rng.choice([0.02, 0.025, 0.03, 0.05]))
        width_px = height_px = 2048
        description = None
        if rng.random() < 0.6:
            description = (f"{finish.capitalize()} {structure_word} in {fibre_word}, {int(weight)} g/m². "
                           f"From the {collection.capitalize()} collection.")
        fields = {
            "id": sample_id, "name": name, "article_number": f"SV-{int(article_numbers[index]):05d}",
            "description": description, "construction": construction, "structure": structure,
            "weight_gsm": weight, "width_cm": float(rng.choice([140, 145, 150, 155, 160, 180])),
            "supplier": supplier, "colour_names": colour_names,
            "extra": {"season": str(rng.choice(["SS26", "AW26", "SS27", "AW27"])),
                      "mill_reference": f"M{int(rng.integers(1000, 9999))}-{int(rng.integers(10, 99))}"},
            "pixel_size_mm": pixel, "width_mm": width_px * pixel, "height_mm": height_px * pixel,
            "width_px": width_px, "height_px": height_px,
            "repeat_x_mm": round(float(rng.uniform(1, 12)), 3) if rng.random() < 0.7 else None,
            "repeat_y_mm": None,
            "colour_l": primary["lab"][0], "colour_a": primary["lab"][1], "colour_b": primary["lab"][2],
            "colour_family": primary["family"], "dominant_colours": dominant,
            "surface_descriptor": _descriptor(rng, vocab.prototypes[structure or "unknown"]),
            "descriptor_version": descriptors.SURFACE_DESCRIPTOR_VERSION,
            "source": "capture" if rng.random() < 0.9 else "import",
            "source_digest": hashlib.sha256(rng.bytes(32)).hexdigest(),
            "capture": _capture_record(rng, width_px * height_px),
            "created_at": created, "updated_at": created,
        }
        fields["repeat_y_mm"] = fields["repeat_x_mm"]
        facts = _curator_facts(rng, structure)
        fields.update(facts["columns"])
        samples.append(fields)
        fibres += [{"sample_id": sample_id, "position": k, "fibre": f["fibre"], "percent": f["percent"]}
                   for k, f in enumerate(sample_fibres)]
        tags += [{"sample_id": sample_id, "field": "tags", "value": str(t), "position": k}
                 for k, t in enumerate(sample_tags)]
        tags += [{"sample_id": sample_id, "field": name, "value": value, "position": k}
                 for name, values in facts["lists"].items() for k, value in enumerate(values)]
        for role, extension, size, side in FILE_ROLES:
            digest, _ = blobs["jpg" if extension == "jpg" else "png"]
            files.append({"sample_id": sample_id, "role": role, "digest": digest,
                          "media_type": MEDIA_TYPES[extension], "extension": extension,
                          "size_bytes": int(size * rng.uniform(0.8, 1.2)), "width": side, "height": side})
        bodies.append((sample_id, searchable_text({**fields, "fibres": sample_fibres, "tags": sample_tags,
                                                   **facts["lists"]})))
    # Colour names as an ingest stores them, named in one vectorised call.
    entries = [colour for sample in samples for colour in sample["dominant_colours"]]
    for colour, name in zip(entries, colournames.colour_names([c["lab"] for c in entries]), strict=True):
        colour["name"] = name
    return samples, fibres, tags, files, bodies


def _curator_facts(rng: np.random.Generator, structure: str | None) -> dict:
    """Price, minimum order, lead time, availability, origin, licence (columns) and finishes, care,
    certifications (lists), with a mill's frequencies."""
    from selvedge.catalogue import vocabulary

    columns = {
        "price_per_metre": round(float(rng.lognormal(2.3, 0.45)), 2) if rng.random() < 0.8 else None,
        "currency": str(rng.choice(["EUR", "EUR", "EUR", "USD", "GBP"])),
        "minimum_order_m": float(rng.choice([50, 100, 150, 300, 500, 1000])) if rng.random() < 0.7 else None,
        "lead_time_days": float(rng.choice([7, 14, 21, 28, 42, 56, 70])) if rng.random() < 0.6 else None,
        "availability": str(rng.choice(["in stock", "in stock", "made to order", "sample only", "discontinued"])),
        "origin": str(rng.choice(["IT", "IT", "IT", "PT", "TR", "IN", "CN", "JP", "FR", "DE", "GB", "BE"])),
        "licence": None if rng.random() < 0.85 else str(rng.choice(["CC0-1.0", "CC-BY-4.0"])),
    }
    finishes = sorted(set(rng.choice(vocabulary.FINISH.values, size=int(rng.integers(0, 3)))))
    care = [str(rng.choice(["wash-30", "wash-40", "wash-60", "wash-hand", "no-wash"])),
            str(rng.choice(["no-bleach", "bleach-oxygen"])), str(rng.choice(["iron-low", "iron-medium", "iron-high"]))]
    certs = sorted(set(rng.choice(vocabulary.CERTIFICATION.values, size=int(rng.choice([0, 0, 1, 2])))))
    return {"columns": columns, "lists": {"finishes": [str(f) for f in finishes], "care": care,
                                          "certifications": [str(c) for c in certs]}}


def source_sha1() -> str:
    """Hash of this generator, so a change regenerates the cache."""
    return hashlib.sha1(inspect.getsource(sys.modules[__name__]).encode()).hexdigest()


def _schema_sha1() -> str:
    from selvedge.catalogue import models
    from selvedge.catalogue.store import MIGRATIONS

    digest = hashlib.sha1(Path(models.__file__).read_bytes())
    for path in sorted(MIGRATIONS.rglob("*.py")):
        digest.update(path.read_bytes())
    return digest.hexdigest()


def manifest_params(count: int, seed: int) -> dict:
    return {"count": count, "seed": seed, "revision": SEED_REVISION, "generator_sha1": source_sha1(),
            "schema_sha1": _schema_sha1()}


def seed_catalogue(folder: Path, count: int = 10_000, *, seed: int = 0, batch: int = 1000, log=print) -> dict:
    """Write a fresh catalogue of ``count`` samples into ``folder`` (replacing it); returns the manifest."""
    from sqlalchemy import func, insert, select

    from selvedge.catalogue import descriptors, models
    from selvedge.catalogue.models import Sample, SampleFibre, SampleFile, SampleValue
    from selvedge.catalogue.store import open_catalogue

    folder = Path(folder)
    staging = folder.with_name(folder.name + ".seeding")
    shutil.rmtree(staging, ignore_errors=True)
    timings: dict[str, float] = {}
    started = time.perf_counter()
    catalogue = open_catalogue(staging)  # creates the folder and runs the migrations
    timings["open_and_migrate_s"] = time.perf_counter() - started
    try:
        blobs = _shared_blobs(catalogue)
        t0 = time.perf_counter()
        samples, fibres, tags, files, bodies = generate_rows(count, seed, blobs=blobs, descriptors=descriptors)
        timings["generate_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        for start in range(0, count, batch):
            ids = {s["id"] for s in samples[start:start + batch]}
            with catalogue.session() as session, session.begin():
                session.execute(insert(Sample), samples[start:start + batch])
                session.execute(insert(SampleFibre), [r for r in fibres if r["sample_id"] in ids])
                session.execute(insert(SampleValue), [r for r in tags if r["sample_id"] in ids])
                session.execute(insert(SampleFile), [r for r in files if r["sample_id"] in ids])
                models.bump_generation(session, ids)  # the write generation and change log indexes key on
            log(f"  seeded {min(start + batch, count)}/{count}")
        timings["insert_s"] = time.perf_counter() - t0
        with catalogue.session() as session:
            counts = {
                "samples": session.scalar(select(func.count()).select_from(Sample)),
                "fibres": session.scalar(select(func.count()).select_from(SampleFibre)),
                "values": session.scalar(select(func.count()).select_from(SampleValue)),
                "files": session.scalar(select(func.count()).select_from(SampleFile)),
            }
    finally:
        catalogue.close()
    # Checkpoint the WAL and refresh the planner's statistics, as a long-running catalogue would have.
    t0 = time.perf_counter()
    with sqlite3.connect(staging / "catalogue.db") as connection:
        connection.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    timings["checkpoint_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - started
    manifest = {
        "params": manifest_params(count, seed),
        "counts": counts,
        "timings": {k: round(v, 3) for k, v in timings.items()},
        "database_bytes": (staging / "catalogue.db").stat().st_size,
        "generated": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
    (staging / MANIFEST).write_text(json.dumps(manifest, indent=2))
    if folder.exists():
        shutil.rmtree(folder)
    staging.rename(folder)
    return manifest


def ensure_catalogue(folder: Path, count: int, *, seed: int = 0, reseed: bool = False, log=print) -> dict:
    """Reuse ``folder`` when its manifest matches, otherwise seed it; returns the manifest (+ ``reused``)."""
    path = Path(folder) / MANIFEST
    if path.is_file() and (Path(folder) / "catalogue.db").is_file() and not reseed:
        try:
            manifest = json.loads(path.read_text())
            if manifest.get("params") == manifest_params(count, seed):
                log(f"  reusing {folder} ({manifest['counts']['samples']} samples, cached)")
                return {**manifest, "reused": True}
            log(f"  {folder}: manifest does not match; reseeding")
        except (OSError, ValueError, KeyError) as exc:
            log(f"  {folder}: unusable manifest ({exc}); reseeding")
    manifest = seed_catalogue(Path(folder), count, seed=seed, log=log)
    log(f"  seeded {folder} in {manifest['timings']['total_s']:.1f} s")
    return {**manifest, "reused": False}


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description="Seed a benchmark catalogue")
    parser.add_argument("folder", type=Path)
    parser.add_argument("--count", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--reseed", action="store_true")
    args = parser.parse_args()
    print(json.dumps(ensure_catalogue(args.folder, args.count, seed=args.seed, reseed=args.reseed), indent=2))
