"""Benchmarks: one module per figure, each with ``main() -> dict`` and runnable alone as
``python -m benchmarks.NAME`` (prints one JSON document, writes nothing else)."""
