"""The package version, in a module of its own so that every layer can read it without
importing the package face (:mod:`spheroid` re-exports it as ``spheroid.__version__``)."""

__version__ = "0.1.0"
