"""A seeded, realistic textile library with ground truth, for relevance tests.

:func:`generate` makes the same list of :class:`CorpusSample` every time (a seeded numpy RNG and fixed
word lists): about 230 samples as a mill's or a brand's fabric library holds them — articles in one
to three colourways (sharing an article number), named the way mills name them ("Alvena brushed
indigo denim", "Calder merino wool flannel"), with article numbers, some descriptions, construction,
structure and fibres from the catalogue's vocabularies, weights and widths typical of each kind of
fabric, suppliers with their countries, tags, finishes, certifications, availability, prices, and one
to three dominant colours as sRGB hex codes drawn per named colour (navy, indigo, denim blue, ...).

The metadata is written the way people write it, not the way the catalogue stores it: fibres as
"98% cotton / 2% spandex" or "viscose 70%, linen 30%", denim weights in ounces, supplier colour names
that are sometimes plain ("Navy"), sometimes fanciful ("Midnight") and sometimes missing.

Each sample keeps its ground truth — what a person looking at the fabric and its label knows: the
kind of fabric (``archetype``: denim, chambray, poplin ...), its structure and fibres (canonical), its
weight in g/m² and width in cm, its colours by the word a person would use.  Queries
(:mod:`.queries`) define their relevant samples from this truth only.

:func:`build_catalogue` writes the samples with :func:`selvedge.catalogue.seeding.add_metadata_sample`
in one transaction and returns the open catalogue and the samples with their ids.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any

import numpy as np

from selvedge.catalogue import vocabulary as vocab

SEED = 20250611
#: Bump when the generated content changes meaning (results.json records it).
CORPUS_REVISION = 1

OZ = 33.9057475  # g/m² per oz/yd²

# --------------------------------------------------------------------------- colours

#: sRGB hex codes per colour word (checked against the catalogue's colour families in the tests).
PALETTE: dict[str, tuple[str, ...]] = {
    "navy": ("1f2a44", "1b2340", "222e50", "18203a"),
    "indigo": ("2b3a67", "263159", "2e3f73", "1f2b55", "324a7a"),
    "denim blue": ("4a6fa5", "5b7fae", "3f5f8f", "6a89b5"),
    "sky blue": ("9ec9e8", "a7c7e7", "87b8dc"),
    "royal blue": ("2f4fb5", "3353c4", "2a46a8"),
    "teal": ("006d77", "0f7c80", "1f6f6b"),
    "black": ("1a1a1a", "111111", "202020"),
    "charcoal": ("45474a", "4a4c50", "3f4144"),
    "grey": ("8a8d91", "9a9a9a", "7d8084", "a3a5a8"),
    "ecru": ("efe8d8", "f0e9d6", "e8dfc8"),
    "white": ("f7f7f5", "fbfbfb", "f3f4f1"),
    "beige": ("d9c8a9", "d2bf9c", "cdbb97"),
    "camel": ("c19a6b", "c4a074", "c8a06e"),
    "brown": ("6b4a2f", "5c3b24", "7a5538"),
    "olive": ("6b6b2f", "5f6136", "707040"),
    "forest green": ("2e5339", "244a32", "35603f"),
    "red": ("b3262e", "c0282d", "a82228"),
    "burgundy": ("6d1f2f", "5b2333", "7a2436"),
    "pink": ("e0a3b5", "f2b8c6", "e8a0b0"),
    "mustard": ("c8a030", "d1a833", "bf9a2a"),
    "yellow": ("f0d84a", "ecd13f"),
    "orange": ("e07a2f", "e86e28", "e8833a"),
    "purple": ("5e3a7a", "6b4189", "533270"),
}

#: The colour family a person files each colour word under (``blue`` holds sky, royal and denim blue).
COLOUR_GROUP = {
    "navy": "navy", "indigo": "indigo", "denim blue": "blue", "sky blue": "blue", "royal blue": "blue",
    "teal": "teal", "black": "black", "charcoal": "grey", "grey": "grey", "ecru": "white", "white": "white",
    "beige": "beige", "camel": "beige", "brown": "brown", "olive": "green", "forest green": "green", "red": "red",
    "burgundy": "red", "pink": "pink", "mustard": "yellow", "yellow": "yellow", "orange": "orange",
    "purple": "purple",
}
BLUE_GROUPS = frozenset({"blue", "navy", "indigo"})

#: Suppliers' fanciful colour names per colour word (none of them is another colour's word).
FANCY_NAMES = {
    "navy": ("Midnight", "Ink", "Marine"), "indigo": ("Rinse", "Raw", "Dark wash"),
    "denim blue": ("Mid wash", "Vintage wash"), "sky blue": ("Powder", "Celeste"),
    "royal blue": ("Cobalt", "Ultramarine"), "teal": ("Petrol", "Lagoon"), "black": ("Jet", "Onyx", "Noir"),
    "charcoal": ("Graphite", "Anthracite"), "grey": ("Slate", "Pewter", "Heather"), "ecru": ("Natural", "Oat"),
    "white": ("Optic", "Snow"), "beige": ("Sand", "Oatmeal"), "camel": ("Caramel", "Biscuit"),
    "brown": ("Chocolate", "Walnut", "Tobacco"), "olive": ("Moss", "Army"), "forest green": ("Pine", "Bottle"),
    "red": ("Scarlet", "Cherry", "Poppy"), "burgundy": ("Claret", "Wine", "Oxblood"), "pink": ("Blush", "Peony"),
    "mustard": ("Ochre", "Saffron"), "yellow": ("Lemon", "Sunflower"), "orange": ("Tangerine", "Papaya"),
    "purple": ("Plum", "Aubergine", "Violet"),
}

# --------------------------------------------------------------------------- suppliers

@dataclass(frozen=True)
class Supplier:
    name: str
    prefix: str  # article numbers: "DW-1187"
    country: str  # ISO 3166 alpha-2
    currency: str
    separator: str = "-"


SUPPLIERS = {s.prefix: s for s in (
    Supplier("Denim Works", "DW", "JP", "USD"),
    Supplier("Nordvik Ullvare", "NV", "NO", "EUR", " "),
    Supplier("Lanificio Serravalle", "LS", "IT", "EUR", "."),
    Supplier("Tessitura Ambrosi", "TA", "IT", "EUR", "."),
    Supplier("Hollins & Co", "HC", "GB", "GBP"),
    Supplier("Kaze Knitting", "KZ", "JP", "USD"),
    Supplier("Porto Malhas", "PM", "PT", "EUR"),
    Supplier("Anatolia Örme", "AO", "TR", "EUR"),
    Supplier("Suzhou Silkroad Textiles", "SZ", "CN", "USD"),
    Supplier("Vento Technical Fabrics", "VT", "TW", "USD"),
    Supplier("Linum Baltic", "LB", "LT", "EUR"),
    Supplier("Brightwater Mills", "BW", "GB", "GBP"),
    Supplier("Maison Valette", "MV", "FR", "EUR"),
    Supplier("Coastline Recycled Textiles", "CL", "PT", "EUR"),
)}

# --------------------------------------------------------------------------- kinds of fabric


@dataclass(frozen=True)
class Archetype:
    """One kind of fabric a library holds, with what is typical of it."""

    construction: str
    structures: Mapping[str, float]
    blends: Sequence[tuple[float, tuple[tuple[str, float], ...]]]  # (weight, ((spelling, percent), ...))
    gsm: tuple[float, float]
    widths: Mapping[float, float]
    nouns: Mapping[str, float]  # the name's last words
    colours: Mapping[str, float]
    suppliers: Sequence[str]
    articles: int
    tags: tuple[str, ...] = ()
    finishes: Mapping[str, float] = field(default_factory=dict)  # finish -> probability
    extra_tags: Mapping[str, float] = field(default_factory=dict)
    price: tuple[float, float] = (6.0, 18.0)
    ounces: bool = False  # weights written in oz/yd²
    structure_nouns: Mapping[str, Mapping[str, float]] = field(default_factory=dict)  # nouns that fit one structure


def _w(**weights: float) -> dict[str, float]:
    return {k.replace("_", " "): v for k, v in weights.items()}


C100 = (("cotton", 100),)
ARCHETYPES: dict[str, Archetype] = {
    "denim": Archetype(
        "Woven", {"Twill - right hand (Z)": 6, "Twill - left hand (S)": 2, "Twill": 2},
        ((5, C100), (4, (("cotton", 98), ("elastane", 2))), (2, (("cotton", 92), ("polyester", 6), ("elastane", 2))),
         (1, (("organic cotton", 100),)), (1, (("cotton", 70), ("recycled cotton", 30))),
         (1, (("cotton", 98), ("spandex", 2))), (1, (("cotton", 97), ("Lycra", 3)))),
        (8.5, 14.5), {150: 3, 152: 1, 160: 1, 165: 1, 142: 1}, {"denim": 1},
        _w(indigo=6, denim_blue=4, navy=2, black=3, ecru=1, grey=1), ("DW", "AO", "HC"), 14,
        tags=("denim",), finishes={"stone washed": 0.25, "enzyme washed": 0.15, "sanforised": 0.35, "brushed": 0.1},
        extra_tags={"workwear": 0.15, "raw": 0.15}, price=(9, 24), ounces=True),
    "chambray": Archetype(
        "Woven", {"Plain weave": 1}, ((4, C100), (1, (("cotton", 55), ("linen", 45))), (1, (("organic cotton", 100),))),
        (110, 160), {145: 1, 147: 1, 150: 2}, {"chambray": 2, "chambray shirting": 1},
        _w(denim_blue=4, sky_blue=2, indigo=2, grey=1), ("DW", "TA"), 5, tags=("shirting", "chambray"),
        finishes={"enzyme washed": 0.3, "yarn dyed": 0.5}, price=(7, 14)),
    "poplin": Archetype(
        "Woven", {"Poplin": 1},
        ((5, C100), (2, (("cotton", 97), ("elastane", 3))), (2, (("organic cotton", 100),)),
         (2, (("polyester", 65), ("cotton", 35))), (1, (("cotton", 96), ("spandex", 4)))),
        (95, 130), {145: 1, 147: 1, 148: 1, 150: 3, 152: 1}, {"poplin": 3, "shirting poplin": 1},
        _w(white=5, sky_blue=3, pink=2, ecru=1, navy=1, black=1, yellow=1, forest_green=1),
        ("TA", "LS", "BW", "MV"), 9, tags=("shirting",),
        finishes={"mercerised": 0.35, "crease resistant": 0.2, "sanforised": 0.2}, price=(6, 15)),
    "oxford": Archetype(
        "Woven", {"Oxford": 1}, ((4, C100), (1, (("organic cotton", 100),)), (1, (("cotton", 60), ("polyester", 40)))),
        (130, 170), {147: 1, 150: 3, 152: 1}, {"oxford": 3, "oxford shirting": 1},
        _w(white=3, sky_blue=3, pink=1, ecru=1, grey=1), ("TA", "BW"), 5, tags=("shirting",),
        finishes={"yarn dyed": 0.4, "garment washed": 0.2}, price=(7, 14)),
    "twill": Archetype(
        "Woven", {"Twill": 5, "Twill - right hand (Z)": 1, "Twill - left hand (S)": 1},
        ((5, C100), (3, (("cotton", 98), ("elastane", 2))), (1, (("polyester", 65), ("cotton", 35))),
         (1, (("organic cotton", 100),)), (1, (("cotton", 97), ("spandex", 3)))),
        (200, 340), {142: 1, 145: 1, 150: 3, 155: 1, 160: 1},
        {"twill": 3, "chino twill": 2, "drill": 2, "gabardine": 1, "workwear twill": 1},
        _w(camel=3, beige=3, olive=3, navy=2, black=2, brown=1, forest_green=1, ecru=1), ("HC", "TA", "AO"), 9,
        finishes={"peached": 0.25, "sanforised": 0.3, "garment dyed": 0.15, "brushed": 0.1},
        extra_tags={"workwear": 0.3, "trousers": 0.3}, price=(7, 16)),
    "wool": Archetype(
        "Woven", {"Twill": 3, "Plain weave": 2},
        ((5, (("wool", 100),)), (3, (("merino wool", 100),)), (2, (("virgin wool", 100),)),
         (2, (("wool", 85), ("polyamide", 15))), (1, (("wool", 97), ("elastane", 3))),
         (1, (("wool", 90), ("cashmere", 10)))),
        (180, 320), {150: 2, 155: 1, 160: 1}, {"flannel": 2, "suiting": 2, "tropical suiting": 1},
        _w(charcoal=4, grey=3, navy=4, black=2, camel=2, brown=1, burgundy=1, forest_green=1),
        ("LS", "NV"), 10, tags=("suiting",), finishes={"brushed": 0.3, "raised": 0.1, "crease resistant": 0.1},
        extra_tags={"tailoring": 0.3}, price=(18, 48),
        structure_nouns={"Twill": {"flannel": 2, "suiting": 2, "twill": 1}}),
    "linen": Archetype(
        "Woven", {"Plain weave": 5, "Canvas": 1},
        ((5, (("linen", 100),)), (2, (("linen", 55), ("cotton", 45))), (2, (("linen", 70), ("viscose", 30))),
         (1, (("hemp", 55), ("organic cotton", 45)))),
        (140, 260), {140: 1, 145: 1, 150: 2, 160: 1, 280: 1}, {"linen": 3, "linen shirting": 1},
        _w(ecru=4, white=3, beige=3, sky_blue=2, olive=2, pink=1, mustard=1, navy=1, charcoal=1), ("LB", "MV", "LS"), 9,
        finishes={"enzyme washed": 0.3, "garment washed": 0.2, "stone washed": 0.15, "yarn dyed": 0.2},
        extra_tags={"shirting": 0.3, "summer": 0.4}, price=(9, 22),
        structure_nouns={"Canvas": {"linen canvas": 1}}),
    "canvas": Archetype(
        "Woven", {"Canvas": 1}, ((4, C100), (2, (("organic cotton", 100),)),
                                 (1, (("recycled cotton", 60), ("recycled polyester", 40)))),
        (300, 480), {150: 2, 160: 1, 180: 1}, {"canvas": 3, "duck canvas": 1},
        _w(ecru=3, olive=2, navy=2, mustard=1, black=2, camel=1, red=1), ("HC", "BW"), 5,
        tags=("bags",), finishes={"waxed": 0.3, "water repellent": 0.25, "coated": 0.1},
        extra_tags={"workwear": 0.3, "outdoor": 0.2}, price=(8, 20)),
    "satin": Archetype(
        "Woven", {"Satin": 1},
        ((3, (("silk", 100),)), (2, (("polyester", 100),)), (2, (("viscose", 100),)),
         (2, (("cotton", 97), ("elastane", 3))), (1, (("recycled polyester", 100),)),
         (1, (("silk", 92), ("spandex", 8)))),
        (60, 150), {114: 1, 140: 2, 145: 1, 150: 1}, {"satin": 3, "charmeuse": 1, "duchess satin": 1},
        _w(black=3, burgundy=2, pink=2, ecru=1, beige=1, purple=1, teal=1, navy=1, red=1, white=1),
        ("SZ", "MV"), 8, tags=("eveningwear",), extra_tags={"lining": 0.2, "bridal": 0.1}, price=(9, 45)),
    "technical": Archetype(
        "Woven", {"Ripstop": 2, "Taffeta": 2, "Plain weave": 1},
        ((2, (("polyamide", 100),)), (2, (("nylon", 100),)), (2, (("recycled polyamide", 100),)),
         (2, (("polyester", 100),)), (2, (("recycled polyester", 100),)), (1, (("nylon", 88), ("elastane", 12)))),
        (40, 120), {145: 1, 150: 3, 152: 1}, {"shell": 1},
        _w(black=3, orange=1, red=1, royal_blue=2, olive=2, forest_green=1, navy=2, yellow=1, grey=1),
        ("VT", "CL"), 8, tags=("outdoor", "technical"),
        finishes={"water repellent": 0.55, "coated": 0.2, "laminated": 0.15}, price=(6, 19),
        structure_nouns={"Ripstop": {"ripstop": 1}, "Taffeta": {"taffeta": 1}}),
    "viscose": Archetype(
        "Woven", {"Plain weave": 3, "Twill": 1},
        ((4, (("viscose", 100),)), (1, (("viscose", 97), ("elastane", 3))), (2, (("Tencel", 100),)),
         (1, (("lyocell", 70), ("linen", 30)))),
        (90, 160), {140: 1, 145: 1, 150: 2}, {"crepe": 2, "challis": 1},
        _w(black=2, teal=1, mustard=1, pink=1, burgundy=1, ecru=1, olive=1, red=1, purple=1, sky_blue=1),
        ("MV", "SZ", "AO"), 6, finishes={"printed": 0.4, "peached": 0.15},
        extra_tags={"dresses": 0.4, "fluid": 0.3}, price=(5, 13),
        structure_nouns={"Twill": {"twill": 1}}),
    "jersey": Archetype(
        "Knit", {"Single jersey": 1},
        ((5, C100), (3, (("organic cotton", 100),)), (3, (("cotton", 95), ("elastane", 5))),
         (1, (("cotton", 92), ("spandex", 8))), (1, (("modal", 92), ("elastane", 8))),
         (1, (("polyester", 50), ("cotton", 50))), (2, (("merino wool", 100),)), (1, (("recycled polyester", 100),)),
         (1, (("Tencel", 95), ("elastane", 5))), (1, (("organic cotton", 95), ("Lycra", 5)))),
        (120, 220), {160: 2, 170: 1, 180: 2, 185: 1}, {"jersey": 4, "slub jersey": 1, "single jersey": 1},
        _w(white=3, black=3, grey=3, navy=2, ecru=1, pink=1, forest_green=1, burgundy=1, sky_blue=1, mustard=1,
           denim_blue=1, charcoal=1),
        ("PM", "AO", "KZ", "BW", "NV"), 14, tags=("t-shirt",),
        finishes={"enzyme washed": 0.15, "garment dyed": 0.15, "anti-pilling": 0.05, "printed": 0.1},
        extra_tags={"basics": 0.4, "tees": 0.2}, price=(5, 16)),
    "rib": Archetype(
        "Knit", {"1 x 1 rib": 3, "2 x 2 rib": 2, "4 x 2 rib": 1},
        ((3, (("cotton", 95), ("elastane", 5))), (2, (("merino wool", 100),)), (1, (("modal", 95), ("spandex", 5))),
         (1, (("organic cotton", 97), ("elastane", 3))), (1, C100)),
        (180, 300), {90: 1, 110: 1, 130: 1, 160: 1}, {"rib": 3, "ribbed knit": 1},
        _w(black=2, grey=2, ecru=2, charcoal=1, navy=1, camel=1, burgundy=1, white=1, olive=1),
        ("PM", "NV", "KZ"), 7, tags=("cuffs",), extra_tags={"basics": 0.3}, price=(6, 18),
        structure_nouns={"1 x 1 rib": {"rib": 2, "1x1 rib": 1, "ribbed knit": 1}, "2 x 2 rib": {"2x2 rib": 1, "rib": 1}}),
    "interlock": Archetype(
        "Knit", {"Interlock": 1}, ((3, C100), (1, (("cotton", 95), ("elastane", 5))), (1, (("organic cotton", 100),))),
        (180, 260), {160: 1, 170: 1, 180: 1}, {"interlock": 1},
        _w(white=2, navy=2, grey=1, black=1, pink=1, sky_blue=1), ("PM", "KZ"), 4,
        extra_tags={"babywear": 0.4, "basics": 0.3}, price=(6, 14)),
    "pique": Archetype(
        "Knit", {"Pique": 1}, ((3, C100), (1, (("polyester", 50), ("cotton", 50))), (1, (("organic cotton", 100),))),
        (180, 240), {160: 1, 170: 1, 180: 1}, {"piqué": 2, "polo piqué": 1},
        _w(white=2, navy=2, forest_green=1, red=1, royal_blue=1, black=1, sky_blue=1), ("PM", "AO"), 4,
        tags=("polo",), price=(6, 13)),
    "french terry": Archetype(
        "Knit", {"French terry": 1},
        ((3, C100), (2, (("organic cotton", 100),)), (1, (("cotton", 80), ("polyester", 20))),
         (1, (("recycled cotton", 50), ("recycled polyester", 50)))),
        (240, 360), {160: 1, 175: 1, 180: 1}, {"french terry": 2, "loopback french terry": 1},
        _w(grey=3, ecru=1, navy=1, black=1, olive=1, pink=1, charcoal=1), ("PM", "BW", "CL"), 5,
        tags=("sweatshirt",), extra_tags={"loungewear": 0.4}, price=(7, 15)),
    "fleece": Archetype(
        "Knit", {"Fleece": 3, "Polarfleece": 2},
        ((2, (("cotton", 80), ("polyester", 20))), (2, (("polyester", 100),)), (2, (("recycled polyester", 100),)),
         (1, (("organic cotton", 85), ("recycled polyester", 15)))),
        (250, 380), {175: 1, 180: 2, 185: 1}, {"fleece": 1},
        _w(grey=2, black=2, navy=1, forest_green=1, ecru=1, orange=1, charcoal=1, burgundy=1), ("BW", "CL", "VT"), 6,
        finishes={"brushed": 0.6, "anti-pilling": 0.4}, extra_tags={"sweatshirt": 0.3, "outdoor": 0.3},
        price=(6, 14)),
    "terry": Archetype(
        "Knit", {"Terry loop": 1}, ((3, C100), (1, (("organic cotton", 100),))),
        (300, 500), {150: 1, 160: 1, 180: 1}, {"terry towelling": 1, "towelling": 1, "loop terry": 1},
        _w(white=2, ecru=1, sky_blue=1, pink=1, yellow=1, teal=1), ("PM", "AO"), 3,
        tags=("towelling",), extra_tags={"beachwear": 0.4}, price=(6, 12)),
    "active": Archetype(
        "Knit", {"Mesh": 2, "Tricot": 2, "Spacer": 1, "Raschel": 1},
        ((2, (("polyamide", 80), ("elastane", 20))), (2, (("nylon", 78), ("spandex", 22))),
         (1, (("recycled polyamide", 80), ("Lycra", 20))), (2, (("polyester", 100),)),
         (1, (("recycled polyester", 88), ("elastane", 12)))),
        (100, 320), {145: 1, 150: 1, 155: 1, 160: 1}, {"power mesh": 1},
        _w(black=3, royal_blue=2, red=1, teal=1, white=1, navy=1, orange=1, pink=1, purple=1), ("VT", "CL", "KZ"), 6,
        tags=("activewear",), extra_tags={"swimwear": 0.3}, price=(8, 22),
        structure_nouns={"Mesh": {"sports mesh": 1, "power mesh": 1}, "Tricot": {"swim tricot": 1, "tricot": 1},
                         "Spacer": {"spacer": 1, "3D spacer": 1}}),
    "velour": Archetype(
        "Knit", {"Velour": 1}, ((1, (("cotton", 80), ("polyester", 20))),), (250, 320), {150: 1, 160: 1},
        {"velour": 1}, _w(burgundy=1, navy=1, forest_green=1, purple=1, black=1), ("AO", "PM"), 2,
        extra_tags={"loungewear": 0.5}, price=(8, 16)),
    "waffle": Archetype(
        "Knit", {"Waffle": 1}, ((2, C100), (1, (("organic cotton", 100),))), (200, 280), {160: 1, 170: 1},
        {"waffle knit": 1}, _w(ecru=1, white=1, grey=1, olive=1, camel=1), ("PM", "KZ"), 2,
        extra_tags={"loungewear": 0.5}, price=(7, 14)),
    "corduroy": Archetype(
        "Woven", {"other": 1}, ((3, C100), (1, (("cotton", 98), ("elastane", 2)))),
        (250, 380), {142: 1, 145: 1, 150: 1}, {"corduroy": 2, "8-wale corduroy": 1, "needlecord": 1},
        _w(camel=2, brown=2, olive=2, burgundy=1, mustard=1, navy=1, ecru=1), ("HC", "LS"), 4,
        tags=("corduroy",), finishes={"garment dyed": 0.2, "peached": 0.1}, extra_tags={"trousers": 0.3},
        price=(9, 18)),
    "jacquard": Archetype(
        "Woven", {"Jacquard": 3, "Dobby": 2},
        ((2, (("polyester", 100),)), (1, (("silk", 100),)), (2, C100), (1, (("viscose", 60), ("polyester", 40)))),
        (150, 350), {140: 1, 145: 1, 150: 1}, {"jacquard": 1},
        _w(burgundy=1, navy=1, black=1, ecru=1, teal=1, purple=1, mustard=1, sky_blue=1), ("MV", "SZ", "TA"), 4,
        finishes={"yarn dyed": 0.5}, extra_tags={"upholstery": 0.3, "eveningwear": 0.2}, price=(12, 40),
        structure_nouns={"Dobby": {"dobby": 1, "dobby shirting": 1}}),
}

#: Words that name a collection (each article has one); none is a colour, fibre or fabric word.
COLLECTIONS = (
    "Calder", "Bexley", "Sorrel", "Brisa", "Tamsin", "Orwell", "Lyndon", "Corrie", "Ferndale", "Wexford", "Halden",
    "Marisol", "Arvo", "Tilda", "Quill", "Ashby", "Fenwick", "Lorne", "Mireille", "Oakhurst", "Pemberly",
    "Rosslyn", "Selby", "Thorne", "Umbra", "Verity", "Winslow", "Yarrow", "Zephyr", "Aldous", "Bellamy", "Carys",
    "Dunmore", "Elowen", "Faro", "Gethin", "Hollis", "Ines", "Juniper", "Kirra", "Larkin", "Mabry", "Nerissa",
    "Odile", "Perrin", "Quenby", "Rialto", "Sutton", "Tavi", "Ulla", "Vesna", "Wren", "Xanthe", "Yvaine", "Zora",
    "Amaro", "Brecon", "Cleo", "Daria", "Esme", "Fabian", "Greer", "Hartley", "Isolde", "Jarrah", "Keswick",
    "Lisette", "Marlo", "Niamh", "Oriel", "Paloma", "Ravel", "Seren", "Tobin", "Ursa", "Valen", "Wilder",
    "Ysolde", "Zennor", "Albury", "Bodmin", "Cranley", "Delphine", "Eskdale", "Florin", "Gideon", "Honora",
    "Ingram", "Jessamy", "Kelda", "Lunan", "Morwen", "Norbury", "Ottoline", "Penrose", "Quinta", "Rydal",
)

# --------------------------------------------------------------------------- ground truth


@dataclass(frozen=True)
class Colour:
    """One dominant colour: the word a person uses for it, its sRGB code and its share of the swatch."""

    word: str
    hex: str
    weight: float

    @property
    def group(self) -> str:
        return COLOUR_GROUP[self.word]


COTTONS = ("Cotton", "Organic cotton", "Recycled cotton")
ELASTANES = ("Elastane", "Spandex", "Lycra")
POLYAMIDES = ("Polyamide", "Nylon", "Recycled polyamide")
WOOLS = ("Wool", "Virgin wool")
TWILLS = ("Twill", "Twill - left hand (S)", "Twill - right hand (Z)")
RIBS = ("1 x 1 rib", "2 x 2 rib", "4 x 2 rib")
FLEECES = ("Fleece", "Polarfleece")


@dataclass
class CorpusSample:
    """One sample and what a person knows about it (the ground truth queries are judged against)."""

    key: int  # position in the corpus
    archetype: str  # the kind of fabric: denim, chambray, poplin, wool, jersey ...
    name: str
    article_number: str
    supplier: str
    origin: str  # ISO 3166 alpha-2
    construction: str
    structure: str
    fibres: tuple[tuple[str, float], ...]  # canonical fibre names and percents
    weight_gsm: float
    width_cm: float
    colours: tuple[Colour, ...]  # largest first
    colour_names: tuple[str, ...]
    tags: tuple[str, ...]
    finishes: tuple[str, ...]
    certifications: tuple[str, ...]
    description: str | None
    metadata: dict[str, Any]  # exactly what was written
    collection: str = ""
    hero: bool = False  # hand-written (name and ranking queries use these)
    id: str = ""  # set when written to a catalogue

    # -- fibres
    def share(self, *fibres: str) -> float:
        """Percent of the listed (canonical) fibres together."""
        return float(sum(p for f, p in self.fibres if f in fibres))

    def has(self, *fibres: str) -> bool:
        return self.share(*fibres) > 0

    @property
    def fibre_names(self) -> tuple[str, ...]:
        return tuple(f for f, _ in self.fibres)

    @property
    def cotton_share(self) -> float:
        """Cotton of any kind (organic and recycled cotton are cotton to a person)."""
        return self.share(*COTTONS)

    @property
    def elastane_share(self) -> float:
        return self.share(*ELASTANES)

    @property
    def has_elastane(self) -> bool:
        """Elastane, spandex or Lycra: one fibre under three names."""
        return self.elastane_share > 0

    @property
    def polyamide_share(self) -> float:
        return self.share(*POLYAMIDES)

    @property
    def wool_share(self) -> float:
        return self.share(*WOOLS)

    # -- kind
    @property
    def is_denim(self) -> bool:
        return self.archetype == "denim"

    @property
    def is_knit(self) -> bool:
        return self.construction == "Knit"

    @property
    def is_jersey(self) -> bool:
        return self.structure == "Single jersey"

    @property
    def is_twill(self) -> bool:
        return self.structure in TWILLS

    @property
    def is_merino(self) -> bool:
        return "merino" in self.metadata.get("fibres", "").lower()

    @property
    def is_stretch(self) -> bool:
        return self.has_elastane

    # -- colour
    @property
    def colour(self) -> Colour:
        return self.colours[0]

    @property
    def colour_word(self) -> str:
        """The word a person uses for the main colour ("navy", "denim blue")."""
        return self.colours[0].word

    @property
    def colour_group(self) -> str:
        """The family of the main colour as a person files it (``blue`` for sky, royal and denim blue)."""
        return self.colours[0].group

    @property
    def colour_words(self) -> tuple[str, ...]:
        return tuple(c.word for c in self.colours)

    @property
    def is_blueish(self) -> bool:
        """Main colour blue, navy or indigo."""
        return self.colour_group in BLUE_GROUPS

    def colour_grade(self, exact: Sequence[str], near: Sequence[str] = ()) -> int:
        """2 when the main colour is one of ``exact``; 1 when it is one of ``near`` or a further colour is either."""
        if self.colour_word in exact:
            return 2
        if self.colour_word in near or any(c.word in exact or c.word in near for c in self.colours[1:]):
            return 1
        return 0


# --------------------------------------------------------------------------- generation


def _pick(rng: np.random.Generator, weights: Mapping[Any, float]) -> Any:
    keys = list(weights)
    p = np.asarray([weights[k] for k in keys], float)
    return keys[int(rng.choice(len(keys), p=p / p.sum()))]


def _pick_blend(rng: np.random.Generator, blends: Sequence[tuple[float, tuple[tuple[str, float], ...]]]):
    p = np.asarray([w for w, _ in blends], float)
    return blends[int(rng.choice(len(blends), p=p / p.sum()))][1]


def _fibre_text(rng: np.random.Generator, blend: tuple[tuple[str, float], ...]) -> str:
    """Composition as a label reads: "cotton 98%, elastane 2%", "98% cotton / 2% elastane", "100% linen"."""
    if len(blend) == 1:
        spelling = blend[0][0]
        return spelling if rng.random() < 0.3 else f"100% {spelling}"
    if rng.random() < 0.5:
        return ", ".join(f"{s} {p:g}%" for s, p in blend)
    return " / ".join(f"{p:g}% {s}" for s, p in blend)


def _canonical(blend: tuple[tuple[str, float], ...]) -> tuple[tuple[str, float], ...]:
    return tuple((vocab.FIBRE.canonical(s), float(p)) for s, p in blend)


def _fibre_word(blend: tuple[tuple[str, float], ...]) -> str:
    """The main fibre as a name says it ("merino", "organic cotton", "viscose")."""
    spelling = blend[0][0].lower()
    return {"merino wool": "merino wool", "virgin wool": "wool", "lycra": "stretch"}.get(spelling, spelling)


def _colours(rng: np.random.Generator, weights: Mapping[str, float]) -> tuple[Colour, ...]:
    count = int(rng.choice(3, p=[0.68, 0.25, 0.07])) + 1
    words = [_pick(rng, weights)]
    while len(words) < count:
        extra = _pick(rng, {**weights, "white": weights.get("white", 0) + 1.5, "ecru": weights.get("ecru", 0) + 1})
        if extra not in words:
            words.append(extra)
        elif rng.random() < 0.3:
            break
    shares = {1: [1.0], 2: [0.7, 0.3], 3: [0.6, 0.25, 0.15]}[len(words)]
    jitter = rng.uniform(-0.05, 0.05)
    if len(words) > 1:
        shares = [shares[0] + jitter, shares[1] - jitter, *shares[2:]]
    return tuple(Colour(w, "#" + PALETTE[w][int(rng.integers(len(PALETTE[w])))], round(float(s), 3))
                 for w, s in zip(words, shares, strict=True))


def _colour_names(rng: np.random.Generator, colours: tuple[Colour, ...]) -> tuple[str, ...]:
    """The supplier's colour names: plain (50 %), fanciful (30 %) or none (20 %)."""
    roll = rng.random()
    if roll < 0.5:
        return tuple(c.word.capitalize() for c in colours)
    if roll < 0.8:
        fancy = FANCY_NAMES[colours[0].word]
        return (fancy[int(rng.integers(len(fancy)))], *(c.word.capitalize() for c in colours[1:]))
    return ()


