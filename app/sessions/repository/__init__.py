"""The storage seam of the session log: every SQL statement of the sessions package lives here.

The rest of :mod:`app.sessions` (the writer, the store, the exports, the clinician functions)
and the study sync call these modules and never write SQL themselves; this package is the
SQLite implementation the device uses (``app/study`` holds the study server's PostgreSQL side).

- :mod:`.log`: the writer's batches (sessions, samples, words, events, comfort, adverse events).
- :mod:`.reads`: the store's queries (lists, summaries, one session, series for charts).
- :mod:`.exports`: the CSV and JSON exports' queries (SQLite formats the rows itself).
- :mod:`.clinician`: the PIN, the audit trail, limits, calibrations, recognition tests.
- :mod:`.sync`: what the study sync reads (each stream after a sequence) and notes.
"""
