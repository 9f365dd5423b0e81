"""The symbolic stage: Routh reduction (:mod:`.routh`), the involution and Fix(Φ)
(:mod:`.involution`), the theorem's bounds (:mod:`.theorem`, plain Python) and bounded sympy
helpers (:mod:`.tools`). Nothing is imported here, so :mod:`.theorem` costs no sympy import.
"""
