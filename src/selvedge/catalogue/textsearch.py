"""Full-text search with Tantivy: one in-memory index, the same on SQLite and PostgreSQL.

:meth:`TextIndex.build` indexes documents — (sample id, {field: text or list of
texts}) — into a Tantivy index held in memory, built per process from the
catalogue's rows like :class:`selvedge.catalogue.index.CatalogueIndex`.  Every
:class:`TextField` is indexed twice: *raw* (words lower-cased, diacritics
folded) and *stemmed* (the same, through Tantivy's English Snowball stemmer), so
an exact word can rank above a stemmed one.  Words are runs of letters and
digits (Tantivy's simple tokenizer: ``SV-00042`` is ``sv 00042``, ``1x1`` one
word), as :mod:`selvedge.catalogue.querytext` splits queries; it also supplies
the other spellings (``sv00042``, ``1 x 1``) as alternatives.

:meth:`TextIndex.search` runs an :class:`~selvedge.catalogue.querytext.AnalysedQuery`:
every group must match, any of its ways may.  Queries are built from Tantivy
query objects, never from its query-string parser, so nothing typed is syntax.

Ranking
-------
Each way a group can match in a field is a *clause* worth
``tier × field boost × (FLOOR + tf)``, where ``tf`` is BM25 with its IDF
divided out — the term-frequency and field-length part, 0 to 2.2 (1 for one
mention in a field of average length).  Tiers (:data:`TIERS`): exact word or
phrase and typed spellings ("navy *or* black", "sv00042") 1, stemmed 0.7,
synonym 0.5, colour neighbour 0.45, prefix 0.4, fuzzy 0.2 (prefix and fuzzy
count as ``tf = 1``).  :data:`FLOOR` (6) is large next to ``tf``, so within one
field an exact match always outscores a stemmed one and a stemmed one a
synonym; an exact match anywhere outscores a fuzzy one anywhere (up to a boost
ratio of 4.3); and a field boosted more than 1.37 times another (a name at 4
against a description at 1) outscores it for the same way of matching.  A
synonym in a name does outscore the word itself in a description (a sample
*named* "Polyamide mesh" is a better answer to ``nylon`` than one whose
description mentions nylon trims).  BM25 orders documents within a tier.  IDF
is left out on purpose: every result matches every group, so a word's rarity
says nothing about which result is better, while it would let a rare word in a
description outrank a common one in a name.  A group scores its best clause plus :data:`TIE_BREAKER` ×
its other matching clauses (a word in several fields counts a little more); a
document scores the sum over groups.  Equal scores are ordered by id.

Typos and prefixes
------------------
By default (``fuzzy="unknown"``, ``prefix="unknown"``) a word the index
contains (raw or stemmed, in any field, or through a typed spelling) is matched
as itself only; one it does not contain is taken as mistyped — one edit (a
transposition counts as one) for words of 5+ letters — and, if it is the last
thing typed, as unfinished (a prefix of 2+ characters).  So ``jersy`` finds
jersey and ``jers`` finds it while typing, but ``linen`` does not also bring
"lines" and ``red`` does not bring "reduced".  ``"always"`` and ``"never"``
change either.
"""

from __future__ import annotations

import math
from operator import attrgetter, itemgetter
import threading
import unicodedata
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from itertools import product
from typing import Literal

import numpy as np
import tantivy

from selvedge.catalogue.querytext import (
    EMPTY_VOCABULARY,
    FUZZY_MIN_LETTERS,
    AnalysedQuery,
    QueryVocabulary,
    TermGroup,
    analyse_query,
    words_of,
)

Policy = Literal["unknown", "always", "never"]

#: How a clause's way of matching weighs (see the module's Ranking).
TIERS = {"exact": 1.0, "stemmed": 0.7, "typed": 1.0, "synonym": 0.5, "colour": 0.45, "prefix": 0.4, "fuzzy": 0.2}
#: The constant part of a clause next to BM25's term-frequency part (0 to 2.2).
FLOOR = 6.0
#: Share of a group's other matching clauses added to its best one.
TIE_BREAKER = 0.1
#: Longest word indexed, in characters (longer runs are junk: hashes, URLs).
MAX_WORD_CHARS = 40
#: Shortest unfinished word matched as a prefix.
MIN_PREFIX_CHARS = 2
#: Candidate terms tried per unknown word, and combinations tried, when suggesting.
SUGGEST_CANDIDATES = 3
SUGGEST_COMBINATIONS = 12

