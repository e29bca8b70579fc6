"""SSAO Inspector's engine: scenes, sample rays, GL passes, the pipeline, the shaders' CPU twins
and the references. A map of its modules is in docs/pages/how-it-works.md.

Nothing in this package imports Qt or pyqtgraph (tests/test_layers.py checks it): the same
engine runs headless through EGL and inside the inspector's QOpenGLWidget.
"""