def _said(word: str, kind: str) -> str:
    """A colour word as a name or description says it (a mill calls a denim-blue denim "mid blue")."""
    return "mid blue" if kind == "denim" and word == "denim blue" else word


def _description(rng: np.random.Generator, kind: str, noun: str, structure: str, blend, colour: Colour,
                 finishes: tuple[str, ...], weight_text: str, stretch: bool) -> str | None:
    """About half the samples have a description, in a mill's words (only true things about the sample)."""
    if rng.random() < 0.45:
        return None
    colour_part = f" in {_said(colour.word, kind)}" if rng.random() < 0.5 else ""
    finish_part = f", {finishes[0]}" if finishes else ""
    stretch_part = " with comfort stretch" if stretch and rng.random() < 0.6 else ""
    templates = {
        "denim": f"{weight_text} {'right-hand' if 'Z' in structure else 'left-hand' if 'S' in structure else ''} "
                 f"twill denim{colour_part}{stretch_part}{finish_part}.",
        "chambray": f"Yarn-dyed chambray for shirts and dresses{colour_part}.",
        "poplin": f"Crisp, fine poplin for shirting{colour_part}{finish_part}.",
        "oxford": f"Classic basket-look oxford for button-down shirts{colour_part}.",
        "twill": f"Sturdy {noun} for trousers and jackets{colour_part}{stretch_part}{finish_part}.",
        "wool": f"A {noun} cloth for jackets and trousers{colour_part}{finish_part}.",
        "linen": f"Airy {noun} with a natural slub{colour_part}{finish_part}.",
        "canvas": f"Dense {noun} for bags and aprons{colour_part}{finish_part}.",
        "satin": f"Lustrous {noun} with a fluid drape{colour_part}{stretch_part}.",
        "technical": f"Light, windproof {noun} for outerwear{colour_part}{finish_part}.",
        "viscose": f"Fluid {noun} with a soft hand, for dresses{colour_part}{finish_part}.",
        "jersey": f"Soft {noun} for t-shirts{colour_part}{stretch_part}{finish_part}.",
        "rib": f"Resilient {noun} for cuffs, collars and fitted tops{colour_part}.",
        "interlock": f"Smooth, stable interlock{colour_part}.",
        "pique": f"Textured piqué for polo shirts{colour_part}.",
        "french terry": f"Loopback {noun} for sweatshirts{colour_part}{finish_part}.",
        "fleece": f"Warm {noun} with a soft brushed face{colour_part}."
                  if "brushed" in finishes else f"Warm, light {noun}{colour_part}.",
        "terry": f"Absorbent {noun} for robes and beachwear{colour_part}.",
        "active": f"Breathable {noun} for sportswear{colour_part}{stretch_part}.",
        "velour": f"Plush velour{colour_part}.",
        "waffle": f"Honeycomb waffle knit{colour_part}.",
        "corduroy": f"Cotton {noun} with a soft pile{colour_part}{stretch_part}{finish_part}.",
        "jacquard": f"Woven-in pattern {noun}{colour_part}.",
    }
    return " ".join(templates[kind].replace(" .", ".").replace(" ,", ",").split())


