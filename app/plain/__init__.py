"""The plain mode: the TUI's line-by-line twin for screen-reader and braille-terminal users."""
