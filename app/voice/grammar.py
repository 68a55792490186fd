"""The JSGF grammar and the pronunciation dictionary of the voice commands.

One utterance (one stretch of speech between pauses) is one command phrase, or one word of a
*garbage* list: common English words that are not commands. Out-of-vocabulary speech then has
something better to match than the nearest command, and the recogniser rejects an utterance whose
best command scores too far below the best garbage word (see :mod:`app.voice.recognizer`).
Garbage words that sound like a command (homophones such as "too" for "two", or one sound away
such as "let" for "left") are left out, or they would swallow real commands.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

from app.voice.commands import phrases, vocabulary

# Accent variants measured on real speakers, in cmudict's phone set. "three" said as "s-ree"
# (a common realisation for speakers whose first language has no "th") was heard as "slower" or
# "stop" without it.
EXTRA_PRONUNCIATIONS: dict[str, tuple[str, ...]] = {
    "three": ("S AA R IY",),
}

# Common English words, varied in length and sound, none of them a command word.
GARBAGE_CANDIDATES = """
the a an is are was be been have has had do does did this these those you he she we they me him
her us them my your our their what which who whose when where why how all any some many much
most other such only own same so than too very can will just should
hello hi hey thank sorry okay oh well like know think want need see look make take get give tell
ask work call try feel leave put mean keep let begin seem help talk turn show hear play run live
believe bring happen write sit stand lose pay meet include set learn change lead understand
watch follow create allow add spend grow open walk win offer remember love consider appear buy
serve die send expect build stay fall cut reach kill remain
time year people way day man woman child world life hand part place case week company system
program question government number night point home water room mother area money story fact
month lot study book eye job business issue side kind head house service friend father power
hour game end member law car city community name president team minute idea kid body
information face others office door health person art war history party result morning reason
research girl guy moment air teacher force education
good new first last long great little old big high different small large early young important
few public bad able
about after against because before between during from into over under with without through
around also maybe never always often today tomorrow yesterday here there
music weather window computer telephone banana coffee table chair dinner
""".split()  # noqa: SIM905 (a word list reads better as text)


def cmudict_path() -> Path:
    from pocketsphinx import get_model_path

    return Path(get_model_path()) / "en-us" / "cmudict-en-us.dict"


def acoustic_model_path() -> Path:
    from pocketsphinx import get_model_path

    return Path(get_model_path()) / "en-us" / "en-us"


@functools.lru_cache(maxsize=1)
def _cmudict() -> dict[str, tuple[str, ...]]:
    # only the words this grammar can use: all 135,000 entries would cost tens of megabytes
    wanted = set(vocabulary()) | set(GARBAGE_CANDIDATES)
    prons: dict[str, list[str]] = {}
    with cmudict_path().open(encoding="utf-8") as f:
        for line in f:
            head, _, rest = line.partition(" ")
            word = re.sub(r"\(\d+\)$", "", head)
            if word in wanted and rest.strip():
                prons.setdefault(word, []).append(" ".join(rest.split()))
    return {w: tuple(p) for w, p in prons.items()}


def pronunciations(word: str) -> tuple[str, ...]:
    found = _cmudict().get(word, ())
    return found + tuple(p for p in EXTRA_PRONUNCIATIONS.get(word, ()) if p not in found)


def _edit_distance(a: list[str], b: list[str]) -> int:
    row = list(range(len(b) + 1))
    for i, x in enumerate(a, start=1):
        prev, row[0] = row[0], i
        for j, y in enumerate(b, start=1):
            prev, row[j] = row[j], min(row[j] + 1, row[j - 1] + 1, prev + (x != y))
    return row[-1]


@functools.lru_cache(maxsize=1)
def garbage_words() -> tuple[str, ...]:
    """Garbage words that are in cmudict, not command words, and not near-homophones of one."""
    commands = set(vocabulary())
    command_prons = [p.split() for w in commands for p in pronunciations(w)]
    chosen = []
    for word in dict.fromkeys(GARBAGE_CANDIDATES):
        if word in commands or not pronunciations(word):
            continue
        if any(
            _edit_distance(p.split(), c) <= 1 for p in pronunciations(word) for c in command_prons
        ):
            continue
        chosen.append(word)
    return tuple(chosen)


def jsgf(answers: bool = True) -> str:
    """The grammar: one command phrase or one garbage word per utterance.

    ``answers=False`` leaves out "yes", "no" and the other answers (the grammar while no question
    is asked). The garbage words are the same in both, so rejection does not change with it.
    """
    commands = " | ".join(phrases(answers))
    garbage = " | ".join(garbage_words())
    return (
        "#JSGF V1.0;\n"
        "grammar fingereye;\n"
        f"<command> = {commands};\n"
        f"<garbage> = {garbage};\n"
        "public <utterance> = <command> | <garbage>;\n"
    )


def dictionary() -> str:
    """The pronunciation dictionary of every word the grammar uses (cmudict's format)."""
    lines = []
    for word in (*vocabulary(), *garbage_words()):
        prons = pronunciations(word)
        if not prons:
            raise LookupError(f"no pronunciation for {word!r} in {cmudict_path()}")
        for i, pron in enumerate(prons):
            lines.append(f"{word if i == 0 else f'{word}({i + 1})'} {pron}")
    return "\n".join(lines) + "\n"
