"""The default scene's own frame as another renderer would write it (Blender's multilayer
EXR: distance along the view axis with the background at 1e10, world-space normals, the
AO pass, the first row at the top), for the replay and convention tests."""

from __future__ import annotations

import numpy as np
import pytest

from gl.camera import Camera
from gl.references import raytraced_visibility
from gl.settings import SSAOSettings

from .conftest import render_buffers

OpenEXR = pytest.importorskip("OpenEXR")
SIZE = (160, 120)


def write_exr(path, channels: dict[str, np.ndarray]) -> None:
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {k: np.ascontiguousarray(v, np.float32)
                               for k, v in channels.items()}) as exr:
        exr.write(str(path))


def camera_toml(camera: Camera) -> str:
    return camera.as_toml()


def native_frame(folder):
    """The default scene rendered natively (hemisphere and GTAO visibility, the truth), and
    written into ``folder`` as Blender would write it (shot.exr, shot.toml)."""
    from gl.context import create_headless_context
    from gl.pipeline import Pipeline
    from gl.scene.loading import load_scene
    from gl.techniques import technique

    scene = load_scene()
    ctx = create_headless_context()
    with ctx:
        pipeline = Pipeline(ctx, scene, SSAOSettings(), SIZE)
        b = render_buffers(pipeline, ("position", "normal", "visibility"))
        pipeline.settings = technique("gtao").configure(SSAOSettings(technique="gtao"))
        gtao = render_buffers(pipeline, ("visibility",))["visibility"]
        pipeline.release()
    ctx.release()
    position, normal = b["position"][..., :3], b["normal"][..., :3]
    truth = raytraced_visibility(scene, scene.camera, position, normal, 0.1, 256)
    covered = position[..., 2] != 0
    to_world = np.linalg.inv(scene.camera.view())[:3, :3]
    channels = {"ViewLayer.Depth.Z": np.where(covered, -position[..., 2], 1e10),
                "ViewLayer.AO.R": truth, "ViewLayer.AO.G": truth, "ViewLayer.AO.B": truth}
    world_normal = normal @ to_world.T
    for i, c in enumerate("XYZ"):
        channels[f"ViewLayer.Normal.{c}"] = world_normal[..., i]
    for c in "RGBA":
        channels[f"ViewLayer.Combined.{c}"] = np.full(covered.shape, 0.5)
    write_exr(folder / "shot.exr", channels)
    (folder / "shot.toml").write_text('[frame]\nfile = "shot.exr"\nao_radius = 0.1\n\n'
                                      + camera_toml(scene.camera))
    return {"scene": scene, "folder": folder, "position": position, "normal": normal,
            "visibility": b["visibility"], "gtao": gtao, "truth": truth}
