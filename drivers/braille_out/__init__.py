"""Braille outputs behind one interface: glove, BrlAPI display, terminal, recording, none."""
