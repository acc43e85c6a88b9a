"""The pybullet simulation of one episode: true world, Turtlebot 2, depth sensor.

Owns one pybullet DIRECT client per `Simulator` (every call names its
`physicsClientId`, so simulators in one process never share state), the static
world as one concave triangle mesh, the robot body in kinematic or dynamic mode,
the Kinect-like planar scan and per-step contact detection. The scan's rays are
cast by `sim/raycast.py` against the same solids in the sensor plane
(`sensor.raycast=compiled`, the default) or by pybullet's ray test on the mesh
(`sensor.raycast=pybullet`).

Contact detection is exact to pybullet's cylinder-vs-mesh distance, but the
pybullet query is skipped while the robot provably cannot touch anything: the
planar distance from a disc to fixed geometry shrinks by at most the distance
the disc travels, so after any lower bound b on the clearance (from
`ClearanceMap` or from a previous pybullet distance query) the next b metres of
travel need no query at all.
"""

from __future__ import annotations

import ctypes
import math
import os
import sys
import tempfile

import numpy as np

from navtuner_cli.errors import NavTunerError
from navtuner_cli.sim.geometry import (
    ClearanceMap,
    inside_footprints,
    solid_rectangles,
    world_mesh,
)
from navtuner_cli.sim.raycast import RayCaster
from navtuner_cli.spec import RobotSpec, SensorSpec
from navtuner_cli.worlds.base import World

WALL_HEIGHT = 1.0  # [m]; above the robot and the sensor plane
QUERY_DISTANCE = 0.05  # range of the pybullet distance query [m]
SKIP_MARGIN = 0.005  # clearance kept in reserve for pybullet's own rounding [m]
CONTACT_TOLERANCE = 0.0  # a pybullet distance at or below this is a contact [m]
DYNAMIC_SUBSTEPS = 5  # physics steps per robot.dt in dynamic mode
WHEEL_TORQUE = 2.0  # motor torque limit per wheel [N m]; well above what the limits need

# Collision groups: rays see only the world; the robot touches world and floor.
_GROUP_WORLD, _GROUP_ROBOT, _GROUP_FLOOR = 1, 2, 4


_banner_silenced = False


def connect_direct():
    """(pybullet, client id) of a new DIRECT client. pybullet's C code prints a
    `pybullet build time: ...` line straight to the process's standard error at its
    import or first connection (in every worker too); file descriptors 1 and 2 point
    at /dev/null for those two calls, once per process, so the line never reaches the
    user. Errors still reach the caller as exceptions."""
    global _banner_silenced
    if _banner_silenced:
        import pybullet

        return pybullet, pybullet.connect(pybullet.DIRECT)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in (1, 2)]
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            for fd in (1, 2):
                os.dup2(devnull, fd)
        finally:
            os.close(devnull)
        import pybullet

        cid = pybullet.connect(pybullet.DIRECT)
        # Anything C buffered on the way goes out while it still leads nowhere.
        ctypes.CDLL(None).fflush(None)
        _banner_silenced = True
    finally:
        for fd, old in zip((1, 2), saved, strict=True):
            os.dup2(old, fd)
            os.close(old)
    return pybullet, cid


