"""Controlled vocabularies for construction, structure and fibre, shared with U3M.

The values are the enumerations of the Unified 3D Material (U3M 1.1) schema
(``material_type.type``, ``construction.type`` and ``composition_part.type``),
so an export maps each field one to one.  Input is matched case-insensitively
and through a few common aliases (``jersey`` is ``Single jersey``).
"""

from __future__ import annotations

from selvedge.errors import InputError

#: U3M ``material_type.type``: what Selvedge calls the sample's construction.
CONSTRUCTIONS: tuple[str, ...] = (
    "unknown", "other", "Artwork", "Elastics", "Knit", "Leather", "Metal", "Seam", "Wood", "Woven",
)

#: U3M ``construction.type``: the sample's structure (weave or knit pattern).
STRUCTURES: tuple[str, ...] = (
    "unknown", "other", "1 x 1 flatknit", "1 x 1 rib", "2 x 2 rib", "4 x 2 rib", "Canvas", "Dobby",
    "Doubleknit", "Doubleweave", "Engineered", "Fleece", "French terry", "Interlock", "Jacquard", "Mesh",
    "Oxford", "Pique", "Plain weave", "Polarfleece", "Poplin", "Raschel", "Ripstop", "Satin",
    "Single jersey", "Spacer", "TafFeta", "Terry loop", "Towel", "Tricot", "Twill - left hand (S)",
    "Twill - right hand (Z)", "Twill", "Velour", "Waffle",
)

#: U3M ``composition_part.type``: fibres.
FIBRES: tuple[str, ...] = (
    "unknown", "other", "Abaca", "Acetate", "Acrylic", "Alfa", "Alginate", "Alpaca", "Aluminium", "Angora",
    "Aramid", "Beaver", "Camelhair", "Cashmere", "Cotton", "Cupro", "Elastane", "Guanaco", "Hardware",
    "Hemp", "Jute", "Linen", "Llama", "Lycra", "Lyocell", "Meril", "Metallic Fibre", "Metallised Polyester",
    "Micropolypch", "Modacrylic", "Modal Cotton", "Modal", "Mohair", "Neoprene", "Nylon", "Organic cotton",
    "Polyacryl", "Polyamid", "Polyester", "Polyethylene", "Polypropylen", "Polytaslan", "Ramie", "Rayon",
    "Recycled Cotton", "Recycled Polyamide", "Recycled Polyester", "Silk", "Spandex", "Tactel", "Triacetate",
    "Vicugna", "Vinyl", "Virgin Wool", "Wild Silk", "Wool", "Yack",
)

_ALIASES = {
    "construction": {"knitted": "Knit", "knitwear": "Knit", "woven fabric": "Woven", "weave": "Woven",
                     "nonwoven": "other", "non-woven": "other", "lace": "other", "felt": "other"},
    "structure": {"jersey": "Single jersey", "single-jersey": "Single jersey", "rib": "1 x 1 rib",
                  "1x1 rib": "1 x 1 rib", "2x2 rib": "2 x 2 rib", "plain": "Plain weave", "tabby": "Plain weave",
                  "taffeta": "TafFeta", "twill s": "Twill - left hand (S)", "twill z": "Twill - right hand (Z)",
                  "basket": "other", "basketweave": "other", "terry": "Terry loop"},
    "fibre": {"elastane (spandex)": "Elastane", "polyamide": "Polyamid", "polypropylene": "Polypropylen",
              "viscose": "Rayon", "lycra": "Lycra", "merino": "Wool", "merino wool": "Wool",
              "virgin wool": "Virgin Wool", "cashmere wool": "Cashmere", "lambswool": "Wool",
              "polyester (recycled)": "Recycled Polyester", "recycled polyester": "Recycled Polyester"},
}
_TABLES = {"construction": CONSTRUCTIONS, "structure": STRUCTURES, "fibre": FIBRES}
_LOOKUP = {
    field: {value.lower(): value for value in values} | {k: v for k, v in _ALIASES[field].items()}
    for field, values in _TABLES.items()
}


def canonical(field: str, value: str) -> str:
    """The vocabulary's spelling of ``value`` for ``field`` (construction, structure, fibre).

    Raises
    ------
    InputError
        ``value`` is not in the vocabulary; the message lists what is.
    """
    table = _LOOKUP[field]
    key = " ".join(str(value).strip().lower().split())
    if key in table:
        return table[key]
    allowed = ", ".join(v for v in _TABLES[field] if v not in ("unknown",))
    raise InputError(f"{field} {value!r} is not in the U3M vocabulary; use one of: {allowed}")
