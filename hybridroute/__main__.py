"""``python -m hybridroute``: the same as the ``hybridroute`` command."""

from hybridroute.cli.main import main

main()