def _articles(rng: np.random.Generator) -> Iterator[dict[str, Any]]:
    """Article drafts: everything an article's colourways share."""
    used_numbers: set[str] = set()
    used_names: set[str] = set()
    collections = list(COLLECTIONS)
    for kind, arche in ARCHETYPES.items():
        for _ in range(arche.articles):
            supplier = SUPPLIERS[arche.suppliers[int(rng.integers(len(arche.suppliers)))]]
            while True:
                number = f"{supplier.prefix}{supplier.separator}{int(rng.integers(1000, 9999))}"
                if number not in used_numbers and number != "DW-4012":
                    used_numbers.add(number)
                    break
            structure = _pick(rng, arche.structures)
            blend = _pick_blend(rng, arche.blends)
            if structure == "Polarfleece" and blend[0][0] != "polyester":  # polar fleece is polyester
                blend = (("recycled polyester" if "recycled" in str(blend) else "polyester", 100),)
            noun = _pick(rng, arche.structure_nouns.get(structure, arche.nouns))
            canonical = _canonical(blend)
            stretch = any(f in ELASTANES for f, _ in canonical)
            finishes = tuple(f for f, p in arche.finishes.items() if rng.random() < p)
            if kind == "fleece":  # a brushed-back fleece is brushed; a polar fleece is brushed on both sides
                noun = "polar fleece" if structure == "Polarfleece" else "brushed-back fleece"
                finishes = tuple(dict.fromkeys(("brushed", *finishes)))
            selvedge = kind == "denim" and rng.random() < 0.3
            low, high = arche.gsm
            if arche.ounces:
                ounces = round(float(rng.uniform(low, high)) * 2) / 2
                if stretch:
                    ounces = min(ounces, 11.5)
                weight_gsm, weight_text = ounces * OZ, f"{ounces:g} oz"
            else:
                weight_gsm = float(round(rng.uniform(low, high)))
                if kind == "satin" and canonical[0][0] == "Silk":
                    weight_gsm = float(round(rng.uniform(60, 110)))
                weight_text = f"{weight_gsm:g} g/m²"
            width = 80.0 if selvedge else float(_pick(rng, arche.widths))
            tags = list(arche.tags)
            tags += [t for t, p in arche.extra_tags.items() if rng.random() < p and t not in tags]
            if stretch and rng.random() < 0.6:
                tags.append("stretch")
            if selvedge:
                tags.append("selvedge")
            if any(f == "Organic cotton" for f, _ in canonical) and rng.random() < 0.6:
                tags.append("organic")
            if any(f.startswith("Recycled") for f, _ in canonical) and rng.random() < 0.7:
                tags.append("recycled")
            tags += [t for t, p in (("ss25", 0.2), ("aw25", 0.2), ("core", 0.15), ("bestseller", 0.08))
                     if rng.random() < p]
            certifications = []
            if any(f == "Organic cotton" for f, _ in canonical):
                certifications.append("GOTS" if rng.random() < 0.7 else "OCS")
            if any(f.startswith("Recycled") for f, _ in canonical) and rng.random() < 0.8:
                certifications.append("GRS" if rng.random() < 0.75 else "RCS")
            if any(f in WOOLS for f, _ in canonical) and rng.random() < 0.4:
                certifications.append("RWS")
            if kind in ("technical", "active") and rng.random() < 0.4:
                certifications.append("bluesign")
            if canonical[0][0] == "Cotton" and rng.random() < 0.15:
                certifications.append("Better Cotton")
            roll = rng.random()
            if roll < 0.35:
                certifications.append("OEKO-TEX Standard 100")
            elif roll < 0.4:
                certifications.append("OEKO-TEX Made in Green")
            # The name: collection, then (some of) finish, stretch, fibre, and the noun.
            parts_before: list[str] = []
            if finishes and finishes[0] in ("brushed", "stone washed", "enzyme washed", "peached", "waxed") \
                    and rng.random() < 0.6 and kind != "fleece":
                parts_before.append(finishes[0].replace("enzyme washed", "washed"))
            if stretch and rng.random() < 0.5 and "stretch" not in noun:
                parts_before.append("stretch")
            if selvedge:
                parts_before.append("selvedge")
            fibre_word = _fibre_word(blend)
            fibre_part = ""
            if kind not in ("denim", "corduroy", "fleece", "terry") and fibre_word not in noun and fibre_word != "stretch" \
                    and (rng.random() < 0.6 or fibre_word == "merino wool"):  # merino is a selling point: named
                fibre_part = fibre_word
            for _ in range(200):
                collection = collections[int(rng.integers(len(collections)))]
                name_head = " ".join([collection, *parts_before])
                key_words = " ".join([name_head, fibre_part, noun]).lower()
                if key_words not in used_names:
                    used_names.add(key_words)
                    break
            yield {
                "kind": kind, "arche": arche, "supplier": supplier, "number": number, "structure": structure,
                "blend": blend, "canonical": canonical, "noun": noun, "stretch": stretch, "finishes": finishes,
                "weight_gsm": weight_gsm, "weight_text": weight_text, "width": width, "tags": tuple(dict.fromkeys(tags)),
                "certifications": tuple(certifications), "collection": collection, "name_head": name_head,
                "fibre_part": fibre_part,
                "fibres_text": _fibre_text(rng, blend),
                "colour_in_name": rng.random() < 0.5,
                "price": round(float(rng.uniform(*arche.price)), 2),
                "availability": _pick(rng, {"in stock": 6, "made to order": 3, "sample only": 1, "discontinued": 0.5}),
                "minimum_order": float(_pick(rng, {50: 2, 100: 3, 300: 2, 500: 1, 1000: 1})),
                "lead_time": float(_pick(rng, {7: 2, 14: 3, 21: 2, 42: 2, 60: 1})),
            }


