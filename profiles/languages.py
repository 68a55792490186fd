"""The reader's language, as data: one row per language says how to read, braille and speak it.

Each :class:`Language` row names the Tesseract traineddata, the liblouis table per braille grade,
the espeak-ng voice, the Debian packages that carry them, and the commonest words used to tell
the language of a page. Adding a language is one row here (and a test page).

A profile's ``language`` setting is one code (``de``) or several joined by ``+`` (``de+en``):
the first is the reader's language (braille, speech, the app's own words); all of them are
given to Tesseract (``deu+eng``), and when one's data is missing the others are used instead.
``auto`` asks for the page's language to be detected (see ``vision/language_detect.py``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from profiles.errors import InvalidSetting

AUTO = "auto"


@dataclass(frozen=True)
class Language:
    """How one language is read (OCR), brailled (liblouis) and spoken (espeak-ng)."""

    code: str  # ISO 639-1, the profile's value
    name: str  # in English
    native_name: str  # as its readers say it
    script: str  # Unicode script of its letters: Latin, Cyrillic, Devanagari
    tesseract: str  # traineddata name (Debian tesseract-ocr-<this>)
    braille: dict[int, str]  # braille grade -> liblouis table list (comma-joined)
    braille_system: str  # the braille code those tables write, in the reader's words
    voice: str  # espeak-ng voice
    common_words: frozenset[str]  # frequent short words, to tell a page's language
    hyphenation: str = ""  # pyphen (LibreOffice) hyphenation dictionary, if one ships

    @property
    def tesseract_package(self) -> str:
        return f"tesseract-ocr-{self.tesseract}"

    def table_for(self, grade: int) -> str:
        """The liblouis table list for a grade; the nearest grade it has otherwise."""
        if grade in self.braille:
            return self.braille[grade]
        return self.braille[min(self.braille, key=lambda g: (abs(g - grade), -g))]


def _words(text: str) -> frozenset[str]:
    return frozenset(text.split())


# English keeps its two codes (UEB and EBAE) in app/braille.py's TABLES; the row gives UEB.
LANGUAGES: dict[str, Language] = {
    row.code: row
    for row in (
        Language("en", "English", "English", "Latin", "eng",
                 {1: "en-ueb-g1.ctb", 2: "en-ueb-g2.ctb"}, "Unified English Braille", "en-us",
                 _words("the of and to in is that it was for on are with as his they be at"
                        " by this had not but from or have"), "en_US"),
        Language("de", "German", "Deutsch", "Latin", "deu",
                 {1: "de-g1.ctb", 2: "de-g2.ctb"}, "German Vollschrift / Kurzschrift", "de",
                 _words("der die und in den von zu das mit sich des auf für ist im dem nicht"
                        " ein eine als auch es an werden aus er hat dass sie nach"),
                 "de_DE"),
        Language("fr", "French", "français", "Latin", "fra",
                 {1: "fr-bfu-comp6.utb", 2: "fr-bfu-g2.ctb"}, "French intégral / abrégé", "fr",
                 _words("le la les de des et en un une du est que qui dans pour pas au sur"
                        " par il elle ne se sont avec ce plus"), "fr"),
        Language("es", "Spanish", "español", "Latin", "spa",
                 {1: "es-g1.ctb", 2: "es-g2.ctb"}, "Spanish braille (grade 1 / 2)", "es",
                 _words("el la de que y en los del se las por un para con no una su al lo"
                        " como más pero sus le ya o este"), "es"),
        Language("pt", "Portuguese", "português", "Latin", "por",
                 {1: "pt-pt-g1.utb", 2: "pt-pt-g2.ctb"}, "Portuguese braille (grau 1 / 2)", "pt",
                 _words("o a de que e do da em um para é com não uma os no se na por mais"
                        " as dos como mas ao ele das"), "pt_PT"),
        Language("nl", "Dutch", "Nederlands", "Latin", "nld",
                 {1: "nl.tbl"}, "Dutch braille (uncontracted)", "nl",
                 _words("de het een en van ik te dat die in is niet zijn op aan met voor"
                        " er maar om ook als dan bij"), "nl_NL"),
        Language("pl", "Polish", "polski", "Latin", "pol",
                 {1: "pl.tbl"}, "Polish braille", "pl",
                 _words("i w na z się nie do to że jest o jak a po co ale od za tak przez"
                        " dla jego są czy"), "pl_PL"),
        Language("cs", "Czech", "čeština", "Latin", "ces",
                 {1: "cs-g1.ctb"}, "Czech braille", "cs",
                 _words("a v se na je že s z do o to i k by ve jsou pro jako ale za od po"
                        " jak tak jeho"), "cs_CZ"),
        Language("da", "Danish", "dansk", "Latin", "dan",
                 {1: "da-dk-g16.ctb", 2: "da-dk-g26.ctb"}, "Danish braille (6-dot, 1 / 2)",
                 "da",
                 _words("og i at det er en til på som de med han af for ikke der var mig sig"
                        " men et har om vi"), "da_DK"),
        Language("no", "Norwegian", "norsk", "Latin", "nor",
                 {1: "no-no-g1.ctb", 2: "no-no-g2.ctb"}, "Norwegian braille (kortskrift 1 / 2)",
                 "nb",
                 _words("og i det er som en på til av at for med har de ikke var den om et"
                        " han men seg fra"), "nb_NO"),
        Language("ru", "Russian", "русский", "Cyrillic", "rus",
                 {1: "ru-litbrl.ctb"}, "Russian literary braille", "ru",
                 _words("и в не на я что он с как а то это по но его к из у за от она так"
                        " же все"), "ru_RU"),
        Language("hi", "Hindi", "हिन्दी", "Devanagari", "hin",
                 {1: "hi.tbl"}, "Bharati braille (Hindi)", "hi",
                 _words("के है में की और को से का एक पर यह हैं भी ने कि लिए तो था नहीं इस")),
    )
}  # fmt: skip

DEFAULT = "en"
_CODE = re.compile(r"^[a-z]{2}$")


def get(code: str) -> Language:
    """The row for a language code; a one-line error naming the known codes otherwise."""
    key = code.strip().lower()
    if key not in LANGUAGES:
        known = ", ".join(LANGUAGES)
        raise InvalidSetting(f"unknown language {code!r}; known: {known} (or {AUTO})")
    return LANGUAGES[key]


def parse(value: str) -> tuple[str, ...]:
    """Language codes of a setting like ``de`` or ``de+en`` (``auto`` stays ``("auto",)``)."""
    text = value.strip().lower() if isinstance(value, str) else ""
    if not text:
        raise InvalidSetting("language must be a code like en, de or de+en")
    if text == AUTO:
        return (AUTO,)
    codes = tuple(dict.fromkeys(p.strip() for p in text.split("+") if p.strip()))
    if not codes:
        raise InvalidSetting("language must be a code like en, de or de+en")
    for c in codes:
        get(c)
    return codes


def normalise(value: str) -> str:
    """The setting's canonical text: lower case, duplicates dropped, joined by '+'."""
    return "+".join(parse(value))


