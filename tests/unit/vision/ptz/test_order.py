from __future__ import annotations

from vision.boxes import Box, Word, text_of
from vision.ptz.order import restore_column_order

PITCH = 48


def _column(name: str, x0: int, x1: int, first_row: int, rows: int) -> list[tuple[str, Box]]:
    """One line per row: two words, "<name><row>a <name><row>b", across the column."""
    out = []
    mid = (x0 + x1) // 2
    for r in range(first_row, first_row + rows):
        y = 700 + r * PITCH
        out.append((f"{name}{r}a", Box(x0, y, mid - x0 - 10, 40)))
        out.append((f"{name}{r}b", Box(mid, y, x1 - mid, 40)))
    return out


def _as_read(*runs: list[tuple[str, Box]]) -> tuple[list[Word], list[Box]]:
    """Words in the order Tesseract gave them: each run's lines numbered on from the last."""
    words, boxes, line = [], [], 0
    for run in runs:
        for i, (text, box) in enumerate(run):
            if i and i % 2 == 0:
                line += 1
            words.append(Word(text, box, 90.0, line))
            boxes.append(box)
        line += 1
    return words, boxes


def _lines(words: list[Word]) -> list[str]:
    return text_of(words).splitlines()


def test_a_column_read_after_the_next_one_is_put_back() -> None:
    # Column 1 cut in two at row 30 (by a caption between the columns, say): Tesseract reads
    # its top, then all of column 2, then its bottom.
    top = _column("L", 830, 1780, 0, 30)
    bottom = _column("L", 830, 1780, 30, 12)
    right = _column("R", 1860, 2810, 0, 42)
    words, boxes = _as_read(top, right, bottom)
    fixed, fixed_boxes = restore_column_order(words, boxes)
    lines = _lines(fixed)
    assert lines[29] == "L29a L29b" and lines[30] == "L30a L30b"
    assert lines[42] == "R0a R0b" and lines[-1] == "R41a R41b"
    assert len(fixed) == len(words) and len(fixed_boxes) == len(boxes)
    # Each word keeps its own box.
    assert {(w.text, b) for w, b in zip(fixed, fixed_boxes, strict=True)} == {
        (w.text, b) for w, b in zip(words, boxes, strict=True)
    }


def test_what_continues_straight_below_the_moved_part_goes_with_it() -> None:
    # Column 2 narrows beside a photograph and widens again below it (as 8087_054.3B's does);
    # Tesseract reads its lower part, from the narrow stretch on, after the caption.
    top = _column("L", 830, 1780, 0, 30)
    bottom = _column("L", 830, 1780, 30, 12)
    right = _column("R", 1860, 2810, 0, 10) + _column("Q", 2100, 2810, 10, 20)
    caption = _column("C", 1650, 2000, 45, 1)
    narrow = _column("N", 2100, 2810, 30, 4)
    wide = _column("W", 1860, 2810, 34, 8)
    words, boxes = _as_read(top, right, caption, bottom, narrow, wide)
    lines = _lines(restore_column_order(words, boxes)[0])
    assert lines[29] == "L29a L29b" and lines[30] == "L30a L30b"
    at = lines.index("Q29a Q29b")
    assert lines[at + 1] == "N30a N30b" and lines[at + 5] == "W34a W34b"


def test_tesseracts_order_is_kept_where_it_holds_together() -> None:
    words, boxes = _as_read(_column("L", 830, 1780, 0, 40), _column("R", 1860, 2810, 0, 40))
    assert restore_column_order(words, boxes) == (words, boxes)


def test_a_short_line_out_of_place_is_left_alone() -> None:
    # A paragraph's last line read after the next line: Tesseract's own small muddle, and two
    # lines are no column; nothing is moved.
    col = _column("L", 830, 1780, 0, 20)
    stray = [("end.", Box(830, 700 + 20 * PITCH, 120, 40))]
    words, boxes = _as_read(col[:20], col[24:], stray, col[20:24])
    assert _lines(restore_column_order(words, boxes)[0]) == _lines(words)


def test_a_headline_across_the_columns_is_not_taken_for_a_continuation() -> None:
    left = _column("L", 830, 1780, 0, 20)
    right = _column("R", 1860, 2810, 0, 20)
    headline = _column("H", 830, 2810, 20, 3)  # just below column 1, but twice as wide
    words, boxes = _as_read(left, right, headline)
    assert _lines(restore_column_order(words, boxes)[0]) == _lines(words)


def test_no_words() -> None:
    assert restore_column_order([], []) == ([], [])


def test_a_speck_joined_to_a_line_does_not_hide_the_column() -> None:
    # Tesseract read two lines of column 1, the whole of column 2, then the rest of column 1;
    # the second line begins with a speck from the table far to its left.
    head = _column("L", 830, 1780, 0, 2)
    speck = ("es", Box(217, 700 + PITCH, 40, 40))
    head = [*head[:2], speck, *head[2:]]
    rest = _column("L", 830, 1780, 2, 40)
    right = _column("R", 1860, 2810, 0, 42)
    words, boxes = [], []
    line = 0
    for run in (head[:2], head[2:], *[right[i : i + 2] for i in range(0, len(right), 2)]):
        for text, box in run:
            words.append(Word(text, box, 90.0, line))
            boxes.append(box)
        line += 1
    for i in range(0, len(rest), 2):
        for text, box in rest[i : i + 2]:
            words.append(Word(text, box, 90.0, line))
            boxes.append(box)
        line += 1
    lines = _lines(restore_column_order(words, boxes)[0])
    assert lines[1] == "es L1a L1b" and lines[2] == "L2a L2b"
    assert lines[42] == "R0a R0b"


def test_a_bar_between_words_is_the_pronoun_i() -> None:
    from vision.ptz.order import mend_capital_i

    def line(n: int, *texts: str) -> list[Word]:
        return [Word(t, Box(100 * i, 50 * n, 80, 40), 80.0, n) for i, t in enumerate(texts)]

    words = [
        *line(0, "One", "question", "|", "asked", "every", "official", "[", "met"),
        *line(1, "the", "lazy", "dog", "|"),  # a bar at a line's end: a mark, not a word
        *line(2, "jumped", "|", "The", "fox"),  # before a capital: left alone
    ]
    text = text_of(mend_capital_i(words)).splitlines()
    assert text == [
        "One question I asked every official I met",
        "the lazy dog |",
        "jumped | The fox",
    ]
