"""liblouis 3.24's own specs for other languages' tables, through the wrapper, chosen by language.

Each spec names the language and grade it tests (its ``table:`` query) and, mostly, the table it
expects (``__assert-match``). The wrapper is asked only for the language and grade, as a
profile would ask, so these tests also prove the language table (``profiles/languages.py``)
picks the table liblouis tests. Read as ``test_braille_specs`` reads the English specs: document
order, ``flags`` for the next block only, strict ``xfail``. Every forward case is also checked
per word: the words' slices, in order, are exactly the in-context braille without its blanks.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
import yaml

from app.braille import EMPHASIS, BrailleTranslator
from drivers.cells import to_unicode
from profiles import languages
from tests.conftest import DATA
from tests.unit.app.test_braille_specs import _py, spec_params, unescape

SPECS = DATA / "braille" / "languages"


@dataclass
class Case:
    spec: str
    number: int
    language: str
    grade: int
    expected_table: str | None
    display: str | None
    mode: str
    text: str
    braille: str
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def id(self) -> str:
        return f"{self.spec}:{self.number}:{self.mode}:{self.text[:30]}"


def _table_query(table: dict[str, Any]) -> tuple[str, int, str | None]:
    expected = table.get("__assert-match")
    expected = expected.split()[0] if expected else None
    grade = 2 if expected and "g2" in expected else 1
    grade = int(table.get("grade", grade))
    return str(table["language"]), grade, expected


def load_cases(path: Path) -> list[Case]:
    root = yaml.compose(path.read_text(encoding="utf-8-sig"))
    assert isinstance(root, yaml.MappingNode)
    display = None
    language, grade, expected = "en", 2, None
    mode = "forward"
    cases: list[Case] = []
    for key_node, value_node in root.value:
        key = key_node.value
        if key == "display":
            display = value_node.value
        elif key == "table":
            language, grade, expected = _table_query(_py(value_node))
        elif key == "flags":
            mode = _py(value_node).get("testmode", "forward")
        elif key == "tests":
            for item in _py(value_node):
                # liblouis allows a leading description: [description, text, braille, options]
                if len(item) == 4 or (len(item) == 3 and isinstance(item[2], str)):
                    item = item[1:]
                options = item[2] if len(item) > 2 else {}
                cases.append(
                    Case(
                        path.stem,
                        len(cases) + 1,
                        language,
                        grade,
                        expected,
                        display,
                        mode,
                        unescape(item[0]),
                        unescape(item[1]),
                        options,
                    )
                )
            mode = "forward"
    return cases


def all_cases() -> list[Any]:
    return spec_params([c for path in sorted(SPECS.glob("*.yaml")) for c in load_cases(path)])


CASES = all_cases()
_translators: dict[tuple[str, int], BrailleTranslator] = {}


def translator(case: Case) -> BrailleTranslator:
    key = (case.language, case.grade)
    if key not in _translators:
        _translators[key] = BrailleTranslator(case.grade, language=case.language)
    return _translators[key]


def shown(case: Case, cells: tuple[int, ...]) -> str:
    if case.display and case.display.startswith("unicode"):
        return to_unicode(cells).replace("\u2800", " ")
    return translator(case).ascii_of(cells)


# German's tables declare a fourth emphasis class after italic, underline and bold.
_EMPHASIS = {**EMPHASIS, "downgrade": 8}


def typeform_of(case: Case) -> list[int] | None:
    spec = case.options.get("typeform")
    if not spec:
        return None
    forms = [0] * len(case.text)
    for name, marks in spec.items():
        for i, mark in enumerate(marks[: len(case.text)]):
            if mark != " ":
                forms[i] |= _EMPHASIS[name]
    return forms


def test_every_language_spec_was_read() -> None:
    specs = {p.values[0].spec for p in CASES}
    assert specs == {p.stem for p in SPECS.glob("*.yaml")}
    assert {p.values[0].language for p in CASES} >= {"de", "fr", "pl", "pt", "nl", "hi", "da"}
    assert len(CASES) > 3000


@pytest.mark.parametrize("path", sorted(SPECS.glob("*.yaml")), ids=lambda p: p.stem)
def test_language_row_picks_the_table_liblouis_tests(path: Path) -> None:
    case = load_cases(path)[0]
    assert case.language in languages.LANGUAGES
    chosen = BrailleTranslator(case.grade, language=case.language).table
    if case.expected_table:
        assert chosen == case.expected_table


@pytest.mark.parametrize("case", CASES)
def test_liblouis_language_spec(case: Case) -> None:
    t = translator(case)
    if case.mode in ("forward", "bothDirections"):
        result = t.translate(case.text, typeform=typeform_of(case))
        assert shown(case, result.cells) == case.braille
        # per-word slices equal the in-context translation (blanks between words aside), also
        # where liblouis writes cells for a space (German "3 %": the unit's cells go to "%")
        sliced = tuple(c for w in result.words for c in w.cells)
        assert sliced == tuple(c for c in result.cells if c != 0)
    if case.mode == "backward":
        assert t.back_translate(case.text).text == case.braille
    if case.mode == "bothDirections":
        assert t.back_translate(case.braille).text == case.text
