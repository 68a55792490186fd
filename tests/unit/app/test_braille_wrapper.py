from __future__ import annotations

from app.braille import BrailleTranslator


def test_grade2_contracts_and_marks_capitals_in_context() -> None:
    t = BrailleTranslator(grade=2)
    result = t.translate("The cat and the dog")
    words = {w.text: w.unicode for w in result.words}
    assert words["The"] == "⠠⠮"  # capital sign + 'the' contraction
    assert words["and"] == "⠯"
    assert words["cat"] == "⠉⠁⠞"


def test_numbers_carry_the_numeric_indicator_when_sliced() -> None:
    words = BrailleTranslator(grade=2).translate_words("page 12 now")
    assert [w.text for w in words] == ["page", "12", "now"]
    assert words[1].unicode == "⠼⠁⠃"


def test_grade1_spells_out() -> None:
    assert BrailleTranslator(grade=1).translate("and").unicode == "⠁⠝⠙"


def test_empty_text() -> None:
    assert BrailleTranslator().translate("").cells == ()
