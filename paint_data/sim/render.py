"""Offscreen rendering of transport scenes: MuJoCo's ``Renderer`` on recorded simulator states.

Rendering needs an OpenGL backend; on a headless machine set ``MUJOCO_GL=egl`` (Mesa EGL)
before Python starts. :class:`SceneRenderer` raises :class:`RenderError` (one line, naming
``MUJOCO_GL``) where none is available.

Cameras: ``follow`` (behind and above the payload, looking at it), ``top`` (straight down on
the payload; the view for teams), ``side`` (from the payload's left). Overlays: the partner's
planar force as a red arrow at the handle (length ``ARROW_M_PER_N`` per N), the estimate as a
yellow one when given, and a line of text (time, mass).
"""

from __future__ import annotations

import os
import warnings

import mujoco
import numpy as np

from paint_data.errors import PaintDataError

__all__ = ["SceneRenderer", "RenderError", "CAMERAS", "ARROW_M_PER_N"]

CAMERAS = ("follow", "top", "side")
ARROW_M_PER_N = 0.02  # 40 N draws an 0.8 m arrow
_FORCE_RGBA = (0.95, 0.1, 0.1, 1.0)
_ESTIMATE_RGBA = (1.0, 0.8, 0.0, 1.0)


class RenderError(PaintDataError):
    """Rendering is not possible here (no OpenGL backend) or was asked something invalid."""


# Why the first OpenGL context of this process could not be made, once it failed: GL back ends
# (GLFW without a display) abort the whole process on a second try (libc++abi "recursive
# initialization"), so later renderers fail with the first reason instead of trying again.
_NO_CONTEXT: str | None = None


class SceneRenderer:
    """Render frames of one model from simulator states.

    Args:
        model: the compiled scene (``TransportEnv.model`` or a replayed scene's).
        width, height: frame size (pixels).
        camera: one of :data:`CAMERAS`.
        distance_m: camera distance from the payload (m); None: 3.5 m for one robot, 5.5 m
            for a team.
    """

    def __init__(self, model: mujoco.MjModel, width: int = 640, height: int = 480,
                 camera: str = "follow", distance_m: float | None = None):
        if camera not in CAMERAS:
            raise RenderError(f"unknown --camera {camera!r}; choose one of {', '.join(CAMERAS)}")
        if width < 16 or height < 16:
            raise RenderError(f"--size must be at least 16x16 pixels, got {width}x{height}")
        model.vis.headlight.ambient[:] = 0.45  # the scene's own lights leave it dim
        model.vis.headlight.diffuse[:] = 0.6
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        global _NO_CONTEXT
        if _NO_CONTEXT is not None:
            raise RenderError(_NO_CONTEXT)
        try:
            with warnings.catch_warnings():  # GLFW warns before failing without a display
                warnings.simplefilter("ignore")
                self._renderer = mujoco.Renderer(model, height, width)
        except Exception as error:  # noqa: BLE001 - GL back ends fail with many error types
            backend = os.environ.get("MUJOCO_GL")
            _NO_CONTEXT = (
                f"cannot render: no OpenGL context ({type(error).__name__}: "
                f"{str(error).splitlines()[0] if str(error) else 'no detail'}); MUJOCO_GL is "
                f"{backend!r}: on a headless machine run with MUJOCO_GL=egl (Mesa EGL, Debian "
                "package libegl1) or MUJOCO_GL=osmesa")
            raise RenderError(_NO_CONTEXT) from None
        self.model, self.width, self.height, self.camera = model, width, height, camera
        self._data = mujoco.MjData(model)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        team = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "r1/body") >= 0
        self._camera.distance = distance_m if distance_m is not None else (5.5 if team else 3.5)
        self._payload_body = model.body("payload").id

    def close(self) -> None:
        self._renderer.close()

    def frame(self, qpos: np.ndarray, handle_pos: np.ndarray | None = None,
              force_world: np.ndarray | None = None, estimate_world: np.ndarray | None = None,
              text: str = "") -> np.ndarray:
        """(height, width, 3) uint8 image of the state ``qpos`` (nq,).

        Args:
            qpos: generalized positions.
            handle_pos: (3,) partner handle, world (m): where force arrows start.
            force_world: (3,) the partner's planar force, world frame (N).
            estimate_world: (3,) the estimated force, world frame (N).
            text: overlay line (drawn top left).
        """
        data = self._data
        data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, data)
        centre = data.xipos[self._payload_body]
        cam = self._camera
        cam.lookat[:] = centre
        base_yaw = _yaw_of_body(data.xmat[self._payload_body])
        if self.camera == "follow":
            cam.azimuth, cam.elevation = np.degrees(base_yaw) + 150.0, -25.0
        elif self.camera == "side":
            cam.azimuth, cam.elevation = np.degrees(base_yaw) + 90.0, -15.0
        else:
            cam.azimuth, cam.elevation = np.degrees(base_yaw), -89.0
        self._renderer.update_scene(data, cam)
        if handle_pos is not None:
            for force, rgba in ((force_world, _FORCE_RGBA), (estimate_world, _ESTIMATE_RGBA)):
                if force is not None:
                    self._arrow(np.asarray(handle_pos, float), np.asarray(force, float), rgba)
        image = self._renderer.render()
        return _draw_text(image, text) if text else image

    def _arrow(self, start: np.ndarray, force: np.ndarray, rgba) -> None:
        scene = self._renderer.scene
        planar = np.array([force[0], force[1], 0.0]) * ARROW_M_PER_N
        if np.linalg.norm(planar) < 1e-3 or scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3),
                            np.eye(3).ravel(), np.asarray(rgba, np.float32))
        top = start + np.array([0.0, 0.0, 0.05])
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, 0.04, top, top + planar)
        scene.ngeom += 1


def _yaw_of_body(xmat: np.ndarray) -> float:
    return float(np.arctan2(xmat[3], xmat[0]))


def _draw_text(image: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw  # pillow comes with matplotlib

    picture = Image.fromarray(image)
    draw = ImageDraw.Draw(picture)
    draw.rectangle((0, 0, 8 + 7 * len(text), 18), fill=(0, 0, 0))
    draw.text((4, 3), text, fill=(255, 255, 255))
    return np.asarray(picture)
