"""A study across many gloves: each device's session log pushed to one PostgreSQL server.

The device stays offline-first (its SQLite log is the record, reading never waits for the
network); :mod:`app.study.sync` copies new rows to the study server, :mod:`app.study.report`
reads the server back per participant and week. See docs/study.md.
"""
