"""The TUI's screens: Reading, Profiles, Comfort, Clinician (PIN) and Help."""
