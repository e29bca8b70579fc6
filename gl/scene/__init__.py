"""Scenes: what a scene is (``gl.scene.model``), how scene and mesh files become one
(``gl.scene.loading``), and the primitive shapes they are built from
(``gl.scene.primitives``)."""
