"""The drive in 3-D for a video frame: MuJoCo's offscreen renderer, an inset at the heads,
and the marks (target track, heads, rest outline) drawn into MuJoCo's scene.

The MJCF is not edited: the marks are added to the ``mjvScene`` at render time, as
square bars of a dozen triangles (a capsule has some two thousand).
"""

from __future__ import annotations

import math

import numpy as np

from adcs_mj.errors import OptionError
from adcs_mj.simulation.results import SimulationResult
from adcs_mj.viz.plan import Exaggeration, visual_pes

__all__ = ["head_colour", "add_sphere", "pose_scene"]


class _Joints:
    """qpos addresses of the joints the video moves (frame ones only when mounted)."""

    def __init__(self, model):
        import mujoco

        def adr(name):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            return None if j < 0 else int(model.jnt_qposadr[j])

        self.hda = [adr(n) for n in ("hda_x", "hda_y", "hda_theta")]
        self.arm = adr("arm_hinge")
        self.frame = [a for a in (adr(n) for n in ("frame_x", "frame_y", "frame_theta"))
                      if a is not None]
        if None in self.hda or self.arm is None:
            raise ValueError("the drive model lacks the joints hda_x, hda_y, hda_theta, "
                             "arm_hinge that the video moves")


_MARK_WIDTH = 0.8


def head_colour(on_track: bool) -> tuple:
    """RGBA of the head's mark: green on track, red off it (beyond the write fault)."""
    return (0.2, 1.0, 0.3, 1.0) if on_track else (1.0, 0.25, 0.2, 1.0)


