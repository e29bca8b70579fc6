"""The user's own SSAO shader: read and recognised (shader.py), probed (probes.py), and made
a technique of its own at run time (technique.py, its passes in passes.py), beside the
registered ones. It sits above the techniques: the user's technique is measured against
the assignment's reference, the hemisphere technique following the assignment's text."""