#: Tantivy's indexing memory budget: ample for one segment of a large catalogue (a smaller one makes
#: several segments, which search handles more slowly; tests use that to exercise it).
WRITER_HEAP_BYTES = 256_000_000
MIN_WRITER_HEAP_BYTES = 15_000_000
WRITER_HEAP_PER_DOCUMENT = 20_000

_RAW, _STEM = "__raw", "__stem"
_ORD = "__ord"


def _analyzer(*, stem: bool) -> tantivy.TextAnalyzer:
    # Tantivy's simple tokenizer (runs of letters and digits, as querytext's words): several times
    # faster to index than a regex tokenizer; querytext supplies the "sv00042" / "sv 00042" spellings.
    builder = (tantivy.TextAnalyzerBuilder(tantivy.Tokenizer.simple())
               .filter(tantivy.Filter.remove_long(MAX_WORD_CHARS + 1))
               .filter(tantivy.Filter.lowercase())
               .filter(tantivy.Filter.ascii_fold()))
    return (builder.filter(tantivy.Filter.stemmer("english")) if stem else builder).build()


def _clean(text: str) -> str:
    """Non-ASCII document text as indexed: compatibility forms folded (``m²`` is ``m2``, as in queries),
    and anything UTF-8 cannot carry (lone surrogates) replaced so Tantivy never sees it."""
    return unicodedata.normalize("NFKC", text).encode("utf-8", "replace").decode("utf-8")


@dataclass(frozen=True)
class TextField:
    """A document field in full-text search.

    Parameters
    ----------
    name : str
        The field's name in the documents.
    boost : float
        Its weight (a name 4, a description 1).
    colour : bool
        The field names colours (colour names, colour family).  When any field is marked, a colour
        word's neighbours (``blue`` → navy, indigo) are looked for in those fields only, so ``blue``
        does not find "Black denim" or "indigo overdye available"; the word itself is looked for
        everywhere.
    """

    name: str
    boost: float = 1.0
    colour: bool = False

    def __post_init__(self) -> None:
        if not self.name or not self.name.isidentifier() or self.name.startswith("__"):
            raise ValueError(f"a text field name is an identifier not starting with '__', got {self.name!r}")
        if not (math.isfinite(self.boost) and self.boost > 0):
            raise ValueError(f"field {self.name!r}: boost must be a positive number, got {self.boost!r}")


@dataclass(frozen=True)
class _Slot:
    """The Tantivy fields (raw and stemmed) of the text fields that share a boost and colour flag.

    Fields of one weight rank alike, so they share an indexed field: the registry's dozen text fields
    have four or five weights, and indexing cost grows with fields per document.  Each text field is
    still a separate value (Tantivy leaves a position gap), so a phrase never runs from one field
    into the next; the items of one list field are joined and can.
    """

    name: str
    boost: float
    colour: bool

    @property
    def raw(self) -> str:
        return self.name + _RAW

    @property
    def stem(self) -> str:
        return self.name + _STEM


class _SharedWriter:
    """The writer that the updates of one Tantivy index share, one update at a time (``lock``), kept open
    between them: Tantivy merges the segments updates leave in its own threads, and an update never
    waits for a merge (one may take a tenth of a second)."""

    def __init__(self, index: tantivy.Index) -> None:
        self.lock = threading.Lock()
        self._index = index
        self._writer: tantivy.IndexWriter | None = None

    def open(self) -> tantivy.IndexWriter:
        if self._writer is None:
            self._writer = self._index.writer(heap_size=MIN_WRITER_HEAP_BYTES, num_threads=1)
        return self._writer


def _targets(fields: Sequence[TextField], slots: Sequence[_Slot]) -> dict[str, tuple[str, str]]:
    """Field name → its slot's (raw, stemmed) Tantivy fields: fields of one weight share a slot."""
    by_weight = {(slot.boost, slot.colour): slot for slot in slots}
    return {f.name: (by_weight[(f.boost, f.colour)].raw, by_weight[(f.boost, f.colour)].stem) for f in fields}