def add_sphere(mj, scn, pos, radius: float, rgba) -> None:
    """A marker sphere (radius, m) added to an ``mjvScene``, if it has room."""
    if scn.ngeom >= scn.maxgeom:
        return
    mj.mjv_initGeom(scn.geoms[scn.ngeom], mj.mjtGeom.mjGEOM_SPHERE,
                    np.array([radius, 0, 0]), np.asarray(pos, dtype=float),
                    np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
    scn.ngeom += 1


def pose_scene(mj, m, d, renderer, camera, qpos) -> None:
    """Put ``d`` at ``qpos`` (positions only: kinematics, camera and lights) and update
    ``renderer``'s scene from it through ``camera``."""
    d.qpos[:] = qpos
    mj.mj_kinematics(m, d)
    mj.mj_camlight(m, d)
    renderer.update_scene(d, camera=camera)


class _Scene3D:
    """One model, two renderers (the drive, and an inset at the heads), extra marks.

    The inset looks straight down at the target track under the heads and turns with
    the HDA, so the track stays put in it and the heads' offset from the track -- the
    PES -- is what moves.
    """

    def __init__(self, result: SimulationResult, width: int, height: int, camera,
                 ex: Exaggeration):
        import mujoco

        from adcs_mj.physics.model import build_model
        from adcs_mj.viz.gl import make_renderer, select_backend

        select_backend()
        self.mj = mujoco
        m = build_model(result.config, frame=result.scenario.frame)
        # Faster, nearly identical look: shadows from the key light only, a smaller
        # shadow map, fewer samples, no reflections (the cost is in the shadow maps).
        m.vis.quality.shadowsize = 1024
        m.vis.quality.offsamples = 2
        if m.nlight > 1:
            m.light_castshadow[1:] = 0
        self.model = m
        self.data = mujoco.MjData(m)
        self.joints = _Joints(m)
        self._ex = ex
        self.width, self.height = width, height
        self.portrait = width / height < 1.15
        # inset side, pixels (even); none when the view is too small to hold one
        side = max(40, 2 * round(0.17 * min(width, height)))
        self.inset = side if side + 12 <= min(width, height) else 0
        x0 = 6 if self.portrait else width - side - 6
        self.inset_origin = (x0, height - side - 6)
        self.renderer = self.inset_renderer = None
        try:
            self.renderer = make_renderer(m, height, width)
            if self.inset:
                self.inset_renderer = make_renderer(m, self.inset, self.inset)
        except BaseException:
            self.close()
            raise
        self.camera = self._camera(camera, width / height)
        self.inset_camera = mujoco.MjvCamera()
        self.inset_camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.inset_camera.elevation = -89.0
        self._geometry(result)
        self._inset_buf = np.empty((self.inset, self.inset, 3), np.uint8)

    def close(self) -> None:
        for r in (self.renderer, self.inset_renderer):
            if r is not None:
                r.close()
        self.renderer = self.inset_renderer = None

    def _camera(self, camera, aspect: float):
        mj = self.mj
        if isinstance(camera, mj.MjvCamera):
            return camera
        if camera not in (None, "auto"):
            if mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_CAMERA, camera) < 0:
                names = [self.model.camera(i).name for i in range(self.model.ncam)]
                raise OptionError("camera", camera, f"'auto' or one of {names}")
            return camera
        # Free camera over the drive, tilted a little for depth, framing the frame
        # rails (+-0.093 m x +-0.12 m) with a margin; the long axis along the longer side.
        cam = mj.MjvCamera()
        cam.type = mj.mjtCamera.mjCAMERA_FREE
        cam.elevation = -72.0
        cam.azimuth = 90.0 if self.portrait else 0.0
        cam.lookat[:] = (0.0, 0.012, 0.0) if self.portrait else (0.012, 0.0, 0.0)
        half_w, half_h = (0.105, 0.135) if self.portrait else (0.135, 0.105)
        tan = math.tan(math.radians(self.model.vis.global_.fovy) / 2)
        cam.distance = 1.05 * max(half_h / tan, half_w / (tan * aspect)) + 0.02
        return cam

    def _geometry(self, result) -> None:
        """Track arc, head mark and rest outline in the HDA's frame, from the model."""
        mj, m = self.mj, self.model
        hda = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "hda")
        arm = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "arm")
        head = mj.mj_name2id(m, mj.mjtObj.mjOBJ_SITE, "head")
        self.hda_body, self.head_site = hda, head
        # the platter: the hda body's widest cylinder; the top one is the highest
        cyl = [g for g in range(m.ngeom) if m.geom_bodyid[g] == hda
               and m.geom_type[g] == mj.mjtGeom.mjGEOM_CYLINDER]
        rmax = max(m.geom_size[g][0] for g in cyl)
        top = max((g for g in cyl if m.geom_size[g][0] >= rmax - 1e-9),
                  key=lambda g: m.geom_pos[g][2])
        centre = m.geom_pos[top][:2].copy()
        z = m.geom_pos[top][2] + m.geom_size[top][1] + 2e-4
        # the target track: the circle about the spindle through the heads on target
        # (arm hinge at target / K_tpd)
        phi = result.scenario.target_tracks / result.config.servo.tracks_per_rad
        c, s = math.cos(phi), math.sin(phi)
        hx, hy = m.site_pos[head][:2]
        head_on = m.body_pos[arm][:2] + np.array([c * hx - s * hy, s * hx + c * hy])
        rel = head_on - centre
        radius, ang = float(np.hypot(*rel)), float(np.arctan2(rel[1], rel[0]))
        def arc(r, zz, half_rad, n):
            # chords of 0.1 rad or less: sag < 0.06 mm on a 49 mm track
            aa = ang + np.linspace(-half_rad, half_rad, n + 1)
            return np.column_stack([centre[0] + r * np.cos(aa), centre[1] + r * np.sin(aa),
                                    np.full(aa.size, zz)])

        # drawn on the platter in the drive view; above the arm in the inset (which looks
        # straight down, so nothing floats visibly and the arm hides nothing)
        self.head_mark_z = z + 2.0e-3
        zi = m.body_pos[arm][2] + max(
            m.geom_pos[g][2] + m.geom_size[g][2] for g in range(m.ngeom)
            if m.geom_bodyid[g] == arm) + 1e-3
        self.arc_local = arc(radius, z, 0.6, 12)
        self.inset_arcs = [arc(radius, zi, 0.27, 6)]
        # faint arcs where the heads are shown at PES = +-1 track
        ex = self._ex
        for pes in (-1.0, 1.0):
            p = phi + float(visual_pes(np.array([pes]), ex.head, ex.band_tracks)[0]) \
                / result.config.servo.tracks_per_rad
            c, s = math.cos(p), math.sin(p)
            hp = m.body_pos[arm][:2] + np.array([c * hx - s * hy, s * hx + c * hy])
            self.inset_arcs.append(arc(float(np.hypot(*(hp - centre))), zi, 0.27, 6))
        self.target_local = np.array([head_on[0], head_on[1], z])
        self.track_angle = ang  # direction spindle -> heads, rad (HDA frame)
        self.inset_mark_z = zi + 1e-3
        # the HDA casting's rest outline (its widest box), at the top of its walls
        boxes = [g for g in range(m.ngeom) if m.geom_bodyid[g] == hda
                 and m.geom_type[g] == mj.mjtGeom.mjGEOM_BOX]
        base = max(boxes, key=lambda g: m.geom_size[g][0] * m.geom_size[g][1])
        sx, sy = m.geom_size[base][:2]
        walls = [g for g in boxes
                 if m.geom_size[g][0] >= 0.9 * sx or m.geom_size[g][1] >= 0.9 * sy]
        zt = max(m.geom_pos[g][2] + m.geom_size[g][2] for g in walls) + 5e-4
        px, py = m.geom_pos[base][:2]
        self.rest_outline = np.array([[px - sx, py - sy, zt], [px + sx, py - sy, zt],
                                      [px + sx, py + sy, zt], [px - sx, py + sy, zt],
                                      [px - sx, py - sy, zt]])
        # inset field of view: the saturated head offset fits, with a margin
        self.inset_half_m = 0.012

    def _segment(self, scn, p0, p1, radius, rgba) -> None:
        """A mark from ``p0`` to ``p1``: a square bar, ``1.6 radius`` wide, ends overlapping.

        A box has 12 triangles; the capsule drawn here before had about two thousand
        (two hemispheres at the model's 28 slices), in each of the three passes of a
        shadowed render, and the marks cost more than the drive. The bars are 1-3 pixels
        wide on screen, where the capsule's lit core is what one sees: 0.8 of its
        diameter, which this width matches (mean pixel change 0.4 of 255).
        """
        mj = self.mj
        if scn.ngeom >= scn.maxgeom:
            return
        p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
        axis = p1 - p0
        length = float(np.linalg.norm(axis))
        if length == 0.0:
            return
        z = axis / length
        x = np.cross((0.0, 0.0, 1.0), z)  # a horizontal side, so the top face looks up
        nx = float(np.linalg.norm(x))
        x = x / nx if nx > 1e-9 else np.array([1.0, 0.0, 0.0])
        half = _MARK_WIDTH * radius
        mj.mjv_initGeom(scn.geoms[scn.ngeom], mj.mjtGeom.mjGEOM_BOX,
                        np.array([half, half, 0.5 * length + half]), 0.5 * (p0 + p1),
                        np.column_stack([x, np.cross(z, x), z]).ravel(),
                        np.asarray(rgba, dtype=np.float32))
        scn.ngeom += 1

    def _sphere(self, scn, pos, radius, rgba) -> None:
        add_sphere(self.mj, scn, pos, radius, rgba)

    def _polyline(self, scn, pts, radius, rgba) -> None:
        for p0, p1 in zip(pts[:-1], pts[1:], strict=True):
            self._segment(scn, p0, p1, radius, rgba)

    def _marks(self, scn, on_track: bool, inset: bool) -> None:
        d = self.data
        pos, mat = d.xpos[self.hda_body], d.xmat[self.hda_body].reshape(3, 3)
        hp = d.site_xpos[self.head_site].copy()
        colour = head_colour(on_track)
        if inset:
            track, *ones = self.inset_arcs
            for one in ones:
                self._polyline(scn, one @ mat.T + pos, 1.2e-4, (1.0, 1.0, 1.0, 0.5))
            self._polyline(scn, track @ mat.T + pos, 2.5e-4, (0.2, 1.0, 1.0, 1.0))
            hp[2] = pos[2] + self.inset_mark_z
            self._sphere(scn, hp, 8e-4, colour)
            return
        self._polyline(scn, self.arc_local @ mat.T + pos, 6e-4, (0.2, 1.0, 1.0, 1.0))
        self._polyline(scn, self.rest_outline, 6e-4, (1.0, 1.0, 1.0, 0.45))
        hp[2] = pos[2] + self.head_mark_z
        self._sphere(scn, hp, 2.2e-3, colour)

    def render(self, qpos: np.ndarray, on_track: bool, out: np.ndarray) -> np.ndarray:
        """Render the drive at ``qpos`` into ``out`` (height, width, 3), inset included."""
        mj, m, d = self.mj, self.model, self.data
        r = self.renderer
        pose_scene(mj, m, d, r, self.camera, qpos)
        r.scene.flags[mj.mjtRndFlag.mjRND_REFLECTION] = 0
        self._marks(r.scene, on_track, False)
        r.render(out=out)
        if not self.inset:
            return out

        # inset: straight down on the target track, turning with the HDA
        pos, mat = d.xpos[self.hda_body], d.xmat[self.hda_body].reshape(3, 3)
        cam = self.inset_camera
        cam.lookat[:] = mat @ self.target_local + pos
        hda_angle = math.atan2(mat[1, 0], mat[0, 0])
        cam.azimuth = math.degrees(self.track_angle + hda_angle)
        tan = math.tan(math.radians(m.vis.global_.fovy) / 2)
        cam.distance = self.inset_half_m / tan
        ri = self.inset_renderer
        ri.update_scene(d, camera=cam)
        ri.scene.flags[mj.mjtRndFlag.mjRND_REFLECTION] = 0
        ri.scene.flags[mj.mjtRndFlag.mjRND_SHADOW] = 0
        self._marks(ri.scene, on_track, True)
        ri.render(out=self._inset_buf)
        k, b = self.inset, 2
        x0, y0 = self.inset_origin
        out[y0 - b:y0 + k + b, x0 - b:x0 + k + b] = (235, 235, 235)
        out[y0:y0 + k, x0:x0 + k] = self._inset_buf
        return out
