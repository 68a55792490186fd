"""The profile's OCR engine: validated, stored, and added to databases made before it existed."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from profiles.db import connect, migrate
from profiles.errors import InvalidSetting
from profiles.model import Profile, describe
from profiles.store import COMPONENT, MIGRATIONS, ProfileStore


def test_ocr_engine_defaults_to_auto_and_refuses_unknown_engines() -> None:
    assert Profile(name="ann").ocr_engine == "auto"
    assert Profile(name="ann", ocr_engine="RapidOCR").ocr_engine == "rapidocr"
    with pytest.raises(InvalidSetting, match="ocr_engine must be one of auto, tesseract, rapidocr"):
        Profile(name="ann", ocr_engine="easyocr")
    assert describe("ocr_engine", "rapidocr") == "reading engine rapidocr"


def test_ocr_engine_is_stored_and_audited(tmp_path: Path) -> None:
    path = tmp_path / "fe.sqlite3"
    with ProfileStore.open(path) as store:
        store.create(Profile(name="ann"))
        store.update("ann", {"ocr_engine": "tesseract"})
    with ProfileStore.open(path) as store:
        assert store.get("ann").ocr_engine == "tesseract"
        change = store.history("ann")[-1]
        assert (change.setting, change.old_value, change.new_value) == (
            "ocr_engine",
            "auto",
            "tesseract",
        )


def test_a_database_from_before_the_setting_reads_with_auto(tmp_path: Path) -> None:
    path = tmp_path / "old.sqlite3"
    conn = connect(path)
    migrate(conn, COMPONENT, MIGRATIONS[:3])
    old = {k: v for k, v in Profile(name="bob", braille_grade=1).as_dict().items()}
    del old["ocr_engine"]
    del old["language"]  # a later migration (5) than the OCR engine's (4)
    old["electrode_gains"] = json.dumps(old["electrode_gains"])
    cols = ", ".join((*old, "created_at", "updated_at"))
    marks = ", ".join("?" for _ in range(len(old) + 2))
    now = time.time()
    with conn:
        conn.execute(f"INSERT INTO profiles ({cols}) VALUES ({marks})", (*old.values(), now, now))
    conn.close()
    with ProfileStore.open(path) as store:
        bob = store.get("bob")
    assert bob.braille_grade == 1 and bob.ocr_engine == "auto"
