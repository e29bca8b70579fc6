"""The application: the main window that puts the models, the viewport and the docks
together, its keys and status bar, and the ``gui`` command."""
