"""Widgets of the Finger-Eye TUI."""