def primary(value: str) -> Language:
    """The reader's language: the first of the setting (English for ``auto``)."""
    codes = parse(value)
    return get(DEFAULT if codes[0] == AUTO else codes[0])


def tesseract_codes(value: str) -> tuple[str, ...]:
    """Tesseract traineddata names for a setting, in its order (``de+en`` -> deu, eng)."""
    codes = parse(value)
    if codes == (AUTO,):
        return tuple(row.tesseract for row in LANGUAGES.values())
    return tuple(get(c).tesseract for c in codes)


def voice_for(value: str, speech_voice: str) -> str:
    """The espeak-ng voice: the profile's own when it speaks the reader's language."""
    lang = primary(value)
    chosen = speech_voice.strip().lower()
    stem = lang.voice.split("-")[0]
    if chosen.split("+")[0].split("-")[0] in {lang.code, stem}:
        return speech_voice
    return lang.voice


def debian_packages(codes: tuple[str, ...] | list[str]) -> list[str]:
    """The Debian packages whose data a set of languages needs (Tesseract's, per language)."""
    return [get(c).tesseract_package for c in codes if c != AUTO]


_SCRIPT_OF_LETTER = (("CYRILLIC", "Cyrillic"), ("DEVANAGARI", "Devanagari"), ("LATIN", "Latin"))


def script_of(text: str) -> str | None:
    """The script most of a text's letters are in (Latin, Cyrillic, Devanagari), if any."""
    import unicodedata

    counts: dict[str, int] = {}
    for ch in text:
        if not ch.isalpha():
            continue
        name = unicodedata.name(ch, "")
        for prefix, script in _SCRIPT_OF_LETTER:
            if name.startswith(prefix):
                counts[script] = counts.get(script, 0) + 1
                break
    return max(counts, key=lambda s: counts[s]) if counts else None


def guess_from_text(text: str, candidates: tuple[str, ...] | None = None) -> Language | None:
    """The language of a text: its script, then which language's common words it uses most.

    Args:
        text: a page's words as first read (possibly by another language's OCR model).
        candidates: language codes to choose among (all rows by default).
    """
    script = script_of(text)
    if script is None:
        return None
    rows = [LANGUAGES[c] for c in (candidates or tuple(LANGUAGES)) if c in LANGUAGES]
    rows = [r for r in rows if r.script == script]
    if not rows:
        return None
    words = [w.strip(".,;:!?\"'()«»„“”").lower() for w in text.split()]
    scores = {r.code: sum(1 for w in words if w in r.common_words) for r in rows}
    best = max(rows, key=lambda r: scores[r.code])
    return best if scores[best.code] > 0 or len(rows) == 1 else None
