"""The controllers: who plans the fleet, one module (or package) each.

Each module declares its ``UNIT`` (``unit.py``: its names, checks, constants, state, plan,
take-over of a warm fleet); ``registry.py`` lists them and holds the one dispatch the tick
loop (``tick.py``) calls. ``docs/architecture.md`` walks through adding one.
"""
