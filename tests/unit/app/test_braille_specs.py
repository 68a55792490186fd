"""liblouis 3.24's own braille test specs (YAML), run through the one wrapper, app.braille.

The specs are liblouis' tests/braille-specs (see tests/data/README.md). They are read the way
liblouis' lou_checkyaml reads them: in document order, so a later ``flags:`` or ``tests:`` key
does not overwrite an earlier one, and ``flags`` hold for the next ``tests`` block only;
strings use liblouis' backslash escapes; ``xfail`` cases are the ones liblouis itself expects
to fail, and a pass there is an error, as in liblouis.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
import yaml

from app.braille import EMPHASIS, BrailleTranslator
from drivers.cells import to_unicode
from tests.conftest import DATA

SPECS = DATA / "braille"

# The table each spec asks for (its __assert-match) -> the wrapper's (code, grade).
# en_US.tbl is en-us-g2.ctb plus the braille-patterns fallback (EBAE grade 2).
TABLE_CODES = {
    "en-ueb-g1.ctb": ("ueb", 1),
    "en-ueb-g2.ctb": ("ueb", 2),
    "en_US.tbl": ("ebae", 2),
    "en-us-g2.ctb": ("ebae", 2),
}


@dataclass
class Case:
    spec: str
    number: int
    code: str
    grade: int
    display: str | None
    mode: str  # forward | backward | bothDirections
    text: str
    braille: str
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def id(self) -> str:
        return f"{self.spec}:{self.number}:{self.mode}:{self.text[:30]}"


_ESCAPE = re.compile(r"\\(x[0-9a-fA-F]{4}|y[0-9a-fA-F]{5}|z[0-9a-fA-F]{8}|.)")
_SIMPLE = {"\\": "\\", "s": " ", "t": "\t", "n": "\n", "r": "\r", "f": "\f", "v": "\v", "e": "\x1b"}


def unescape(value: str) -> str:
    """liblouis' extended escapes (\\xhhhh, \\yhhhhh, \\zhhhhhhhh, \\s, \\\\ ...)."""

    def one(m: re.Match[str]) -> str:
        esc = m.group(1)
        if len(esc) > 1:
            return chr(int(esc[1:], 16))
        return _SIMPLE.get(esc, "\\" + esc)

    return _ESCAPE.sub(one, value)


def _py(node: yaml.Node) -> Any:
    if isinstance(node, yaml.ScalarNode):
        return node.value
    if isinstance(node, yaml.SequenceNode):
        return [_py(n) for n in node.value]
    assert isinstance(node, yaml.MappingNode)
    return {_py(k): _py(v) for k, v in node.value}


def load_cases(path: Path) -> list[Case]:
    root = yaml.compose(path.read_text(encoding="utf-8"))
    assert isinstance(root, yaml.MappingNode)
    display = None
    code, grade = "ueb", 2
    mode = "forward"
    cases: list[Case] = []
    for key_node, value_node in root.value:  # document order, duplicate keys kept
        key = key_node.value
        if key == "display":
            display = value_node.value
        elif key == "table":
            table = _py(value_node)
            code, grade = TABLE_CODES[table["__assert-match"].split()[0]]
        elif key == "flags":
            mode = _py(value_node).get("testmode", "forward")
        elif key == "tests":
            for item in _py(value_node):
                options = item[2] if len(item) > 2 else {}
                cases.append(
                    Case(
                        path.stem,
                        len(cases) + 1,
                        code,
                        grade,
                        display,
                        mode,
                        unescape(item[0]),
                        unescape(item[1]),
                        options,
                    )
                )
            mode = "forward"  # as in lou_checkyaml: flags apply to the next tests block only
    return cases


def spec_params(cases: list[Any]) -> list[Any]:
    """The cases as pytest params: a spec's own ``xfail`` is a strict xfail here."""
    params = []
    for case in cases:
        marks = []
        xfail = case.options.get("xfail")
        if xfail and str(xfail).lower() != "false":
            marks.append(
                pytest.mark.xfail(reason="liblouis 3.24 expects this to fail", strict=True)
            )
        params.append(pytest.param(case, id=case.id, marks=marks))
    return params


def all_cases() -> list[Any]:
    return spec_params([c for path in sorted(SPECS.glob("*.yaml")) for c in load_cases(path)])


def typeform_of(case: Case) -> list[int] | None:
    spec = case.options.get("typeform")
    if not spec:
        return None
    forms = [0] * len(case.text)
    for name, marks in spec.items():
        bit = EMPHASIS[name]
        for i, mark in enumerate(marks[: len(case.text)]):
            if mark != " ":
                forms[i] |= bit
    return forms


_translators: dict[tuple[str, int], BrailleTranslator] = {}


def translator(case: Case) -> BrailleTranslator:
    key = (case.code, case.grade)
    if key not in _translators:
        _translators[key] = BrailleTranslator(case.grade, case.code)
    return _translators[key]


def shown(case: Case, cells: tuple[int, ...]) -> str:
    """Cells as the spec writes them: its display (Unicode without blank) or the table's ASCII."""
    if case.display and case.display.startswith("unicode"):
        return to_unicode(cells).replace("\u2800", " ")
    return translator(case).ascii_of(cells)


CASES = all_cases()


def test_every_spec_file_was_read() -> None:
    specs = {p.values[0].spec for p in CASES}
    assert specs == {p.stem for p in SPECS.glob("*.yaml")}
    assert len(CASES) > 400


@pytest.mark.parametrize("case", CASES)
def test_liblouis_spec(case: Case) -> None:
    t = translator(case)
    if case.mode in ("forward", "bothDirections"):
        result = t.translate(case.text, typeform=typeform_of(case))
        assert shown(case, result.cells) == case.braille
        if "inputPos" in case.options:
            assert list(result.input_pos) == [int(p) for p in case.options["inputPos"]]
        if "outputPos" in case.options:
            assert list(result.output_pos) == [int(p) for p in case.options["outputPos"]]
    if case.mode == "backward":  # the first column is then the braille typed, the second text
        assert t.back_translate(case.text).text == case.braille
    if case.mode == "bothDirections":
        assert t.back_translate(case.braille).text == case.text
