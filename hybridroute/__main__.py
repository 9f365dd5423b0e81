"""``python -m hybridroute``: the same as the ``hybridroute`` command."""

from hybridroute.cli.entry import main

main()