def _clamp(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def _wrap(a: float) -> float:
    """Angle in (-pi, pi]."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


_decref = ctypes.pythonapi.Py_DecRef
_decref.argtypes = [ctypes.py_object]
_decref.restype = None


def _mesh_shape(p, verts: np.ndarray, idx: np.ndarray, cid: int) -> int:
    """`createCollisionShape(GEOM_MESH)` of (V, 3) vertices and flat triangle indices.

    pybullet 3.2.7 takes references to the vertex list, to each vertex row and to the
    index list it is given and never releases them, so every world built leaked its
    mesh as Python lists (about 1 MB per maze episode). The references the call
    added are released here, counted per object, so a pybullet without the leak is
    left alone. pybullet has copied the data by then and does not use the lists again.
    """
    vl = verts.tolist()
    il = idx.tolist()
    objs = [vl, il, *vl]
    before = [sys.getrefcount(o) for o in objs]
    shape = p.createCollisionShape(p.GEOM_MESH, vertices=vl, indices=il, physicsClientId=cid)
    for o, b in zip(objs, before, strict=True):
        for _ in range(sys.getrefcount(o) - b):
            _decref(o)
    return shape


class Simulator:
    """Ground-truth simulation of the robot in a `World` (true map: walls - holes + obstacles)."""

    def __init__(
        self, world: World, robot: RobotSpec, sensor: SensorSpec, *, contact_skip: bool = True
    ):
        """`contact_skip=False` asks pybullet at every step (reference for verification)."""
        if robot.mode not in ("kinematic", "dynamic"):
            raise NavTunerError(f"robot.mode must be kinematic or dynamic, not {robot.mode!r}")
        if sensor.rays < 1:
            raise NavTunerError(f"sensor.rays must be positive, not {sensor.rays}")
        if robot.dt <= 0.0:
            raise NavTunerError(f"robot.dt must be positive, not {robot.dt}")
        self.world = world
        self.robot = robot
        self.sensor = sensor
        self.dynamic = robot.mode == "dynamic"
        self._cid = -1
        p, self._cid = connect_direct()
        self._p = p
        cid = self._cid

        holes = getattr(world, "holes", None)
        self.rects = solid_rectangles(world.walls, holes)
        # Side faces only: a robot can only get inside a solid through its sides,
        # which ends the episode first; `reset` checks a pose inside a solid itself.
        verts, idx = world_mesh(self.rects, world.obstacles, WALL_HEIGHT, caps=False)
        self.clearance = ClearanceMap(self.rects, world.obstacles, world.bounds)
        if len(idx):
            shape = _mesh_shape(p, verts, idx, cid)
            self._world_id = p.createMultiBody(0.0, shape, physicsClientId=cid)
            p.setCollisionFilterGroupMask(self._world_id, -1, _GROUP_WORLD, -1, physicsClientId=cid)
        else:
            self._world_id = -1

        if self.dynamic:
            self._build_dynamic()
        else:
            shape = p.createCollisionShape(
                p.GEOM_CYLINDER, radius=robot.radius, height=robot.height, physicsClientId=cid
            )
            # Mass 0: the body is placed, never simulated; distance queries ignore mass.
            self._robot_id = p.createMultiBody(0.0, shape, physicsClientId=cid)
            self._body_z = 0.5 * robot.height
            self._robot_links = [-1]
        for link in self._robot_links:
            p.setCollisionFilterGroupMask(
                self._robot_id, link, _GROUP_ROBOT, _GROUP_WORLD | _GROUP_FLOOR, physicsClientId=cid
            )

        fov = math.radians(sensor.fov_deg)
        n = int(sensor.rays)
        # Column centres, uniform in angle.
        self.scan_angles = -0.5 * fov + (np.arange(n) + 0.5) * (fov / n)
        self._cos_a = np.cos(self.scan_angles)
        self._sin_a = np.sin(self.scan_angles)
        self._ray_len = float(min(sensor.range_max, sensor.clip))
        self._invalid = float(sensor.range_max) + 1.0
        self._z_sensor = float(robot.sensor_height)
        if sensor.raycast not in ("compiled", "pybullet"):
            raise NavTunerError(
                f"sensor.raycast must be compiled or pybullet, not {sensor.raycast!r}"
            )
        self._caster = (
            RayCaster(self.rects, world.obstacles, self.scan_angles)
            if sensor.raycast == "compiled"
            else None
        )

        self.contact_skip = bool(contact_skip)
        self.contact_queries = 0  # pybullet distance queries made (cost accounting)
        self.reset()

    def _build_dynamic(self) -> None:
        from navtuner_cli.sim.urdf import base_height, turtlebot_urdf

        p, cid, robot = self._p, self._cid, self.robot
        p.setGravity(0.0, 0.0, -9.81, physicsClientId=cid)
        p.setPhysicsEngineParameter(
            fixedTimeStep=robot.dt / DYNAMIC_SUBSTEPS, numSubSteps=0, physicsClientId=cid
        )
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        self._floor_id = p.createMultiBody(0.0, plane, physicsClientId=cid)
        p.setCollisionFilterGroupMask(
            self._floor_id, -1, _GROUP_FLOOR, _GROUP_ROBOT, physicsClientId=cid
        )
        p.changeDynamics(self._floor_id, -1, lateralFriction=1.0, physicsClientId=cid)
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix="turtlebot2_")
        try:
            with os.fdopen(fd, "w") as f:
                f.write(turtlebot_urdf(robot))
            self._robot_id = p.loadURDF(
                path, flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid
            )
        finally:
            os.unlink(path)
        self._body_z = base_height(robot)
        joints = {
            p.getJointInfo(self._robot_id, j, physicsClientId=cid)[1].decode(): j
            for j in range(p.getNumJoints(self._robot_id, physicsClientId=cid))
        }
        self._wheels = [joints["left_wheel_joint"], joints["right_wheel_joint"]]
        self._robot_links = [-1, *joints.values()]
        for name, j in joints.items():
            wheel = name.endswith("wheel_joint")
            p.changeDynamics(
                self._robot_id,
                j,
                lateralFriction=1.0 if wheel else 0.0,
                rollingFriction=0.0,
                spinningFriction=0.0,
                physicsClientId=cid,
            )
        # Free the wheels from pybullet's default velocity motors before ours take over.
        p.setJointMotorControlArray(
            self._robot_id, self._wheels, p.VELOCITY_CONTROL, forces=[0.0, 0.0], physicsClientId=cid
        )

    # ------------------------------------------------------------------ state

    @property
    def pose(self) -> np.ndarray:
        """(3,) ground-truth x, y [m], yaw [rad]."""
        return np.array([self._x, self._y, self._th])

    @property
    def velocity(self) -> np.ndarray:
        """(2,) measured forward speed v [m/s] and yaw rate w [rad/s]."""
        return np.array([self._v_meas, self._w_meas])

    @property
    def collided(self) -> bool:
        return self._collided

    def reset(self, pose=None) -> None:
        """Robot to `world.start` (or `pose`), at rest, time 0; collision cleared and re-checked."""
        x, y, th = self.world.start if pose is None else pose
        self._x, self._y, self._th = float(x), float(y), _wrap(float(th))
        self._v = self._w = 0.0  # limiter state: last commanded (limited) velocities
        self._v_meas = self._w_meas = 0.0
        self.time = 0.0
        self._travel = 0.0  # planar distance travelled since reset [m]
        self._safe_travel = -1.0  # no contact possible while _travel < this
        self._collided = False
        p, cid = self._p, self._cid
        p.resetBasePositionAndOrientation(
            self._robot_id, self._body_position(), self._quat(), physicsClientId=cid
        )
        if self.dynamic:
            p.resetBaseVelocity(self._robot_id, [0, 0, 0], [0, 0, 0], physicsClientId=cid)
            for j in self._wheels:
                p.resetJointState(self._robot_id, j, 0.0, 0.0, physicsClientId=cid)
        self._collided = self._check_contact() or inside_footprints(
            self._x, self._y, self.rects, self.world.obstacles
        )

    def _body_position(self) -> list[float]:
        return [self._x, self._y, self._body_z]

    def _quat(self) -> list[float]:
        return [0.0, 0.0, math.sin(0.5 * self._th), math.cos(0.5 * self._th)]

    # ------------------------------------------------------------------ contact

    def _check_contact(self) -> bool:
        """True when the robot touches the static world at its current pose."""
        if self._travel < self._safe_travel or self._world_id < 0:
            return False
        if self.contact_skip:
            bound = self.clearance.at(self._x, self._y) - self.robot.radius - SKIP_MARGIN
            if bound > 0.0:
                self._safe_travel = self._travel + bound
                return False
        p, cid = self._p, self._cid
        if not self.dynamic:
            p.resetBasePositionAndOrientation(
                self._robot_id, self._body_position(), self._quat(), physicsClientId=cid
            )
        self.contact_queries += 1
        pts = p.getClosestPoints(
            self._robot_id, self._world_id, QUERY_DISTANCE, physicsClientId=cid
        )
        d = QUERY_DISTANCE
        for pt in pts:
            if pt[8] < d:
                d = pt[8]
        if d <= CONTACT_TOLERANCE:
            return True
        if self.contact_skip:
            self._safe_travel = self._travel + d - SKIP_MARGIN
        return False

    # ------------------------------------------------------------------ motion

    def step(self, v_cmd: float, w_cmd: float, n: int = 1) -> bool:
        """Advance `n` steps of robot.dt under the velocity and acceleration limits.

        Returns True if the robot is in collision; stepping stops at the first
        colliding step, and a collided robot stays put until `reset`.
        """
        if self._collided:
            return True
        if not (math.isfinite(v_cmd) and math.isfinite(w_cmd)):
            raise ValueError(f"non-finite velocity command ({v_cmd}, {w_cmd})")
        rb = self.robot
        v_target = _clamp(float(v_cmd), rb.min_v, rb.max_v)
        w_target = _clamp(float(w_cmd), -rb.max_w, rb.max_w)
        if self.dynamic:
            return self._step_dynamic(v_target, w_target, n)
        self._kinematic(v_target, w_target, n)
        return self._collided

    def drive(
        self, v_cmd: float, w_cmd: float, n: int, goal_xy, tol: float
    ) -> tuple[str, list[float]]:
        """Up to `n` steps of (v_cmd, w_cmd), stopping at a collision or once the robot
        centre is within `tol` of `goal_xy`; ("collision" | "success" | "", the planar
        length [m] of each step taken, in order).

        The same floats as `n` calls of `step(v_cmd, w_cmd, 1)` with the position
        checked after each: a step's length and the goal distance are numpy's
        (libm) hypot of the coordinate differences, which Python's math.hypot can
        miss by an ulp, so math.hypot only rules out steps far from the goal.
        """
        if self._collided:
            return "collision", []
        gx, gy = float(goal_xy[0]), float(goal_xy[1])
        near = float(tol) + 1e-9  # far above math.hypot's error against libm's
        hyp = np.hypot
        dxs: list[float] = []
        dys: list[float] = []
        outcome = ""
        if self.dynamic:
            for _ in range(n):
                x0, y0 = self._x, self._y
                collided = self.step(v_cmd, w_cmd, 1)
                dxs.append(self._x - x0)
                dys.append(self._y - y0)
                if collided:
                    outcome = "collision"
                    break
                dx, dy = self._x - gx, self._y - gy
                if math.hypot(dx, dy) <= near and hyp(dx, dy) <= tol:
                    outcome = "success"
                    break
            return outcome, hyp(dxs, dys).tolist()
        if not (math.isfinite(v_cmd) and math.isfinite(w_cmd)):
            raise ValueError(f"non-finite velocity command ({v_cmd}, {w_cmd})")
        rb = self.robot
        v_target = _clamp(float(v_cmd), rb.min_v, rb.max_v)
        w_target = _clamp(float(w_cmd), -rb.max_w, rb.max_w)
        outcome = self._kinematic(v_target, w_target, n, (gx, gy), tol, (dxs, dys))
        return outcome, hyp(dxs, dys).tolist()

    def _kinematic(self, v_target, w_target, n, goal=None, tol=0.0, steps=None) -> str:
        """`n` kinematic steps toward the clamped targets (the body of `step` and
        `drive`), stopping at a collision or, with `goal`, within `tol` of it; appends
        each step's (dx, dy) to the lists `steps` when given. Returns "collision",
        "success" or ""."""
        rb = self.robot
        dt = rb.dt
        dv_max, dw_max = rb.acc_v * dt, rb.acc_w * dt
        v, w = self._v, self._w
        x, y, th = self._x, self._y, self._th
        sin, cos, wrap = math.sin, math.cos, _wrap
        if goal is not None:
            gx, gy = goal
            near = float(tol) + 1e-9  # far above math.hypot's error against libm's
            hyp = np.hypot
        outcome = ""
        for _ in range(n):
            v = _clamp(v_target, v - dv_max, v + dv_max)
            w = _clamp(w_target, w - dw_max, w + dw_max)
            x0, y0 = x, y
            # Exact unicycle arc for constant (v, w) over the step.
            if abs(w) > 1e-9:
                th1 = th + w * dt
                r = v / w
                x += r * (sin(th1) - sin(th))
                y -= r * (cos(th1) - cos(th))
                th = wrap(th1)
            else:
                x += v * dt * cos(th)
                y += v * dt * sin(th)
            self.time += dt
            self._travel += abs(v) * dt
            if steps is not None:
                steps[0].append(x - x0)
                steps[1].append(y - y0)
            if self._travel >= self._safe_travel:
                self._x, self._y, self._th = x, y, th
                if self._check_contact():
                    self._collided = True
                    outcome = "collision"
                    break
            if goal is not None:
                dx, dy = x - gx, y - gy
                if math.hypot(dx, dy) <= near and hyp(dx, dy) <= tol:
                    outcome = "success"
                    break
        self._x, self._y, self._th = x, y, th
        self._v = self._v_meas = v
        self._w = self._w_meas = w
        # The kinematic body is placed in pybullet by each contact query that needs it.
        return outcome

    def _step_dynamic(self, v_target: float, w_target: float, n: int) -> bool:
        p, cid, rb = self._p, self._cid, self.robot
        dt = rb.dt
        dv_max, dw_max = rb.acc_v * dt, rb.acc_w * dt
        half_track, wr = 0.5 * rb.wheel_separation, rb.wheel_radius
        for _ in range(n):
            self._v = _clamp(v_target, self._v - dv_max, self._v + dv_max)
            self._w = _clamp(w_target, self._w - dw_max, self._w + dw_max)
            wl = (self._v - self._w * half_track) / wr
            wrr = (self._v + self._w * half_track) / wr
            p.setJointMotorControlArray(
                self._robot_id,
                self._wheels,
                p.VELOCITY_CONTROL,
                targetVelocities=[wl, wrr],
                forces=[WHEEL_TORQUE, WHEEL_TORQUE],
                physicsClientId=cid,
            )
            for _ in range(DYNAMIC_SUBSTEPS):
                p.stepSimulation(physicsClientId=cid)
            self.time += dt
            pos, quat = p.getBasePositionAndOrientation(self._robot_id, physicsClientId=cid)
            lin, ang = p.getBaseVelocity(self._robot_id, physicsClientId=cid)
            x0, y0 = self._x, self._y
            self._x, self._y = pos[0], pos[1]
            # Yaw from the quaternion (z-y-x convention).
            qx, qy, qz, qw = quat
            self._th = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            self._v_meas = lin[0] * math.cos(self._th) + lin[1] * math.sin(self._th)
            self._w_meas = ang[2]
            self._travel += math.hypot(self._x - x0, self._y - y0)
            if self._travel >= self._safe_travel and self._check_contact():
                self._collided = True
                break
        return self._collided

    # ------------------------------------------------------------------ sensing

    def scan(self) -> np.ndarray:
        """(rays,) planar ranges [m] from the robot centre at `scan_angles`.

        No return within range_max (or a return closer than range_min, which
        the depth camera cannot resolve) reads range_max + 1.
        """
        if self._caster is not None:
            ranges = self._caster.cast(self._x, self._y, self._th, self._ray_len)
            valid = (ranges >= self.sensor.range_min) & (ranges <= self.sensor.range_max)
            return np.where(valid, ranges, self._invalid)
        c, s = math.cos(self._th), math.sin(self._th)
        L = self._ray_len
        n = len(self.scan_angles)
        ends = np.empty((n, 3))
        ends[:, 0] = self._x + L * (c * self._cos_a - s * self._sin_a)
        ends[:, 1] = self._y + L * (s * self._cos_a + c * self._sin_a)
        ends[:, 2] = self._z_sensor
        origin = [self._x, self._y, self._z_sensor]
        hits = self._p.rayTestBatch(
            [origin] * n,
            ends.tolist(),
            numThreads=1,
            collisionFilterMask=_GROUP_WORLD,
            physicsClientId=self._cid,
        )
        ranges = np.fromiter((h[2] for h in hits), dtype=float, count=n) * L
        hit = np.fromiter((h[0] >= 0 for h in hits), dtype=bool, count=n)
        valid = hit & (ranges >= self.sensor.range_min) & (ranges <= self.sensor.range_max)
        return np.where(valid, ranges, self._invalid)

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        """Disconnect the pybullet client (idempotent)."""
        if getattr(self, "_cid", -1) >= 0:
            try:
                self._p.disconnect(physicsClientId=self._cid)
            except Exception:  # noqa: BLE001 - the client may already be gone at exit
                pass
            self._cid = -1

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()
