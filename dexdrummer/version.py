"""The package's version, in a module of its own so that any layer can read it without importing
the package root (whose lazy API hook the import contract would count as an import of the top layer)."""

__version__ = "0.1.0"
