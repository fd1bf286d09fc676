"""The camera views of E MuJoCo tasks of one kind drawn in one GL context (one MjrContext: the tasks' models come
from the same scene.xml, so their meshes and textures are the same), each task with its own MjvScene, so what a
view shows comes from that task's model and data alone.

Two modes. Exact (default): each view drawn at the framebuffer's origin and read back alone; the images are the
task's own observe(), bit for bit (test_task_batch). One-read: a grid of W x H viewports in one offscreen
framebuffer (at most MAX_BUFFER pixels wide, sized on a copy of the model: the tasks' own offwidth/offheight stay),
one mjr_render per viewport and one mjr_readPixels for all. Off the origin llvmpipe's window coordinates round
differently: measured up to 1 of 255 on a few edge pixels (conveyance, E >= 8) and 1.6e-5 m of depth (grasp).

Measured on llvmpipe (bench/bench_mujoco_batch.py): a read-back of 64 x 64 costs ~6 us; the ~230 us "read-back"
of a frame is the wait for the rasterizer (glFinish), and most of a frame is mjr_render's per-geom work on the
calling thread (tessellated builtin shapes), which no framebuffer layout removes. Sharing one context saves the
per-task context switch and thread hand-off: 1.0-1.4 x at E = 8-16 (the bench's table, README).

Depth tasks are drawn as mujoco.Renderer draws for depth (flat segment colours, no lighting: cheaper) and only the
depth buffer is read back, converted as mujoco.Renderer converts it (reverse-Z to metres in float64, then
float32); RGB tasks read back colour only.
"""
import copy
import math
from typing import List, Sequence

import mujoco
import numpy as np
from mujoco import gl_context

MAX_BUFFER = 4096  # pixels: the widest framebuffer the grid uses (GL guarantees 4096 at least on GL 3 hardware)
MAX_GEOM = 10000   # as mujoco.Renderer: a scene that could hold more would drop geoms silently


