"""SSAO Inspector's engine: scenes, sample rays, GL passes, the pipeline and a CPU reference.

Nothing in this package imports Qt or pyqtgraph (tests/test_layers.py checks it): the same
engine runs headless through EGL and inside the inspector's QOpenGLWidget.
"""
