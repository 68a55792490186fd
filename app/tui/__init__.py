"""The accessible Textual interface (and, in :mod:`app.plain`, its line-by-line twin).

Everything the interface drives goes through the thin seams in :mod:`app.tui.backend`,
:mod:`app.tui.profiles` and :mod:`app.tui.clinician`, so the real presenter, glove, follower,
profile store and clinician sessions plug in without touching the screens.
"""