class BatchRenderer:
    """Draws the camera views of `tasks` (MujocoTask instances of one scene, camera, size and encoding)."""

    def __init__(self, tasks: Sequence, one_read: bool = False):
        if not tasks:
            raise ValueError('BatchRenderer: no tasks')
        first = tasks[0]

        def kind(t):
            return t.scene, t.camera, t.width, t.height, t.encoding
        for t in tasks[1:]:
            if kind(t) != kind(first):
                raise ValueError(f'BatchRenderer: {t.name} ({t.scene}, {t.camera}, {t.width}x{t.height}, '
                                 f'{t.encoding}) differs from {first.name}: one batch renders one kind of task')
        self.tasks, self.one_read = list(tasks), bool(one_read)
        self.width, self.height, self.depth = first.width, first.height, first.encoding == 'depth'
        self.cols = max(1, min(len(tasks), MAX_BUFFER // self.width)) if one_read else 1
        self.rows = math.ceil(len(tasks) / self.cols) if one_read else 1
        buffer_w, buffer_h = self.cols * self.width, self.rows * self.height
        model = copy.copy(first.model)  # the tasks' models keep their own offscreen size
        model.vis.global_.offwidth, model.vis.global_.offheight = buffer_w, buffer_h
        self._gl = gl_context.GLContext(buffer_w, buffer_h)
        self._gl.make_current()
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._context)
        self._context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        if (self._context.offWidth, self._context.offHeight) != (buffer_w, buffer_h):
            raise RuntimeError(f'BatchRenderer: offscreen buffer {self._context.offWidth}x'
                               f'{self._context.offHeight}, asked for {buffer_w}x{buffer_h}')
        self._option = mujoco.MjvOption()
        self._scenes, self._cameras = [], []
        for t in self.tasks:
            scene = mujoco.MjvScene(t.model, maxgeom=MAX_GEOM)
            if self.depth:  # as mujoco.Renderer draws for depth: flat colours (more exact far away, and cheaper)
                scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
                scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
            camera = mujoco.MjvCamera()
            camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
            camera.fixedcamid = t.model.camera(t.camera).id
            self._scenes.append(scene)
            self._cameras.append(camera)
        extent = first.model.stat.extent
        self._znear = np.float32(first.model.vis.map.znear * extent)
        self._zfar = np.float32(first.model.vis.map.zfar * extent)

    def _cell(self, k: int) -> mujoco.MjrRect:
        row, col = divmod(k, self.cols)
        return mujoco.MjrRect(col * self.width, row * self.height, self.width, self.height)

    def render(self, indices: Sequence[int]) -> List[np.ndarray]:
        """The current views of tasks[i] for i in `indices`, in that order (each array its own copy)."""
        indices = list(indices)
        if not indices:
            return []
        w, h = self.width, self.height
        self._gl.make_current()
        if not self.one_read:
            return [self._render_one(i) for i in indices]
        for k, i in enumerate(indices):
            t = self.tasks[i]
            mujoco.mjv_updateScene(t.model, t.data, self._option, None, self._cameras[i],
                                   mujoco.mjtCatBit.mjCAT_ALL.value, self._scenes[i])
            mujoco.mjr_render(self._cell(k), self._scenes[i], self._context)
        rows = math.ceil(len(indices) / self.cols)
        cols = self.cols if rows > 1 else len(indices)
        rect = mujoco.MjrRect(0, 0, cols * w, rows * h)
        if self.depth:
            buffer = np.empty((rows * h, cols * w), np.float32)
            mujoco.mjr_readPixels(None, buffer, rect, self._context)
        else:
            buffer = np.empty((rows * h, cols * w, 3), np.uint8)
            mujoco.mjr_readPixels(buffer, None, rect, self._context)
        out = []
        for k, i in enumerate(indices):
            row, col = divmod(k, self.cols)
            # GL's rows run bottom-up: flip each cell as mujoco.Renderer flips its image
            img = np.ascontiguousarray(buffer[row * h:(row + 1) * h, col * w:(col + 1) * w][::-1])
            out.append(self._metres(img, self._scenes[i]) if self.depth else img)
        return out

    def _render_one(self, i: int) -> np.ndarray:
        t, scene = self.tasks[i], self._scenes[i]
        mujoco.mjv_updateScene(t.model, t.data, self._option, None, self._cameras[i], mujoco.mjtCatBit.mjCAT_ALL.value,
                               scene)
        rect = mujoco.MjrRect(0, 0, self.width, self.height)
        mujoco.mjr_render(rect, scene, self._context)
        if self.depth:
            buffer = np.empty((self.height, self.width), np.float32)
            mujoco.mjr_readPixels(None, buffer, rect, self._context)
            return self._metres(np.ascontiguousarray(buffer[::-1]), scene)
        buffer = np.empty((self.height, self.width, 3), np.uint8)
        mujoco.mjr_readPixels(buffer, None, rect, self._context)
        return np.ascontiguousarray(buffer[::-1])

    def _metres(self, z: np.ndarray, scene: mujoco.MjvScene) -> np.ndarray:
        """mujoco.Renderer's conversion of a reverse-Z depth buffer to metres, step for step (bit-exact)."""
        znear, zfar = self._znear, self._zfar
        z64 = z.astype(np.float64)
        if scene.camera[0].orthographic:
            z64 = zfar - z64 * (zfar - znear)
        else:
            c_coef = -(zfar + znear) / (zfar - znear)
            d_coef = -(np.float32(2) * zfar * znear) / (zfar - znear)
            c_coef = np.float32(-0.5) * c_coef - np.float32(0.5)
            d_coef = np.float32(-0.5) * d_coef
            z64 = d_coef / (z64 + c_coef)
        return z64.astype(np.float32)

    def close(self) -> None:
        if self._context is not None:
            with self._gl.as_current():
                self._context.free()
            self._context = None
            self._gl.free()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: B902 (interpreter shutdown: GL may be gone already)
            pass
