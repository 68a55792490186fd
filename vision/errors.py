"""Exceptions of the vision package."""

from __future__ import annotations


class VisionError(Exception):
    """Root of every vision error."""


class BadImage(VisionError):
    """An image that is missing, unreadable, corrupt or empty."""


class MissingOcrEngine(VisionError):
    """Tesseract (or its language data) is not installed."""
