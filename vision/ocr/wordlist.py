"""Tesseract's own dictionary for a language: the word list inside its traineddata, as a set.

Each ``LANG.traineddata`` carries the language's word list (a DAWG, 12k words in Hindi to 390k
in Polish, hyphenated compounds included: ``grand-mère``, ``Baden-Württemberg``). Debian's
``tesseract-ocr`` ships the two programs that unpack it, ``combine_tessdata -e`` (the DAWG and its
character set) and ``dawg2wordlist`` (one word a line). The list is written once to a cache
folder, keyed by the traineddata's size and time, and read from there afterwards.
"""

from __future__ import annotations

import logging
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

from vision.ocr.base import find_tessdata

log = logging.getLogger(__name__)

TIMEOUT_S = 60.0  # unpacking the largest list took 1.2 s on a loaded 2-core PC


def wordlist_path(
    tesseract_lang: str, cache_dir: Path, tessdata: Path | None = None
) -> Path | None:
    """The cached word list of a Tesseract language, unpacked first if needed; None if it cannot be
    (no traineddata, no word DAWG in it, or the programs missing: one logged line)."""
    data = (tessdata or find_tessdata()) / f"{tesseract_lang}.traineddata"
    if not data.is_file():
        return None
    stat = data.stat()
    target = cache_dir / f"{tesseract_lang}-{stat.st_size}-{int(stat.st_mtime)}.words"
    if target.is_file():
        return target
    combine, dawg2 = shutil.which("combine_tessdata"), shutil.which("dawg2wordlist")
    if combine is None or dawg2 is None:
        log.warning("Tesseract's combine_tessdata/dawg2wordlist are missing: no word list")
        return None
    cache_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=cache_dir) as tmp:
        dawg = Path(tmp) / f"{tesseract_lang}.lstm-word-dawg"  # the suffix names the part
        charset = Path(tmp) / f"{tesseract_lang}.lstm-unicharset"
        out = Path(tmp) / "words"
        try:
            subprocess.run(
                [combine, "-e", str(data), str(dawg), str(charset)],
                capture_output=True, timeout=TIMEOUT_S, check=False,
            )  # fmt: skip
            if not dawg.is_file() or not charset.is_file():
                log.warning("%s has no word list", data.name)
                return None
            subprocess.run(
                [dawg2, str(charset), str(dawg), str(out)],
                capture_output=True, timeout=TIMEOUT_S, check=False,
            )  # fmt: skip
        except (OSError, subprocess.TimeoutExpired) as exc:
            log.warning("could not unpack the word list of %s: %s", data.name, exc)
            return None
        if not out.is_file() or out.stat().st_size == 0:
            log.warning("could not unpack the word list of %s", data.name)
            return None
        out.replace(target)
    return target


@lru_cache(maxsize=4)
def _load(path: Path) -> frozenset[str]:
    with path.open(encoding="utf-8", errors="replace") as f:
        return frozenset(line.strip().casefold() for line in f if line.strip())


def tesseract_words(
    tesseract_lang: str, cache_dir: Path, tessdata: Path | None = None
) -> frozenset[str] | None:
    """The words of a Tesseract language, case-folded; None when its list cannot be had.

    A process unpacks and reads each language's list once, whatever the cache folder."""
    data = (tessdata or find_tessdata()) / f"{tesseract_lang}.traineddata"
    try:
        stat = data.stat()
    except OSError:
        return None
    key = (str(data), stat.st_size, int(stat.st_mtime))
    if key not in _read:
        path = wordlist_path(tesseract_lang, cache_dir, tessdata)
        if path is None:
            return None
        _read[key] = _load(path)
    return _read[key]


_read: dict[tuple[str, int, int], frozenset[str]] = {}
