"""The app's own words in the reader's language: gettext ``.po`` catalogues, read as they are.

The catalogues are in ``app/locale/``: ``messages.pot`` (the English template: every message the
code marks, so English is complete by construction) and one ``LANG.po`` per translation. They
are read directly with the small loader below rather than compiled to ``.mo``: no ``msgfmt``
build step, one source file per language that translators edit with any PO editor, and the
stdlib ``gettext`` API (``NullTranslations``) on top. Messages are marked with ``_()`` where
said, or ``N_()`` where a table is built at import time (then translated with ``_()`` when
said). Placeholders are ``str.format`` names (``{count}``), kept by every translation.

Voice commands stay English whatever the language: pocketsphinx ships only its US-English model.

Regenerate the template: ``python -m app.i18n > app/locale/messages.pot``.
"""

from __future__ import annotations

import ast
import gettext
import sys
from collections.abc import Iterable
from functools import lru_cache
from pathlib import Path

LOCALE_DIR = Path(__file__).resolve().parent / "locale"
TEMPLATE = LOCALE_DIR / "messages.pot"
MARKERS = ("_", "N_")


class PoFormatError(ValueError):
    """A ``.po`` file this loader cannot read (the line number says where)."""


def _unquote(text: str, path: Path, line_no: int) -> str:
    text = text.strip()
    if len(text) < 2 or text[0] != '"' or text[-1] != '"':
        raise PoFormatError(f"{path.name}:{line_no}: expected a quoted string")
    try:
        value = ast.literal_eval(text)
    except (ValueError, SyntaxError) as exc:
        raise PoFormatError(f"{path.name}:{line_no}: bad string {text[:40]}") from exc
    return str(value)


def load_po(path: Path) -> dict[str, str]:
    """msgid -> msgstr of a ``.po`` file; untranslated and fuzzy entries are left out."""
    entries: dict[str, str] = {}
    msgid: str | None = None
    msgstr: str | None = None
    field: str | None = None
    fuzzy = next_fuzzy = False

    def flush() -> None:
        if msgid and msgstr and not fuzzy:
            entries[msgid] = msgstr

    for line_no, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        line = raw.strip()
        if line.startswith("#,") and "fuzzy" in line:
            next_fuzzy = True
        if not line or line.startswith("#"):
            continue
        if line.startswith("msgid "):
            flush()
            msgid, msgstr, field = _unquote(line[6:], path, line_no), None, "msgid"
            fuzzy, next_fuzzy = next_fuzzy, False
        elif line.startswith("msgstr "):
            msgstr, field = _unquote(line[7:], path, line_no), "msgstr"
        elif line.startswith('"'):
            if field == "msgid" and msgid is not None:
                msgid += _unquote(line, path, line_no)
            elif field == "msgstr" and msgstr is not None:
                msgstr += _unquote(line, path, line_no)
            else:
                raise PoFormatError(f"{path.name}:{line_no}: a string outside an entry")
        else:
            raise PoFormatError(f"{path.name}:{line_no}: not a msgid, msgstr or string")
    flush()
    return entries


class PoTranslations(gettext.NullTranslations):
    """stdlib gettext's interface over a ``.po`` file's entries."""

    def __init__(self, entries: dict[str, str], language: str) -> None:
        super().__init__()
        self.entries = entries
        self.language = language

    def gettext(self, message: str) -> str:
        return self.entries.get(message, message)


def available() -> list[str]:
    """The languages the app speaks: English and every ``LANG.po`` here."""
    return ["en", *sorted(p.stem for p in LOCALE_DIR.glob("*.po"))]


@lru_cache(maxsize=16)
def translations(language: str) -> gettext.NullTranslations:
    """The catalogue of a language; English (the messages themselves) when there is none."""
    path = LOCALE_DIR / f"{language}.po"
    if language == "en" or not path.is_file():
        return gettext.NullTranslations()
    return PoTranslations(load_po(path), language)


_current: list[gettext.NullTranslations] = [gettext.NullTranslations()]


def use(language: str) -> bool:
    """Speak the app's words in ``language`` from now on; False (English) if it has no catalogue."""
    chosen = translations(language)
    _current[0] = chosen
    return isinstance(chosen, PoTranslations)


def current_language() -> str:
    return getattr(_current[0], "language", "en")


def _(message: str) -> str:
    """A message in the current language."""
    return _current[0].gettext(message)


def N_(message: str) -> str:
    """Mark a message for the catalogue without translating it yet."""
    return message


def extract(files: Iterable[Path]) -> dict[str, list[str]]:
    """Every message marked with ``_()`` or ``N_()`` in the files -> the files it is in.

    Files, not lines: the template then changes only when a message does.
    """
    found: dict[str, list[str]] = {}
    root = LOCALE_DIR.parents[1]
    for path in sorted(files):
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Name)
                and node.func.id in MARKERS
                and node.args
                and isinstance(node.args[0], ast.Constant)
                and isinstance(node.args[0].value, str)
            ):
                where = str(path.relative_to(root))
                places = found.setdefault(node.args[0].value, [])
                if where not in places:
                    places.append(where)
    return found


def source_files() -> list[Path]:
    """The app's Python files (where its words are)."""
    return sorted(Path(__file__).resolve().parent.rglob("*.py"))


def _po_string(text: str) -> str:
    body = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{body}"'


def template(messages: dict[str, list[str]]) -> str:
    """The ``.pot`` text for the extracted messages (by file, then message)."""
    out = [
        "# Finger-Eye's own words (English template). Regenerate: python -m app.i18n",
        'msgid ""',
        'msgstr ""',
        '"Content-Type: text/plain; charset=UTF-8\\n"',
        "",
    ]
    for msgid, places in sorted(messages.items(), key=lambda kv: (kv[1][0], kv[0])):
        out.append("#: " + " ".join(places))
        out.append(f"msgid {_po_string(msgid)}")
        out.append('msgstr ""')
        out.append("")
    return "\n".join(out)


if __name__ == "__main__":
    sys.stdout.write(template(extract(source_files())))
