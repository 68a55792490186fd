"""`fingereye braille TEXT`: text to braille (or typed braille back to text) with liblouis."""

from __future__ import annotations

import argparse
import sys

from app.braille import BrailleTranslator
from app.errors import BadInput, ExitCode, UsageError
from app.languages import add_lang_argument, checked
from app.output import emit_json, say
from drivers.cells import to_unicode


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "braille",
        help="translate text to braille (or braille back to text)",
        description="Translate TEXT to braille in context, line by line, and slice it per word.",
    )
    p.add_argument("text", metavar="TEXT", help="text to translate; '-' reads standard input")
    p.add_argument("--grade", type=int, choices=[1, 2], default=2, help="braille grade")
    p.add_argument("--code", choices=["ueb", "ebae"], default="ueb", help="braille code")
    p.add_argument(
        "--back",
        action="store_true",
        help="TEXT is braille (Unicode or braille ASCII, as typed): translate it back to text",
    )
    p.add_argument("--ascii", action="store_true", help="also show braille ASCII")
    p.add_argument(
        "--cells", type=int, metavar="N",
        help="lay each line out on rows of N cells (a display's length): words wider than a row "
        "are broken at the language's legal hyphenation points",
    )  # fmt: skip
    add_lang_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(handler=run)


MAX_TEXT_CHARS = 200_000  # a long chapter; translation is linear, about 2 s per 100k on a PC


def _read_text(arg: str) -> str:
    if arg == "-":
        raw = sys.stdin.buffer.read(MAX_TEXT_CHARS * 4 + 1)
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise BadInput("standard input is not UTF-8 text") from None
    else:
        text = arg
    if len(text) > MAX_TEXT_CHARS:
        raise BadInput(f"the text is over {MAX_TEXT_CHARS} characters: translate it in parts")
    if not text.strip():
        raise BadInput("no text to translate")
    return text


def run(args: argparse.Namespace) -> ExitCode:
    text = _read_text(args.text)
    translator = BrailleTranslator(args.grade, args.code, checked(args.lang))
    if args.back:
        return _back(translator, text, args)
    if args.cells is not None:
        return _rows(translator, text, args)
    lines = text.splitlines()
    braille_lines: list[str] = []
    ascii_lines: list[str] = []
    cells: list[int] = []
    words: list[dict[str, object]] = []
    for line_no, line in enumerate(lines):
        # Each line in context so indicators and contractions are what the reader would get.
        result = translator.translate(line)
        braille_lines.append(result.unicode)
        ascii_lines.append(translator.ascii_of(result.cells))
        if line_no:
            cells.append(0)  # a blank cell between lines, as the per-line stream has
        cells.extend(result.cells)
        for w in result.words:
            words.append(
                {
                    "text": w.text,
                    "braille": w.unicode,
                    "cells": list(w.cells),
                    "line": line_no + 1,
                    "start": w.start,
                }
            )
    if args.json:
        doc: dict[str, object] = {
            "braille": "\n".join(braille_lines),
            "cells": cells,
            "words": words,
            "grade": args.grade,
            "code": args.code,
            "language": translator.language,
            "table": translator.table,
        }
        if args.ascii:
            doc["ascii"] = "\n".join(ascii_lines)
        emit_json(doc)
        return ExitCode.OK
    for braille, ascii_line in zip(braille_lines, ascii_lines, strict=True):
        say(braille)
        if args.ascii:
            say(ascii_line)
    return ExitCode.OK


def _back(translator: BrailleTranslator, text: str, args: argparse.Namespace) -> ExitCode:
    out_lines: list[str] = []
    all_cells: list[int] = []
    for line in text.splitlines():
        try:
            result = translator.back_translate(line)
        except UsageError as exc:
            raise BadInput(str(exc)) from exc
        out_lines.append(result.text)
        all_cells.extend(result.cells)
    if args.json:
        emit_json(
            {
                "text": "\n".join(out_lines),
                "braille": to_unicode(all_cells),
                "cells": all_cells,
                "grade": args.grade,
                "code": args.code,
                "table": translator.table,
            }
        )
    else:
        for line in out_lines:
            say(line)
    return ExitCode.OK


def _rows(translator: BrailleTranslator, text: str, args: argparse.Namespace) -> ExitCode:
    from app.hyphenation import layout_cells

    if not 4 <= args.cells <= 200:
        raise BadInput(f"--cells {args.cells} is outside 4-200")
    rows = [
        row
        for line in text.splitlines()
        for row in layout_cells(translator.translate(line), args.cells, translator.language)
    ]
    if args.json:
        emit_json(
            {
                "cells_per_row": args.cells,
                "rows": [{"braille": to_unicode(r.cells), "text": r.text} for r in rows],
                "language": translator.language,
                "table": translator.table,
            }
        )
        return ExitCode.OK
    for r in rows:
        say(to_unicode(r.cells))
    return ExitCode.OK
