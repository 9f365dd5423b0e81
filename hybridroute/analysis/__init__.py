"""What ``simulate`` measures and may claim: :mod:`.simulate` (the run), :mod:`.result` (the
result and its JSON), :mod:`.verdict` (thresholds and the stability verdict), :mod:`.notes`
(the prose). Nothing is imported here, so that the numeric core can use :mod:`.verdict` alone.
"""