def _document(doc_id: str, values: Mapping[str, str | Sequence[str] | None], targets: Mapping[str, tuple[str, str]],
              ordinal: int) -> tantivy.Document:
    """One document's Tantivy form: each value in its slot, raw and stemmed, and its ordinal."""
    document = tantivy.Document()
    add_text = tantivy.Document.add_text
    for name, value in values.items():
        target = targets.get(name)
        if target is None:
            raise ValueError(f"document {doc_id!r}: field {name!r} is not one of {list(targets)}")
        if value is None:
            continue
        if not isinstance(value, str):
            # One value per field (a position gap before the next field), a list's items joined: a third
            # of the calls, at the cost of phrases across items of one list.
            try:
                value = "\n".join(value)
            except TypeError:
                raise ValueError(f"document {doc_id!r}: {name} holds something other than text") from None
        if value:
            if not value.isascii():
                value = _clean(value)
            add_text(document, target[0], value)
            add_text(document, target[1], value)
    document.add_unsigned(_ORD, ordinal)
    return document


class TextIndex:
    """A Tantivy index of documents held in memory; read-only once built, so safe for concurrent readers.

    Build one with :meth:`build`; :meth:`updated` makes the next one from it, changing only the documents
    given (the one it was made from keeps answering from its own snapshot).
    """

    def __init__(self, index: tantivy.Index, ids: list[str | None], fields: tuple[TextField, ...],
                 slots: tuple[_Slot, ...], *, fresh: bool = True, lexicon: _Lexicon | None = None,
                 writer: _SharedWriter | None = None, ordinal: dict[str, int] | None = None) -> None:
        self._index = index
        self._schema = index.schema
        self._searcher = index.searcher()
        self._ids = ids  # by ordinal; None where a document was replaced or removed
        self._ordinal = ordinal if ordinal is not None else {
            doc_id: k for k, doc_id in enumerate(ids) if doc_id is not None}
        self._fields = fields
        self._slots = slots
        # Freshly built in one segment, filled in id order: Tantivy's doc numbers are then the ordinals and
        # its ties (lower doc first) already by id.  After an update (or with several segments) the stored
        # ordinal is read instead: merges renumber documents.
        self._direct = fresh and self._searcher.num_segments <= 1
        self._colour_slots = {s.name for s in slots if s.colour} or {s.name for s in slots}
        self._raw, self._stem = _analyzer(stem=False), _analyzer(stem=True)
        self._analysis_lock = threading.Lock()
        self._analysed: dict[tuple[str, bool], tuple[str, ...]] = {}
        self._lexicon_lock = threading.Lock()
        self._lexicon: _Lexicon | None = lexicon
        self._writer = writer or _SharedWriter(index)

    @classmethod
    def build(cls, documents: Iterable[tuple[str, Mapping[str, str | Sequence[str] | None]]], *,
              fields: Sequence[TextField]) -> TextIndex:
        """Index ``documents``: (id, {field name: text, list of texts, or None}).

        Raises
        ------
        ValueError
            No fields, a field named twice, a document id twice, a field not in ``fields``, or a
            value that is not text.
        """
        chosen = tuple(fields)
        names = [f.name for f in chosen]
        if not chosen or len(set(names)) != len(names):
            raise ValueError(f"text fields must be given, each once; got {names}")
        by_weight: dict[tuple[float, bool], _Slot] = {}
        for f in chosen:
            by_weight.setdefault((f.boost, f.colour), _Slot(f"s{len(by_weight)}", f.boost, f.colour))
        builder = tantivy.SchemaBuilder()
        for slot in by_weight.values():
            builder.add_text_field(slot.raw, tokenizer_name="selvedge_raw")
            builder.add_text_field(slot.stem, tokenizer_name="selvedge_stem")
        builder.add_unsigned_field(_ORD, fast=True, indexed=True)  # indexed: an update deletes by it
        index = tantivy.Index(builder.build())
        index.register_tokenizer("selvedge_raw", _analyzer(stem=False))
        index.register_tokenizer("selvedge_stem", _analyzer(stem=True))
        rows = sorted(documents, key=lambda row: row[0])
        ids: list[str | None] = [str(sample_id) for sample_id, _ in rows]
        for k in range(1, len(ids)):
            if ids[k] == ids[k - 1]:
                raise ValueError(f"document id {ids[k]!r} is given twice")
        targets = _targets(chosen, tuple(by_weight.values()))
        # One indexing thread keeps one segment in insertion (id) order; the heap is an upper bound.
        # The heap is allocated up front: size it to the catalogue (Tantivy's floor is 15 MB per thread).
        heap = int(min(WRITER_HEAP_BYTES, max(MIN_WRITER_HEAP_BYTES, WRITER_HEAP_PER_DOCUMENT * len(ids))))
        writer = index.writer(heap_size=heap, num_threads=1)
        try:
            # This loop is most of the build (Tantivy indexes in its own thread meanwhile): kept lean.
            for position, (sample_id, values) in enumerate(rows):
                writer.add_document(_document(str(sample_id), values, targets, position))
        except BaseException:
            writer.rollback()
            raise
        writer.commit()
        writer.wait_merging_threads()
        index.reload()
        return cls(index, ids, chosen, tuple(by_weight.values()))

    def updated(self, documents: Iterable[tuple[str, Mapping[str, str | Sequence[str] | None]]], *,
                removed: Iterable[str] = ()) -> TextIndex:
        """A new index with ``documents`` added (replacing any of the same id) and the ``removed`` ids gone.

        This index is left as it was, answering from its own snapshot, so readers holding it are not
        disturbed; the new one shares the Tantivy index (one segment more, merged by Tantivy in time).
        Updates of one index are one at a time.  Removing an id it does not hold is not an error.

        Raises
        ------
        ValueError
            As :meth:`build`: a document id twice, a field not in the index, a value that is not text.
        """
        rows = sorted(((str(i), v) for i, v in documents), key=lambda row: row[0])
        for k in range(1, len(rows)):
            if rows[k][0] == rows[k - 1][0]:
                raise ValueError(f"document id {rows[k][0]!r} is given twice")
        targets = _targets(self._fields, self._slots)
        with self._writer.lock:
            ids, ordinal = list(self._ids), dict(self._ordinal)
            writer = self._writer.open()
            try:
                for doc_id in {*map(str, removed), *(i for i, _ in rows)}:
                    old = ordinal.pop(doc_id, None)
                    if old is not None:
                        ids[old] = None
                        writer.delete_documents_by_query(tantivy.Query.term_query(self._schema, _ORD, old))
                for doc_id, values in rows:
                    ordinal[doc_id] = len(ids)
                    ids.append(doc_id)
                    writer.add_document(_document(doc_id, values, targets, ordinal[doc_id]))
            except BaseException:
                writer.rollback()
                raise
            writer.commit()  # merges run on in Tantivy's threads; this update does not wait for them
            self._index.reload()
            lexicon = self._lexicon
            if lexicon is not None:
                lexicon = lexicon.with_words(self._words(values for _, values in rows))
            return TextIndex(self._index, ids, self._fields, self._slots, fresh=False, lexicon=lexicon,
                             writer=self._writer, ordinal=ordinal)

    def positions(self, position: Mapping[str, int]) -> np.ndarray:
        """Each ordinal's position in a caller's ordering of the ids (``position``: id → position); -1 for
        ordinals an update replaced or removed."""
        return np.fromiter((position.get(i, -1) if i is not None else -1 for i in self._ids), np.int64,
                           len(self._ids))

    def _words(self, documents: Iterable[Mapping[str, str | Sequence[str] | None]]) -> set[str]:
        """The words of ``documents`` as the suggestions' word list keeps them."""
        words: set[str] = set()
        with self._analysis_lock:
            for values in documents:
                for value in values.values():
                    for text in ([value] if isinstance(value, str) else value or ()):
                        words.update(w for w in self._raw.analyze(_clean(text)) if w.isalpha() and len(w) >= 2)
        return words

    @property
    def size(self) -> int:
        """Documents indexed."""
        return len(self._ordinal)

    @property
    def fields(self) -> tuple[TextField, ...]:
        return self._fields

    # -- query building ---------------------------------------------------------------------------------

    def _terms(self, words: tuple[str, ...], *, stem: bool) -> tuple[str, ...]:
        """``words`` through the index's own analyzer (so folding and stemming agree with it exactly)."""
        key = (" ".join(words), stem)
        found = self._analysed.get(key)
        if found is None:
            with self._analysis_lock:  # one analyzer object, not meant for concurrent use
                found = tuple((self._stem if stem else self._raw).analyze(key[0]))
            if len(self._analysed) < 10_000:
                self._analysed[key] = found
        return found

    def _idf(self, doc_freq: int) -> float:
        n = len(self._ordinal)
        return math.log(1 + (n - doc_freq + 0.5) / (doc_freq + 0.5))

    def _present(self, field: str, terms: tuple[str, ...]) -> list[int] | None:
        """Each term's document frequency in ``field``; None when one is absent (the clause can't match)."""
        freqs = [self._searcher.doc_freq(field, term) for term in terms]
        return freqs if terms and all(freqs) else None

    def _scored(self, field: str, terms: tuple[str, ...], weight: float) -> tantivy.Query | None:
        """A term or phrase worth ``weight × (FLOOR + tf)``, or None when it cannot match."""
        freqs = self._present(field, terms)
        if freqs is None:
            return None
        if len(terms) == 1:
            query = tantivy.Query.term_query(self._schema, field, terms[0])
        else:
            query = tantivy.Query.phrase_query(self._schema, field, list(terms))
        idf = sum(self._idf(f) for f in freqs)  # Tantivy scores a phrase with its terms' summed IDF
        return tantivy.Query.boolean_query([
            (tantivy.Occur.Should, tantivy.Query.const_score_query(query, weight * FLOOR)),
            (tantivy.Occur.Should, tantivy.Query.boost_query(query, weight / max(idf, 1e-6))),
        ])

    def _known(self, words: tuple[str, ...]) -> bool:
        """Whether the index holds these words (raw or stemmed, all in one field)."""
        raw, stem = self._terms(words, stem=False), self._terms(words, stem=True)
        return any(self._present(s.raw, raw) is not None or self._present(s.stem, stem) is not None
                   for s in self._slots)

    def _group(self, group: TermGroup, *, fuzzy: Policy, prefix: Policy) -> tantivy.Query | None:
        """Every way ``group`` can match, over every field; None when none can."""
        raw, stem = self._terms(group.words, stem=False), self._terms(group.words, stem=True)
        # Typed spellings rank as the words themselves; synonyms and colours through the stemmed field.
        exact = [(raw, stem, TIERS["exact"], TIERS["stemmed"])]
        exact += [(self._terms(a.words, stem=False), self._terms(a.words, stem=True), TIERS["typed"],
                   TIERS["stemmed"]) for a in group.alternatives if a.source == "typed"]
        related = [(self._terms(a.words, stem=True), a.source) for a in group.alternatives if a.source != "typed"]
        unknown = (fuzzy == "unknown" or prefix == "unknown") and not any(
            self._known(w) for w in (group.words, *(a.words for a in group.alternatives if a.source == "typed")))
        use_fuzzy = (group.fuzzy and len(raw) == 1 and len(raw[0]) >= FUZZY_MIN_LETTERS
                     and (fuzzy == "always" or (fuzzy == "unknown" and unknown)))
        use_prefix = group.last and (prefix == "always" or (prefix == "unknown" and unknown))
        # The unfinished word as typed and in its other spellings ("sv0001" is also "sv 0001…").
        prefixes = [terms for terms, _, _, _ in exact if terms and len(terms[-1]) >= MIN_PREFIX_CHARS] \
            if use_prefix else []
        clauses: list[tantivy.Query] = []
        for slot in self._slots:
            scored = []
            for raw_terms, stem_terms, raw_tier, stem_tier in exact:
                scored += [self._scored(slot.raw, raw_terms, raw_tier * slot.boost),
                           self._scored(slot.stem, stem_terms, stem_tier * slot.boost)]
            for terms, source in related:
                if source != "colour" or slot.name in self._colour_slots:
                    scored.append(self._scored(slot.stem, terms, TIERS.get(source, TIERS["synonym"]) * slot.boost))
            clauses += [c for c in scored if c is not None]
            constant = []
            if use_fuzzy:
                constant.append((tantivy.Query.fuzzy_term_query(self._schema, slot.raw, raw[0], distance=1,
                                                                transposition_cost_one=True), "fuzzy"))
            for terms in prefixes:
                constant.append((
                    tantivy.Query.fuzzy_term_query(self._schema, slot.raw, terms[0], distance=0, prefix=True)
                    if len(terms) == 1 else tantivy.Query.phrase_prefix_query(self._schema, slot.raw, list(terms)),
                    "prefix"))
            for query, tier in constant:
                clauses.append(tantivy.Query.const_score_query(query, TIERS[tier] * slot.boost * (FLOOR + 1)))
        if not clauses:
            return None
        return clauses[0] if len(clauses) == 1 else tantivy.Query.disjunction_max_query(clauses, TIE_BREAKER)

    def search(self, query: AnalysedQuery, *, limit: int | None = None, fuzzy: Policy = "unknown",
               prefix: Policy = "unknown") -> dict[str, float]:
        """The documents matching every group of ``query``: id → score, best first, ties by id.

        Parameters
        ----------
        query : AnalysedQuery
            From :func:`~selvedge.catalogue.querytext.analyse_query`.  Its ranges and fibre shares are
            the caller's to apply; only its groups are searched here.  Without groups there is no text
            constraint: every document, score 0.
        limit : int, optional
            At most this many (the best); all by default.
        fuzzy, prefix : {"unknown", "always", "never"}
            When a group allowing it is matched with one typing mistake / as a prefix: only when the
            index does not hold its words (default), always, or never.

        Raises
        ------
        ValueError
            ``limit`` below 1, or an unknown policy.
        """
        if limit is not None and limit < 1:
            raise ValueError(f"limit must be at least 1, got {limit}")
        ordinals, scores = self._ranked(query, fuzzy=fuzzy, prefix=prefix, limit=limit if self._direct else None)
        ids = self._ids
        ranked = [(str(ids[k]), score) for k, score in zip(ordinals.tolist(), scores.tolist(), strict=True)]
        if not self._direct:  # ordinals are no longer in id order: ties by id here
            ranked = sorted(ranked, key=lambda item: (-item[1], item[0]))[:limit]
        return dict(ranked)

    def search_ordinals(self, query: AnalysedQuery, *, fuzzy: Policy = "unknown",
                        prefix: Policy = "unknown") -> tuple[np.ndarray, np.ndarray]:
        """:meth:`search` as arrays: the matching documents' ordinals (their order in :attr:`ids`) and
        scores, best first — for callers that keep per-document arrays in that order."""
        return self._ranked(query, fuzzy=fuzzy, prefix=prefix, limit=None)

    def _ranked(self, query: AnalysedQuery, *, fuzzy: Policy, prefix: Policy,
                limit: int | None) -> tuple[np.ndarray, np.ndarray]:
        """(ordinals, scores) of the matches, best first, ties by ordinal (id order in a fresh index)."""
        if fuzzy not in ("unknown", "always", "never") or prefix not in ("unknown", "always", "never"):
            raise ValueError(f"fuzzy and prefix are 'unknown', 'always' or 'never', got {fuzzy!r}, {prefix!r}")
        size = len(self._ordinal)
        if not query.groups:
            everything = np.fromiter(self._ordinal.values(), np.int64, len(self._ordinal))
            everything = np.sort(everything)[:limit]
            return everything, np.zeros(len(everything))
        parts = []
        for group in query.groups:
            part = self._group(group, fuzzy=fuzzy, prefix=prefix) if size else None
            if part is None:  # a group nothing can match: neither can the query
                return np.zeros(0, np.int64), np.zeros(0)
            parts.append(part)
        combined = parts[0] if len(parts) == 1 else tantivy.Query.boolean_query(
            [(tantivy.Occur.Must, part) for part in parts])
        # With several segments Tantivy's ties at the cut-off are not by id: take all and cut here.
        wanted = size if limit is None or not self._direct else min(limit, size)
        hits = self._searcher.search(combined, limit=wanted, count=False).hits
        if not hits:
            return np.zeros(0, np.int64), np.zeros(0)
        # C-level iteration over the hits (a third cheaper than generator expressions at 10,000 hits).
        scores = np.fromiter(map(itemgetter(0), hits), float, len(hits))
        if self._direct:  # already best first, ties by doc number, which is the ordinal
            return np.fromiter(map(attrgetter("doc"), map(itemgetter(1), hits)), np.int64, len(hits)), scores
        stored = self._searcher.fast_field_values(_ORD, list(map(itemgetter(1), hits)))
        known = np.fromiter((p is not None for p in stored), bool, len(stored))
        ordinals = np.fromiter((int(p) for p in stored if p is not None), np.int64)
        scores = scores[known]
        order = np.lexsort((ordinals, -scores))[:limit]
        return ordinals[order], scores[order]

    def prepare_suggestions(self) -> None:
        """Build the word list :meth:`suggest` uses now (it is otherwise built by the first suggestion)."""
        self._lexicon_now()

    @property
    def ids(self) -> list[str | None]:
        """The documents' ids by ordinal (None where a document was replaced or removed by an update)."""
        return list(self._ids)

    # -- suggestions ------------------------------------------------------------------------------------

    def _lexicon_now(self) -> _Lexicon:
        lexicon = self._lexicon
        if lexicon is None:
            with self._lexicon_lock:
                if self._lexicon is None:
                    self._lexicon = _Lexicon.build(self._searcher, [s.raw for s in self._slots])
                lexicon = self._lexicon
        return lexicon

    def suggest(self, q: str, vocabulary: QueryVocabulary | None = None) -> str | None:
        """A nearby query made of indexed words, for when ``q`` finds nothing ("did you mean").

        Each word of ``q`` that the index does not hold (raw, stemmed, or through its alternatives)
        is replaced by a close indexed term — one edit away for words of 3–4 letters, two for longer
        ones — or a close vocabulary word; nearer and more frequent terms are tried first, and a
        combination that finds something is preferred to the nearest one that does not.  Returns the
        normalised query with those words replaced, or None when no word needs replacing or one has
        nothing close (words of one or two letters and numbers are never replaced).
        """
        vocabulary = vocabulary or EMPTY_VOCABULARY
        analysed = analyse_query(q, vocabulary)
        choices: list[list[tuple[str | None, int, int]]] = []  # per group: (replacement, edits, -frequency)
        for group in analysed.groups:
            word = group.words[0]
            if (group.is_phrase or not word.isalpha() or len(word) < 3 or self._known(group.words)
                    or any(self._known(a.words) for a in group.alternatives)):
                choices.append([(None, 0, 0)])
                continue
            folded = self._terms(group.words, stem=False)  # as the index folds it ("ø" is "o")
            if len(folded) != 1:  # longer than any indexed word
                return None
            reach = 1 if len(word) < 5 else 2
            candidates = [*self._lexicon_now().near(folded[0], max_edits=reach),
                          *_vocabulary_lexicon(vocabulary).near(folded[0], max_edits=reach)]
            if not candidates:
                return None
            nearest: dict[str, tuple[str | None, int, int]] = {}
            # The same letters in another order (lenin → linen) is the likelier slip at equal edits.
            for term, edits, freq in sorted(candidates, key=lambda c: (c[1] - 0.5 * (sorted(c[0]) == sorted(word)),
                                                                        c[2], c[0])):
                nearest.setdefault(term, (term, edits, freq))
            choices.append(list(nearest.values())[:SUGGEST_CANDIDATES])
        if all(c == [(None, 0, 0)] for c in choices):
            return None
        def cost(combo: Sequence[tuple[str | None, int, int]]) -> tuple[float, int]:
            words = [g.words[0] for g in analysed.groups]
            anagrams = sum(c[0] is not None and sorted(c[0]) == sorted(w) for c, w in zip(combo, words, strict=True))
            return (sum(c[1] for c in combo) - 0.5 * anagrams, sum(c[2] for c in combo))

        combinations = sorted(product(*choices), key=cost)
        suggestions = [self._replaced(analysed, combo) for combo in combinations[:SUGGEST_COMBINATIONS]]
        for suggestion in suggestions:
            if self.search(analyse_query(suggestion, vocabulary), limit=1):
                return suggestion
        return suggestions[0]

    @staticmethod
    def _replaced(analysed: AnalysedQuery, combo: Sequence[tuple[str | None, int, int]]) -> str:
        text = analysed.text
        for group, (term, _, _) in sorted(zip(analysed.groups, combo, strict=True), key=lambda gc: -gc[0].span[0]):
            if term is not None:
                text = text[: group.span[0]] + term + text[group.span[0] + len(group.words[0]) :]
        return " ".join(text.split())


