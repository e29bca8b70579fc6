"""SSAO Inspector: the command line and the Qt inspector around the ``gl`` engine."""

__version__ = "0.1.0"