def _sample(rng: np.random.Generator, key: int, draft: dict[str, Any], colours: tuple[Colour, ...]) -> CorpusSample:
    kind, arche = draft["kind"], draft["arche"]
    colour_names = _colour_names(rng, colours)
    word = colours[0].word
    name_colour = draft["colour_in_name"] and not (word == "denim blue" and kind != "denim")
    name = " ".join([draft["name_head"], *([_said(word, kind)] if name_colour else []),
                     *([draft["fibre_part"]] if draft["fibre_part"] else []), draft["noun"]])
    description = _description(rng, kind, draft["noun"], draft["structure"], draft["blend"], colours[0],
                               draft["finishes"], draft["weight_text"], draft["stretch"])
    supplier: Supplier = draft["supplier"]
    metadata: dict[str, Any] = {
        "name": name,
        "article_number": draft["number"],
        "construction": arche.construction,
        "structure": draft["structure"],
        "fibres": draft["fibres_text"],
        "weight": draft["weight_text"] if arche.ounces else draft["weight_gsm"],
        "width": f"{draft['width']:g} cm" if rng.random() < 0.5 else draft["width"],
        "supplier": supplier.name,
        "tags": list(draft["tags"]),
        "origin": supplier.country,
        "availability": draft["availability"],
        "price": f"{draft['price']:.2f} {supplier.currency}",
        "minimum_order": draft["minimum_order"],
        "lead_time": draft["lead_time"],
    }
    if description:
        metadata["description"] = description
    if colour_names:
        metadata["colour"] = list(colour_names)
    if draft["finishes"]:
        metadata["finish"] = list(draft["finishes"])
    if draft["certifications"]:
        metadata["certifications"] = list(draft["certifications"])
    return CorpusSample(
        key=key, archetype=kind, name=name, article_number=draft["number"], supplier=supplier.name,
        origin=supplier.country, construction=arche.construction, structure=draft["structure"],
        fibres=draft["canonical"], weight_gsm=float(draft["weight_gsm"]), width_cm=float(draft["width"]),
        colours=colours, colour_names=colour_names, tags=draft["tags"], finishes=draft["finishes"],
        certifications=draft["certifications"], description=description, metadata=metadata,
        collection=draft["collection"])


