"""Families of periodic orbits over Fix(Φ) and over parameters (docs/math.md §9).

:mod:`.member` is one member: its point and what ``simulate`` measures there, as plain data.
"""
