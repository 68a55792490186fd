"""Braille in context for followed words: each line translated once, cells looked up by word."""

from __future__ import annotations

from app.braille import BrailleTranslator
from app.reading.page import PageBraille
from drivers.cells import to_unicode
from tests.conftest import SCANS


def test_a_line_keeps_the_signs_that_span_its_words() -> None:
    t = BrailleTranslator()
    words = ["THE", "END", "OF", "IT"]
    in_line = [to_unicode(c) for c in t.translate_line_words(words)]
    alone = [to_unicode(t.translate(w).cells) for w in words]
    # A capitalised passage: one passage indicator before the first word, its terminator after
    # the last; words translated alone would each carry a word indicator instead.
    assert in_line == ["⠠⠠⠠⠮", "⠢⠙", "⠷", "⠭⠠⠄"]
    assert alone == ["⠠⠠⠮", "⠠⠠⠢⠙", "⠠⠠⠷", "⠠⠠⠭"]


def test_every_word_gets_an_entry_even_an_empty_one() -> None:
    cells = BrailleTranslator().translate_line_words(["This", "", "12"])
    assert [to_unicode(c) for c in cells] == ["⠠⠹", "", "⠼⠁⠃"]


def test_a_page_models_words_have_their_lines_braille() -> None:
    from vision.page_model import build_page_model_isolated

    model = build_page_model_isolated(SCANS / "phototest.tif")
    translator = BrailleTranslator()
    braille = PageBraille.from_model(model, translator)
    for line in model.lines:
        text = " ".join(model.words[w].text for w in line.word_ids)
        expected = [w.cells for w in translator.translate(text).words]
        assert [braille.cells(w) for w in line.word_ids] == expected
    first = model.lines[0].word_ids
    assert [model.words[w].text for w in first[:6]] == ["This", "is", "a", "lot", "of", "12"]
    assert to_unicode(braille.cells(first[0])) == "⠠⠹"
    assert to_unicode(braille.cells(first[5])) == "⠼⠁⠃"
