"""The seeds' experiments, each a function returning an :class:`ExperimentResult`."""
