"""One module per section of a scenario file, each owning its keys, defaults and checks.

The reader (:mod:`dropsim.io.scenario_reader`) dispatches over them; the typed field reader
they share is :mod:`dropsim.io.fields`. The map of sections to modules is in
``docs/reference/design.md``.
"""