def _vocabulary_words(vocabulary: QueryVocabulary) -> set[str]:
    """The single words a vocabulary knows (they find documents through their alternatives)."""
    spellings = [*vocabulary.synonyms, *(v for values in vocabulary.synonyms.values() for v in values),
                 *vocabulary.colour_words, *vocabulary.fibres]
    return {words[0] for s in spellings if len(words := words_of(s)) == 1 and words[0].isalpha()}


#: Word lists of the vocabularies suggestions have used, by identity (the vocabulary is kept so its id
#: stays its own); a server has one, tests a few, so only the newest few are kept.
_vocabulary_lexicons: dict[int, tuple[QueryVocabulary, _Lexicon]] = {}
_vocabulary_lock = threading.Lock()
_VOCABULARY_LEXICONS_KEPT = 8


def _vocabulary_lexicon(vocabulary: QueryVocabulary) -> _Lexicon:
    """The vocabulary's single words as a :class:`_Lexicon`, built on first use: looking for near words
    through Tantivy's automaton instead of measuring the distance to each of them (30 ms a query)."""
    with _vocabulary_lock:
        found = _vocabulary_lexicons.get(id(vocabulary))
        if found is None or found[0] is not vocabulary:
            found = (vocabulary, _Lexicon.of_terms({word: 0 for word in _vocabulary_words(vocabulary)}))
            _vocabulary_lexicons[id(vocabulary)] = found
            while len(_vocabulary_lexicons) > _VOCABULARY_LEXICONS_KEPT:
                del _vocabulary_lexicons[next(iter(_vocabulary_lexicons))]
        return found[1]


