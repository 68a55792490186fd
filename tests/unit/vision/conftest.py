"""A page model of the shared 640x480 test page, built once (Tesseract reads it in ~0.5 s)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import SCANS
from vision.image_io import load_image
from vision.ocr import best_engine
from vision.page_model import PageModel, build_page_model


@pytest.fixture(scope="session")
def phototest_page() -> np.ndarray:
    return load_image(SCANS / "phototest.tif")


@pytest.fixture(scope="session")
def phototest_model(phototest_page: np.ndarray) -> PageModel:
    engine = best_engine()
    try:
        return build_page_model(phototest_page, engine)
    finally:
        engine.close()
