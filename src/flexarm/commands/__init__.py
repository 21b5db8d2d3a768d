"""One module per sub-command of the ``flexarm`` command line (see :mod:`flexarm.cli`)."""