# --------------------------------------------------------------------------- hand-written samples

#: Names of the hand-written samples that name and ranking queries look for.
ALVENA = "Alvena brushed indigo denim"
ALVENA_BLACK = "Alvena brushed black denim"
ALVENA_ARTICLE = "DW-4012"
HARBOUR = "Harbour canvas"
NORDVIK_RIB = "Nordvik merino rib"
SABLE = "Sable silk charmeuse"
KESTREL = "Kestrel stretch cotton sateen"

_HEROES: tuple[tuple[str, dict[str, Any], tuple[tuple[str, str, float], ...]], ...] = (
    ("denim", {"name": ALVENA, "article_number": ALVENA_ARTICLE, "construction": "Woven",
               "structure": "Twill - right hand (Z)", "fibres": "cotton 98%, elastane 2%", "weight": "12.5 oz",
               "width": "150 cm", "supplier": "Denim Works", "origin": "JP", "colour": ["Indigo"],
               "finish": ["brushed", "sanforised"], "tags": ["denim", "stretch"],
               "description": "Right-hand twill brushed on the back for a soft hand.", "price": "14.80 USD",
               "availability": "in stock"},
     (("indigo", "#2b3a67", 1.0),)),
    ("denim", {"name": ALVENA_BLACK, "article_number": ALVENA_ARTICLE, "construction": "Woven",
               "structure": "Twill - right hand (Z)", "fibres": "cotton 98%, elastane 2%", "weight": "12.5 oz",
               "width": "150 cm", "supplier": "Denim Works", "origin": "JP", "colour": ["Black"],
               "finish": ["brushed", "sanforised"], "tags": ["denim", "stretch"], "price": "14.80 USD",
               "availability": "in stock"},
     (("black", "#1a1a1a", 1.0),)),
    ("canvas", {"name": HARBOUR, "article_number": "HC-0101", "construction": "Woven", "structure": "Canvas",
                "fibres": "100% cotton", "weight": 420, "width": 150, "supplier": "Hollins & Co", "origin": "GB",
                "colour": ["Natural"], "finish": ["waxed"], "tags": ["bags", "workwear"],
                "description": "Heavy waxed canvas for bags and aprons.", "price": "16.00 GBP",
                "availability": "made to order"},
     (("ecru", "#efe8d8", 1.0),)),
    ("twill", {"name": "Quayside cotton drill", "article_number": "HC-0102", "construction": "Woven",
               "structure": "Twill", "fibres": "100% cotton", "weight": 290, "width": 150, "supplier": "Hollins & Co",
               "origin": "GB", "colour": ["Moss"], "tags": ["workwear"],
               "description": "Workwear drill in the spirit of harbour jackets.", "price": "9.50 GBP"},
     (("olive", "#5f6136", 1.0),)),
    ("technical", {"name": "Rigger ripstop", "article_number": "VT-0103", "construction": "Woven",
                   "structure": "Ripstop", "fibres": "100% nylon", "weight": 60, "width": 150,
                   "supplier": "Vento Technical Fabrics", "origin": "TW", "colour": ["Tangerine"],
                   "finish": ["water repellent"], "tags": ["outdoor", "technical"],
                   "description": "Light ripstop for harbour and sailing wear.", "price": "8.20 USD"},
     (("orange", "#e07a2f", 1.0),)),
    ("jersey", {"name": "Pier stripe jersey", "article_number": "PM-0104", "construction": "Knit",
                "structure": "Single jersey", "fibres": "100% cotton", "weight": 180, "width": 180,
                "supplier": "Porto Malhas", "origin": "PT", "colour": ["Navy", "White"], "tags": ["t-shirt"],
                "description": "Breton stripe, named for the harbour at Saint-Malo.", "price": "7.10 EUR"},
     (("navy", "#1f2a44", 0.6), ("white", "#f7f7f5", 0.4))),
    ("rib", {"name": NORDVIK_RIB, "article_number": "NV 0007", "construction": "Knit", "structure": "1 x 1 rib",
             "fibres": "100% merino wool", "weight": 260, "width": 140, "supplier": "Nordvik Ullvare", "origin": "NO",
             "colour": ["Graphite"], "certifications": ["RWS"], "tags": ["cuffs"], "price": "24.00 EUR"},
     (("charcoal", "#45474a", 1.0),)),
    ("satin", {"name": SABLE, "article_number": "SZ-0108", "construction": "Woven", "structure": "Satin",
               "fibres": "100% silk", "weight": 90, "width": 114, "supplier": "Suzhou Silkroad Textiles",
               "origin": "CN", "colour": ["Jet"], "tags": ["eveningwear"],
               "description": "Liquid silk charmeuse with a high lustre face.", "price": "38.00 USD"},
     (("black", "#111111", 1.0),)),
    ("satin", {"name": KESTREL, "article_number": "TA.0109", "construction": "Woven", "structure": "Satin",
               "fibres": "97% cotton / 3% elastane", "weight": 140, "width": 145, "supplier": "Tessitura Ambrosi",
               "origin": "IT", "colour": ["Sand"], "finish": ["peached"], "tags": ["stretch", "trousers"],
               "price": "11.40 EUR"},
     (("beige", "#d2bf9c", 1.0),)),
)


