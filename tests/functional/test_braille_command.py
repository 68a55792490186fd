"""`fingereye braille`: what a user typing it gets."""

from __future__ import annotations

from tests.cli_helpers import fingereye


def test_json_has_braille_cells_and_words_in_context() -> None:
    run = fingereye("braille", "The cat and 12 dogs", "--json")
    assert run.code == 0, run.err
    doc = run.json()
    assert doc["braille"] == "⠠⠮⠀⠉⠁⠞⠀⠯⠀⠼⠁⠃⠀⠙⠕⠛⠎"
    assert doc["cells"][:2] == [0x20, 0x2E]  # capital sign, 'the'
    words = {w["text"]: w["braille"] for w in doc["words"]}
    assert words == {"The": "⠠⠮", "cat": "⠉⠁⠞", "and": "⠯", "12": "⠼⠁⠃", "dogs": "⠙⠕⠛⠎"}


def test_grade_1_and_ebae() -> None:
    assert fingereye("braille", "and", "--grade", "1", "--json").json()["braille"] == "⠁⠝⠙"
    # EBAE keeps the 'ble' contraction UEB dropped: able -> a + ble sign.
    ebae = fingereye("braille", "table", "--code", "ebae", "--json").json()["braille"]
    ueb = fingereye("braille", "table", "--json").json()["braille"]
    assert (ebae, ueb) == ("⠞⠁⠼", "⠞⠁⠃⠇⠑")


def test_back_translation_of_typed_braille() -> None:
    assert fingereye("braille", ",! cat", "--back").out.strip() == "The cat"
    doc = fingereye("braille", "⠠⠮ ⠉⠁⠞", "--back", "--json").json()
    assert doc["text"] == "The cat"


def test_empty_stdin_is_bad_input() -> None:
    run = fingereye("braille", "-", "--ascii")
    assert run.code == 5 and "no text" in run.err and "Traceback" not in run.err


def test_bad_grade_is_usage() -> None:
    run = fingereye("braille", "x", "--grade", "3")
    assert run.code == 2 and "Traceback" not in run.err
