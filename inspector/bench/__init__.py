"""The bench as an engine: what it measures (config.py), its run on one GL context
(run.py) and its result as text (report.py). The ``bench`` command (inspector/commands/
bench.py) parses, runs and prints; the window's accuracy model runs the same grid; neither
is above the other."""