def _hero(key: int, kind: str, metadata: dict[str, Any], colours: tuple[tuple[str, str, float], ...]) -> CorpusSample:
    from selvedge.catalogue.metadata import normalise_metadata

    fields = normalise_metadata(metadata)
    return CorpusSample(
        key=key, archetype=kind,
        name=metadata["name"], article_number=metadata["article_number"], supplier=metadata["supplier"],
        origin=metadata["origin"], construction=metadata["construction"], structure=metadata["structure"],
        fibres=tuple((f["fibre"], float(f["percent"])) for f in fields["fibres"]),
        weight_gsm=float(fields["weight_gsm"]), width_cm=float(fields["width_cm"]),
        colours=tuple(Colour(w, h, s) for w, h, s in colours), colour_names=tuple(metadata.get("colour", ())),
        tags=tuple(metadata.get("tags", ())), finishes=tuple(metadata.get("finish", ())),
        certifications=tuple(metadata.get("certifications", ())), description=metadata.get("description"),
        metadata=dict(metadata), collection=metadata["name"].split()[0], hero=True)


def generate(seed: int = SEED) -> list[CorpusSample]:
    """The corpus: hand-written samples first, then the generated articles' colourways (no ids yet)."""
    rng = np.random.default_rng(seed)
    samples = [_hero(k, kind, metadata, colours) for k, (kind, metadata, colours) in enumerate(_HEROES)]
    for draft in _articles(rng):
        colourways = int(rng.choice(3, p=[0.5, 0.35, 0.15])) + 1
        seen: set[str] = set()
        for _ in range(colourways):
            colours = _colours(rng, draft["arche"].colours)
            if colours[0].word in seen:  # colourways of one article differ in main colour
                continue
            seen.add(colours[0].word)
            samples.append(_sample(rng, len(samples), draft, colours))
    return samples


