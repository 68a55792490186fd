"""Benchmarks run by `fingereye bench NAME`; one module each with ``register(subparsers)``."""
