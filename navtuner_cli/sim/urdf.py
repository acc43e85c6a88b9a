"""URDF of the Turtlebot 2-like robot used in dynamic mode, written from a RobotSpec.

Kobuki layout: two driven wheels on a common axle through the base centre, one
front and one rear caster (frictionless spheres), a cylindrical body of the
footprint radius. The base link frame sits on the wheel axle, so a robot resting
on the floor has its base origin at z = wheel_radius.
"""

from __future__ import annotations

from navtuner_cli.spec import RobotSpec

WHEEL_WIDTH = 0.02  # [m]
WHEEL_MASS = 0.1  # [kg]
CASTER_RADIUS = 0.015  # [m]
CASTER_MASS = 0.02  # [kg]
BODY_CLEARANCE = 0.015  # gap between the floor and the body cylinder [m]


def _cyl_inertia(m: float, r: float, h: float) -> tuple[float, float, float]:
    """(ixx, iyy, izz) of a solid cylinder along its z axis."""
    side = m * (3 * r * r + h * h) / 12.0
    return side, side, 0.5 * m * r * r


def caster_offset(robot: RobotSpec) -> float:
    """Forward/backward distance of the casters from the axle [m]."""
    return 0.65 * robot.radius


def _body_z(robot: RobotSpec) -> float:
    """Height of the body cylinder centre above the axle [m]."""
    return BODY_CLEARANCE + 0.5 * (robot.height - BODY_CLEARANCE) - robot.wheel_radius


def base_height(robot: RobotSpec) -> float:
    """z of the base frame pybullet reports (the base inertial frame) at rest [m]."""
    return robot.wheel_radius + _body_z(robot)


def turtlebot_urdf(robot: RobotSpec) -> str:
    """URDF text; joint names `left_wheel_joint`, `right_wheel_joint`."""
    r, h = robot.radius, robot.height
    wr, half_track = robot.wheel_radius, 0.5 * robot.wheel_separation
    if not 0.0 < wr < h:
        raise ValueError(f"wheel_radius {wr} must lie in (0, height={h})")
    if not 0.0 < half_track + 0.5 * WHEEL_WIDTH <= r:
        raise ValueError("wheels must fit inside the footprint radius")
    body_len = h - BODY_CLEARANCE
    body_z = _body_z(robot)
    body_mass = max(robot.mass - 2 * WHEEL_MASS - 2 * CASTER_MASS, 0.1)
    bixx, biyy, bizz = _cyl_inertia(body_mass, r, body_len)
    wixx, wiyy, wizz = _cyl_inertia(WHEEL_MASS, wr, WHEEL_WIDTH)
    ci = 0.4 * CASTER_MASS * CASTER_RADIUS**2
    cx = caster_offset(robot)
    cz = CASTER_RADIUS - wr

    def wheel(side: str, y: float) -> str:
        return f"""
  <link name="{side}_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <mass value="{WHEEL_MASS}"/>
      <inertia ixx="{wixx:.6g}" ixy="0" ixz="0" iyy="{wiyy:.6g}" iyz="0" izz="{wizz:.6g}"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="{wr}" length="{WHEEL_WIDTH}"/></geometry>
    </collision>
  </link>
  <joint name="{side}_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="{side}_wheel"/>
    <origin xyz="0 {y:.6g} 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>"""

    def caster(name: str, x: float) -> str:
        return f"""
  <link name="{name}_caster">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="{CASTER_MASS}"/>
      <inertia ixx="{ci:.6g}" ixy="0" ixz="0" iyy="{ci:.6g}" iyz="0" izz="{ci:.6g}"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="{CASTER_RADIUS}"/></geometry>
    </collision>
  </link>
  <joint name="{name}_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="{name}_caster"/>
    <origin xyz="{x:.6g} 0 {cz:.6g}"/>
  </joint>"""

    return f"""<?xml version="1.0"?>
<robot name="turtlebot2">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 {body_z:.6g}"/>
      <mass value="{body_mass:.6g}"/>
      <inertia ixx="{bixx:.6g}" ixy="0" ixz="0" iyy="{biyy:.6g}" iyz="0" izz="{bizz:.6g}"/>
    </inertial>
    <collision>
      <origin xyz="0 0 {body_z:.6g}"/>
      <geometry><cylinder radius="{r}" length="{body_len:.6g}"/></geometry>
    </collision>
  </link>{wheel("left", half_track)}{wheel("right", -half_track)}{caster("front", cx)}{caster("rear", -cx)}
</robot>
"""
