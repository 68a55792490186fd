"""The accessible Textual interface (and, in :mod:`app.plain`, its line-by-line twin).

Only Textual code lives here: the app, its screens, widgets, key bindings and messages. What the
interface drives (the reading session, profiles, the clinician's side) is in :mod:`app.reading`.
"""