# --------------------------------------------------------------------------- writing a catalogue

#: Created-at of the first sample; each next one is a minute later (so newest-first order is fixed).
CREATED = datetime(2025, 1, 6, 9, 0, tzinfo=timezone.utc)


def build_catalogue(folder: Path, *, seed: int = SEED, url: str | None = None):
    """Write the corpus to a new catalogue at ``folder`` in one transaction.

    Returns
    -------
    (Catalogue, list[CorpusSample])
        The open catalogue (close it when done) and the samples, their ``id`` set.  ``url`` is its database
        (default SQLite in ``folder``).
    """
    from selvedge.catalogue.seeding import add_metadata_sample
    from selvedge.catalogue.store import open_catalogue

    samples = generate(seed)
    catalogue = open_catalogue(Path(folder), url=url)
    try:
        with catalogue.session() as session:
            for sample in samples:
                sample.id = add_metadata_sample(
                    session, sample.metadata, colours=[c.hex for c in sample.colours],
                    created_at=CREATED + timedelta(minutes=sample.key))
            session.commit()
    except BaseException:
        catalogue.close()
        raise
    return catalogue, samples


def summary(samples: Sequence[CorpusSample]) -> dict[str, Any]:
    """Counts that show the corpus's variety (for the results and the tests)."""
    def counts(values) -> dict[str, int]:
        out: dict[str, int] = {}
        for v in values:
            out[v] = out.get(v, 0) + 1
        return dict(sorted(out.items(), key=lambda kv: (-kv[1], kv[0])))

    return {
        "samples": len(samples),
        "articles": len({s.article_number for s in samples}),
        "archetypes": counts(s.archetype for s in samples),
        "structures": counts(s.structure for s in samples),
        "colour_words": counts(s.colour_word for s in samples),
        "suppliers": counts(s.supplier for s in samples),
        "fibres": counts(f for s in samples for f in s.fibre_names),
        "with_description": sum(1 for s in samples if s.description),
        "with_colour_names": sum(1 for s in samples if s.colour_names),
        "multicolour": sum(1 for s in samples if len(s.colours) > 1),
    }