class _Lexicon:
    """Every indexed word, in a small Tantivy index of its own, to find the words near a typed one."""

    def __init__(self, index: tantivy.Index, terms: list[tuple[str, int]], *, extra: _Lexicon | None = None,
                 known: frozenset[str] | None = None) -> None:
        self._index = index
        self._schema = index.schema
        self._searcher = index.searcher()
        self._terms = terms
        self._direct = self._searcher.num_segments <= 1  # doc numbers are positions in ``terms``
        self._known = known if known is not None else frozenset(term for term, _ in terms)
        self._extra = extra  # words documents brought since this list was built

    def with_words(self, words: set[str]) -> _Lexicon:
        """This list and ``words`` (words an update brought; each counts as one document)."""
        extra_terms = dict(self._extra._terms) if self._extra is not None else {}
        new = {w for w in words if w not in self._known and w not in extra_terms}
        if not new:
            return self
        extra = _Lexicon.of_terms({**extra_terms, **dict.fromkeys(new, 1)})
        return _Lexicon(self._index, self._terms, extra=extra, known=self._known)

    @classmethod
    def build(cls, searcher: tantivy.Searcher, fields: Sequence[str]) -> _Lexicon:
        """The words of an index's ``fields`` (alphabetic, two letters or more), with their frequencies."""
        frequency: dict[str, int] = {}
        for field in fields:
            for term, count in searcher.terms_with_prefix(field, ""):
                if term.isalpha() and len(term) >= 2:
                    frequency[term] = max(frequency.get(term, 0), count)
        return cls.of_terms(frequency)

    @classmethod
    def of_terms(cls, frequency: Mapping[str, int]) -> _Lexicon:
        """A lexicon of the words ``frequency`` maps to their document counts."""
        # Most frequent first: a fuzzy search returns its matches in this order, so a cut keeps common words.
        terms = sorted(frequency.items(), key=lambda item: (-item[1], item[0]))
        builder = tantivy.SchemaBuilder()
        builder.add_text_field("term", stored=True, tokenizer_name="raw")
        index = tantivy.Index(builder.build())
        writer = index.writer(heap_size=max(MIN_WRITER_HEAP_BYTES, min(50_000_000, 500 * len(terms))), num_threads=1)
        for term, _ in terms:
            document = tantivy.Document()
            document.add_text("term", term)
            writer.add_document(document)
        writer.commit()
        writer.wait_merging_threads()
        index.reload()
        return cls(index, terms)

    def near(self, word: str, *, max_edits: int) -> list[tuple[str, int, int]]:
        """Indexed words within ``max_edits`` of ``word``: (term, edits, -frequency)."""
        extra = self._extra.near(word, max_edits=max_edits) if self._extra is not None else []
        if not self._terms:
            return extra
        found = []
        for distance in range(1, max_edits + 1):  # nearest first: a longer reach only if nothing is nearer
            query = tantivy.Query.fuzzy_term_query(self._schema, "term", word, distance=distance,
                                                   transposition_cost_one=True)
            hits = self._searcher.search(query, limit=200, count=False).hits
            for _, address in hits:
                term, count = self._terms[address.doc] if self._direct else (
                    str(self._searcher.doc(address)["term"][0]), 0)
                if term != word:  # nothing was nearer, so every other hit is ``distance`` away
                    found.append((term, distance, -count))
            if found:
                break
        return found + extra
