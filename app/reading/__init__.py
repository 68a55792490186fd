"""The application layer under every front end: the reading session, its outputs, profiles and the
clinician's side as the TUI, plain mode, the demo and `follow` use them (no Textual here)."""
