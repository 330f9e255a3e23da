"""The cooperative-transport scene, built with ``mujoco.MjSpec``: 1-8 Spots, a payload, terrain.

Each robot is the judo-rai ``spot_primitive`` model (mesh geoms stripped, collision geoms made
visible) attached under the prefix ``r{k}/``. The payload is a free body (a box, or an upright
cylinder for the ``barrel``); robot ``k`` grasps it rigidly with a site weld between its
gripper site ``r{k}/grip`` and the payload site ``payload/grasp{k}``. The partner (the leader)
acts at the site ``payload/partner``, the payload's +x end. Robot base poses follow from the
grasp points: at the default arm pose each gripper site coincides with its grasp site, so
every episode starts without constraint violation.

The ``legs`` embodiment (:mod:`paint_data.sim.embodiment`) carries instead: its ``grip`` site
is a mount on top of the base, above the folded arm (:func:`mount_position`), welded the same
way to the grasp site, so the payload rides on the robot's back with its grasp point over the
base centre. A weld and not a passive joint: a mount that let the payload pitch or roll would
need a load-bearing saddle the robot does not have, and a weld gives every embodiment the same
grasp wrench measurement (the weld's constraint force) and the same compliance knob
(``grasp_time_constant_s``).

Grasp points per preset and team size (:data:`GRASP_LAYOUTS`, payload frame, on the top face):
a robot on an end faces along +x; a robot on a side faces into the payload; on the barrel
every robot faces its axis. ``paint-data layouts`` draws them (docs/teams.md).

Mixed teams (robots of different embodiments on one payload, :data:`MIXED_LAYOUTS`): the
arm robot's grip sits 0.22 m lower than the legs robot's mount, so one payload cannot rest
level on both at their natural poses. The payload starts level at the highest carrier's
height, and each lower carrier holds a *drop handle*: its grasp site hangs below the top face
by the height difference, on a rigid strut (drawn, mass-less, colliding with nothing). The
layout is end to end (the arm robot at the -x end, the legs robot under the payload toward
the leader), so neither reaches over the other.

Collision filtering: robots collide with the ground and each other (contype 1, conaffinity 1);
the payload collides only with the ground (contype 2, conaffinity 0; ground conaffinity 3).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from paint_data.assets import Assets, ensure_assets
from paint_data.errors import ConfigError
from paint_data.sim import spot_constants as spot
from paint_data.sim.embodiment import Embodiment, get_embodiment
from paint_data.sim.math3d import quat_mul
from paint_data.sim.terrain import Terrain, TerrainConfig, make_terrain
from paint_data.validation import check_mass

__all__ = [
    "GRASP_LAYOUTS",
    "MIXED_LAYOUTS",
    "PAYLOAD_PRESETS",
    "grasp_mounts",
    "check_grasp_time_constant",
    "max_robots",
    "PayloadConfig",
    "RobotMount",
    "Scene",
    "build_scene",
    "mount_position",
    "robot_spec",
    "rotated_qpos",
]

# preset: (shape, length, width, thickness) in m; a barrel's length and width are its diameter
# and its thickness its height.
PAYLOAD_PRESETS = {
    "short": ("box", 0.8, 0.35, 0.06),
    "long": ("box", 1.6, 0.35, 0.06),
    "desk": ("box", 1.6, 1.0, 0.04),
    "sofa": ("box", 2.0, 0.9, 0.4),
    "barrel": ("cylinder", 0.7, 0.7, 0.45),
    "beam": ("box", 3.0, 0.3, 0.08),
    "table": ("box", 2.4, 1.2, 0.04),
}
MIN_PAYLOAD_MASS_KG = 0.3  # lighter boxes are simulated at this mass (numerical stability)
GRIP_SITE_POS = (0.19, 0.0, -0.02)  # m, between the jaws, in the arm_link_wr1 frame
MOUNT_CLEARANCE_M = 0.02  # gap between the robot's highest point and a base-mounted payload
MAX_ROBOTS = 8


@dataclass
class PayloadConfig:
    """The carried payload.

    Attributes:
        preset: ``short`` (0.8 m box), ``long`` (1.6 m box), ``desk`` (1.6 x 1.0 m plate),
            ``sofa`` (2.0 x 0.9 x 0.4 m box), ``barrel`` (upright cylinder, 0.7 m across,
            0.45 m tall), or for teams of 6 and 8 ``beam`` (3.0 x 0.3 m, 8 cm thick) or
            ``table`` (2.4 x 1.2 m plate); sets the shape and every size not given.
        length_m: extent along the payload's x axis (m; a barrel's diameter); None takes the
            preset's (a value equal to the preset's is kept as None). :attr:`size_m` resolves
            the three sizes.
        width_m: extent along y (m; ignored for a barrel); None takes the preset's.
        thickness_m: extent along z (m; a barrel's height); None takes the preset's.
        mass_kg: payload mass (kg); values below 0.3 kg are simulated as 0.3 kg.
    """

    preset: str = "short"
    length_m: float | None = None
    width_m: float | None = None
    thickness_m: float | None = None
    mass_kg: float = 4.0

    def __post_init__(self) -> None:
        if self.preset not in PAYLOAD_PRESETS:
            raise ConfigError(
                f"unknown payload preset {self.preset!r}; "
                f"choose one of {', '.join(PAYLOAD_PRESETS)}"
            )
        for name, preset_value in zip(("length_m", "width_m", "thickness_m"),
                                      PAYLOAD_PRESETS[self.preset][1:]):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not 0 < value <= 10:
                raise ConfigError(f"payload {name} must be a size in (0, 10] m, got {value!r}")
            if value == preset_value:  # the preset's: stored as None, so the config says
                setattr(self, name, None)  # "the preset's" whichever preset a layer picks
        check_mass(self.mass_kg, "payload mass")

    @property
    def size_m(self) -> tuple[float, float, float]:
        """(length, width, thickness) in m: the sizes given, the preset's for the others (a
        barrel's width is its diameter, ``length``)."""
        _, length, width, thickness = PAYLOAD_PRESETS[self.preset]
        length = length if self.length_m is None else self.length_m
        width = width if self.width_m is None else self.width_m
        thickness = thickness if self.thickness_m is None else self.thickness_m
        return (length, length if self.shape == "cylinder" else width, thickness)

    @property
    def shape(self) -> str:
        """``box`` or ``cylinder``."""
        return PAYLOAD_PRESETS[self.preset][0]

    @property
    def sim_mass_kg(self) -> float:
        return max(self.mass_kg, MIN_PAYLOAD_MASS_KG)

    @property
    def handle_xy(self) -> tuple[float, float]:
        """The leader's handle, payload frame (m): the middle of the +x end."""
        return (0.5 * self.size_m[0], 0.0)


@dataclass
class RobotMount:
    """Where a robot holds the payload.

    Attributes:
        grasp_xy: grasp point on the payload's top centre plane, payload frame (m).
        yaw: robot heading relative to the payload's x axis (rad); 0 faces along +x.
    """

    grasp_xy: tuple[float, float]
    yaw: float = 0.0


def _along_both_sides(*xs: float) -> list[tuple[float, float, float]]:
    """Grasp rows at each of ``xs`` (half lengths) on the y = -1 and y = +1 sides, each robot
    facing into the payload; in ``GRASP_LAYOUTS``' units."""
    return [(x, side, -90 * side) for x in xs for side in (-1, 1)]


# Grasp points per preset and team size, in units of the payload's half length / half width
# (x, y) and the robot's heading relative to the payload's x axis (deg). Box presets: "end" is
# the -x end, sides are y = -1 (the robot faces +y) and y = +1 (faces -y). Barrel: polar angle
# around the axis (deg), the robot facing the axis. Bases sit 1.0 m behind their grasp point
# (the arm's default reach), so these layouts keep bases >= 0.9 m apart.
GRASP_LAYOUTS: dict[str, dict[int, list[tuple[float, float, float]]]] = {
    "short": {1: [(-1, 0, 0)],
              2: [(0.0, -1, 90), (0.0, 1, -90)],
              3: [(-1, 0, 0), (0.25, -1, 90), (0.25, 1, -90)]},
    "long": {1: [(-1, 0, 0)],
             2: [(-0.375, -1, 90), (-0.375, 1, -90)],
             3: [(-1, 0, 0), (0.125, -1, 90), (0.125, 1, -90)],
             4: [(-0.5625, -1, 90), (-0.5625, 1, -90), (0.5625, -1, 90), (0.5625, 1, -90)]},
    "desk": {1: [(-1, 0, 0)],
             2: [(-1, -1, 30), (-1, 1, -30)],
             3: [(-1, 0, 0), (0.375, -1, 90), (0.375, 1, -90)],
             4: [(-1, -1, 30), (-1, 1, -30), (0.375, -1, 90), (0.375, 1, -90)]},
    "sofa": {1: [(-1, 0, 0)],
             2: [(-0.4, -1, 90), (-0.4, 1, -90)],
             3: [(-1, 0, 0), (0.2, -1, 90), (0.2, 1, -90)],
             4: [(-0.55, -1, 90), (-0.55, 1, -90), (0.55, -1, 90), (0.55, 1, -90)]},
    "barrel": {1: [(180, 0, 0)],
               2: [(135, 0, 0), (225, 0, 0)],
               3: [(120, 0, 0), (180, 0, 0), (240, 0, 0)],
               4: [(90, 0, 0), (150, 0, 0), (210, 0, 0), (270, 0, 0)]},
    # Payloads for teams beyond the paper's four (decPLM runs 2-10 robots): bases 1.0 m apart
    # along a side of the beam (0.93 m for eight), the table's -x corners as the desk's.
    "beam": {1: [(-1, 0, 0)],
             2: [(-0.5, -1, 90), (-0.5, 1, -90)],
             3: [(-1, 0, 0), (0.0, -1, 90), (0.0, 1, -90)],
             4: [(-0.6, -1, 90), (-0.6, 1, -90), (0.6, -1, 90), (0.6, 1, -90)],
             6: _along_both_sides(-2 / 3, 0.0, 2 / 3),
             8: _along_both_sides(-0.93, -0.31, 0.31, 0.93)},
    "table": {1: [(-1, 0, 0)],
              4: [(-1, -1, 30), (-1, 1, -30), (0.375, -1, 90), (0.375, 1, -90)],
              6: _along_both_sides(-5 / 6, 0.0, 5 / 6),
              8: [(-1, -1, 30), (-1, 1, -30), *_along_both_sides(-5 / 6, 0.0, 5 / 6)]},
}


# Mixed teams: preset -> {embodiments of robots 0, 1, ...: grasp points as above}. The arm robot
# at the -x end (its base 1.0 m behind it), the legs robot's base centre under x = +0.25 m.
MIXED_LAYOUTS: dict[str, dict[tuple[str, ...], list[tuple[float, float, float]]]] = {
    "long": {("arm", "legs"): [(-1, 0, 0), (0.3125, 0, 0)]},
}


def check_grasp_time_constant(value) -> float:
    """``value`` (s), or ConfigError unless it is a grasp weld time constant of at least two
    physics steps and at most 1 s."""
    if not (isinstance(value, (int, float)) and 2 * spot.PHYSICS_DT - 1e-12 <= value <= 1.0):
        raise ConfigError(f"grasp time constant must be in [{2 * spot.PHYSICS_DT:g}, 1] s, got "
                          f"{value!r}")
    return float(value)


def max_robots(preset: str) -> int:
    """The largest team the preset has grasp points for."""
    return max(GRASP_LAYOUTS[preset])


def grasp_mounts(payload: PayloadConfig, robots: int = 1,
                 embodiments: Sequence[str] = ()) -> list[RobotMount]:
    """The :class:`RobotMount` of each of ``robots`` robots on ``payload`` (its preset's layout
    scaled to its size); ConfigError when the preset has no layout for that many.
    ``embodiments`` (one name per robot, not all the same) picks the preset's mixed-team
    layout (:data:`MIXED_LAYOUTS`)."""
    embodiments = tuple(embodiments)
    if len(set(embodiments)) > 1:
        mixed = MIXED_LAYOUTS.get(payload.preset, {})
        if embodiments not in mixed:
            known = [f"--payload {p} with {'+'.join(e)}" for p, layouts in MIXED_LAYOUTS.items()
                     for e in layouts]
            raise ConfigError(f"no mixed-team layout for {'+'.join(embodiments)} on the "
                              f"{payload.preset!r} payload; mixed teams: {', '.join(known)}")
        return _scaled_mounts(payload, mixed[embodiments])
    layouts = GRASP_LAYOUTS[payload.preset]
    if robots not in layouts:
        raise ConfigError(
            f"payload preset {payload.preset!r} has grasp points for 1 to "
            f"{max_robots(payload.preset)} robots, not {robots}; choose another --payload "
            f"({', '.join(p for p in GRASP_LAYOUTS if robots in GRASP_LAYOUTS[p])} hold "
            f"{robots}) or fewer --robots")
    return _scaled_mounts(payload, layouts[robots])


def _scaled_mounts(payload: PayloadConfig, layout) -> list[RobotMount]:
    """A layout's (x, y, yaw) rows in half sizes and degrees as mounts on ``payload``."""
    half_l, half_w = 0.5 * payload.size_m[0], 0.5 * payload.size_m[1]
    mounts = []
    for a, b, yaw_deg in layout:
        if payload.shape == "cylinder":
            angle = np.radians(a)
            mounts.append(RobotMount(grasp_xy=(half_l * np.cos(angle), half_l * np.sin(angle)),
                                     yaw=float(angle + np.pi)))
        else:
            mounts.append(RobotMount(grasp_xy=(a * half_l, b * half_w),
                                     yaw=float(np.radians(yaw_deg))))
    return mounts


def robot_spec(assets: Assets, mount: Sequence[float] | None = None) -> mujoco.MjSpec:
    """The judo-rai Spot with mesh geoms, meshes, file textures, ground and sensors removed,
    and its ``grip`` site: between the gripper's jaws, or with ``mount`` (m, base frame) a
    mount on the base (the ``legs`` embodiment)."""
    spec = mujoco.MjSpec.from_file(str(assets.robot_xml))
    for geom in list(spec.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH or geom.name == "ground":
            spec.delete(geom)
    for element in list(spec.meshes) + list(spec.sensors) + list(spec.lights):
        spec.delete(element)
    for texture in list(spec.textures):
        if texture.file:
            spec.delete(texture)
    for material in list(spec.materials):
        if material.name == "bdai":
            spec.delete(material)
    for site in list(spec.sites):
        if site.name == "site_object":
            spec.delete(site)
    for geom in spec.geoms:  # collision geoms visible (group 3 is hidden by default)
        geom.group = 1
        geom.rgba = [0.95, 0.75, 0.1, 1.0] if "arm" in geom.name else [0.25, 0.25, 0.28, 1.0]
        geom.material = ""
    if mount is None:
        spec.body(spot.GRIPPER_BODY).add_site(name="grip", pos=GRIP_SITE_POS,
                                              size=[0.015] * 3)
    else:
        spec.body(spot.BASE_BODY).add_site(name="grip", pos=list(mount), size=[0.015] * 3)
    return spec


def _standing(spec: mujoco.MjSpec, arm_pose: np.ndarray) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The robot compiled and posed standing, its arm at ``arm_pose`` (kinematics only)."""
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[2] = spot.STANDING_HEIGHT
    for name, value in zip(spot.LEG_JOINTS + spot.ARM_JOINTS,
                           np.concatenate([spot.STANDING_LEGS, arm_pose])):
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_kinematics(model, data)
    return model, data


def _default_pose_grip_offset(spec: mujoco.MjSpec, arm_pose: np.ndarray) -> np.ndarray:
    """Grip-site position in the base frame standing with the arm at ``arm_pose`` (m)."""
    _, data = _standing(spec, arm_pose)
    base = data.body(spot.BASE_BODY)
    return base.xmat.reshape(3, 3).T @ (data.site("grip").xpos - base.xpos)


def mount_position(assets: Assets, payload: PayloadConfig) -> np.ndarray:
    """(3,) where a base-mounted payload's grasp site sits, base frame (m): over the base
    centre, the payload's bottom ``MOUNT_CLEARANCE_M`` above the highest point of the standing
    robot with its arm stowed (the payload body frame is on its top face)."""
    model, data = _standing(robot_spec(assets), spot.ARM_STOWED)
    top = -np.inf
    for g in range(model.ngeom):
        size, kind = model.geom_size[g], model.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_BOX or kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            half = size
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            half = np.full(3, size[0])
        elif kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
            half = np.array([size[0], size[0], size[1] + size[0]])
        else:
            continue
        rot = data.geom_xmat[g].reshape(3, 3)
        top = max(top, data.geom_xpos[g, 2] + np.abs(rot[2]) @ half)
    base_z = data.body(spot.BASE_BODY).xpos[2]
    return np.array([0.0, 0.0, top - base_z + MOUNT_CLEARANCE_M + payload.size_m[2]])


@dataclass
class Scene:
    """A compiled scene and what the environment needs to know about it.

    Attributes:
        model: the compiled MuJoCo model.
        spec: the MjSpec it was compiled from (for edits and XML export).
        terrain: the ground's elevation grid.
        payload: the payload configuration it was built with.
        mounts: one per robot.
        init_qpos: (nq,) the initial state: robots standing, arms unstowed (stowed for
            ``legs``), payload in grasp.
        grip_offset_base: (3,) grip-site position in the base frame at the default pose (m;
            robot 0's in a mixed team).
        embodiment: the robots' embodiment name (``arm`` or ``legs``; robot 0's in a mixed
            team).
        embodiments: every robot's embodiment name, robot 0 first.
        grip_offsets: (R, 3) each robot's grip-site position in its base frame (m).
    """

    model: mujoco.MjModel
    spec: mujoco.MjSpec = field(repr=False)
    terrain: Terrain = field(repr=False)
    payload: PayloadConfig
    mounts: list[RobotMount]
    init_qpos: np.ndarray = field(repr=False)
    grip_offset_base: np.ndarray = field(repr=False)
    embodiment: str = "arm"
    embodiments: tuple[str, ...] = ()
    grip_offsets: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self.embodiments = tuple(self.embodiments) or (self.embodiment,) * len(self.mounts)
        if self.grip_offsets is None:
            self.grip_offsets = np.tile(self.grip_offset_base, (len(self.mounts), 1))

    @property
    def mixed(self) -> bool:
        """Robots of more than one embodiment."""
        return len(set(self.embodiments)) > 1

    @property
    def carrier_body(self) -> str:
        """The robot body the ``grip`` site (and the payload's weld) is on (robot 0's)."""
        return self.carrier_body_of(0)

    def carrier_body_of(self, k: int) -> str:
        """The body of robot ``k`` its ``grip`` site (and the payload's weld) is on."""
        return spot.BASE_BODY if get_embodiment(self.embodiments[k]).carries_on_base \
            else spot.GRIPPER_BODY

    @property
    def n_robots(self) -> int:
        return len(self.mounts)

    def robot_name(self, k: int, name: str) -> str:
        return f"r{k}/{name}"

    def qpos_indices(self, k: int, joints: Sequence[str]) -> np.ndarray:
        return np.array([self.model.joint(self.robot_name(k, j)).qposadr[0] for j in joints])

    def dof_indices(self, k: int, joints: Sequence[str]) -> np.ndarray:
        return np.array([self.model.joint(self.robot_name(k, j)).dofadr[0] for j in joints])

    def actuator_indices(self, k: int, joints: Sequence[str]) -> np.ndarray:
        """Actuator ids driving ``joints`` of robot ``k``, in the order given."""
        by_joint = {self.model.actuator_trnid[a, 0]: a for a in range(self.model.nu)}
        return np.array([by_joint[self.model.joint(self.robot_name(k, j)).id] for j in joints])


def _add_terrain(spec: mujoco.MjSpec, terrain: Terrain) -> None:
    texture = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                               builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                               rgb1=[0.2, 0.3, 0.4], rgb2=[0.1, 0.2, 0.3], width=300, height=300)
    spec.add_material(name="grid", textures=["", texture.name] + [""] * 8,
                      texrepeat=[10, 10], texuniform=True)
    common = dict(name="ground", contype=1, conaffinity=3, friction=[0.7, 0.005, 0.0001],
                  priority=5, material="grid")
    if terrain.is_flat:
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05], **common)
        return
    low, high = float(terrain.heights.min()), float(terrain.heights.max())
    span = max(high - low, 1e-4)
    half = terrain.config.half_extent_m
    spec.add_hfield(name="terrain", nrow=terrain.n, ncol=terrain.n,
                    size=[half, half, span, 0.1],
                    userdata=((terrain.heights - low) / span).ravel().tolist())
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain",
                            pos=[0, 0, low], **common)


def _add_payload(spec: mujoco.MjSpec, payload: PayloadConfig, mounts: list[RobotMount],
                 pos: np.ndarray, drops: Sequence[float] | None = None) -> None:
    """The payload body at ``pos`` with its sites; ``drops`` (m, per robot) hang a grasp site
    that far below the top face, on a drawn strut (mixed teams)."""
    length, width, thick = payload.size_m
    mass = payload.sim_mass_kg
    body = spec.worldbody.add_body(name="payload", pos=pos.tolist())
    body.add_freejoint(name="payload")
    body.explicitinertial = True
    body.mass = mass
    body.ipos = [0, 0, -0.5 * thick]
    # The body frame sits on the top face, so the grasp and partner sites are at z = 0.
    shape = dict(contype=2, conaffinity=0, rgba=[0.55, 0.35, 0.2, 1.0], mass=0,
                 pos=[0, 0, -0.5 * thick])
    if payload.shape == "cylinder":
        radius = 0.5 * length
        side = mass / 12.0 * (3 * radius**2 + thick**2)
        body.inertia = [side, side, 0.5 * mass * radius**2]
        body.add_geom(name="payload", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[radius, 0.5 * thick, 0], **shape)
    else:
        body.inertia = (mass / 12.0 * np.array([width**2 + thick**2, length**2 + thick**2,
                                                length**2 + width**2])).tolist()
        body.add_geom(name="payload", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[0.5 * length, 0.5 * width, 0.5 * thick], **shape)
    body.add_site(name="payload/com", pos=[0, 0, -0.5 * thick], size=[0.01] * 3)
    body.add_site(name="payload/partner", pos=[*payload.handle_xy, 0], size=[0.03] * 3,
                  rgba=[0.2, 0.6, 1.0, 1.0])
    drops = drops if drops is not None else [0.0] * len(mounts)
    for k, (mount, drop) in enumerate(zip(mounts, drops)):
        body.add_site(name=f"payload/grasp{k}",
                      pos=[mount.grasp_xy[0], mount.grasp_xy[1], -drop],
                      quat=[np.cos(mount.yaw / 2), 0, 0, np.sin(mount.yaw / 2)],
                      size=[0.02] * 3, rgba=[1.0, 0.2, 0.2, 1.0])
        if drop > thick:  # the drop handle: from the underside down to the grasp site
            body.add_geom(name=f"payload/handle{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                          size=[0.015, 0.5 * (drop - thick), 0],
                          pos=[mount.grasp_xy[0], mount.grasp_xy[1], -0.5 * (drop + thick)],
                          contype=0, conaffinity=0, mass=0, rgba=[0.55, 0.35, 0.2, 1.0])
    spec.add_sensor(name="payload/linvel", type=mujoco.mjtSensor.mjSENS_FRAMELINVEL,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="payload/com")
    spec.add_sensor(name="payload/angvel", type=mujoco.mjtSensor.mjSENS_FRAMEANGVEL,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="payload/com")
    spec.add_sensor(name="payload/partner_linvel", type=mujoco.mjtSensor.mjSENS_FRAMELINVEL,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="payload/partner")
    # An acceleration-stage sensor makes mj_rnePostConstraint fill cfrc_ext (grasp wrench).
    spec.add_sensor(name="payload/linacc", type=mujoco.mjtSensor.mjSENS_FRAMELINACC,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="payload/com")


def build_scene(
    payload: PayloadConfig | None = None,
    terrain: TerrainConfig | None = None,
    mounts: Sequence[RobotMount] | None = None,
    assets: Assets | None = None,
    payload_yaw: float = 0.0,
    grasp_time_constant_s: float = 0.02,
    embodiment: str | Sequence[str] = "arm",
) -> Scene:
    """Build and compile the transport scene.

    Args:
        payload: the box; defaults to the ``short`` preset at 4 kg.
        terrain: the ground; defaults to ``flat``.
        mounts: one per robot (1-8); defaults to one robot at the preset's single-robot grasp
            point (the -x end, facing +x; :func:`grasp_mounts`).
        assets: the verified judo-rai files; fetched on first use when None.
        payload_yaw: initial payload heading in the world (rad).
        grasp_time_constant_s: time constant of the grasp welds (MuJoCo ``solref[0]``, s):
            0.02 holds rigidly (the default everywhere), larger values give a compliant grasp
            (a passive wrist); at least two physics steps (0.02 s).
        embodiment: ``arm`` (the payload in each gripper) or ``legs`` (on a mount on each
            base, arms stowed), or one name per robot (a mixed team: the payload level at the
            highest carrier, drop handles for the others; see the module docstring).
    """
    check_grasp_time_constant(grasp_time_constant_s)
    payload = payload or PayloadConfig()
    terrain_grid = make_terrain(terrain or TerrainConfig())
    mounts = list(mounts) if mounts is not None else grasp_mounts(payload, 1)
    if not 1 <= len(mounts) <= MAX_ROBOTS:
        raise ConfigError(f"a scene holds 1 to {MAX_ROBOTS} robots, got {len(mounts)}")
    names = (embodiment,) * len(mounts) if isinstance(embodiment, str) else tuple(embodiment)
    if len(names) != len(mounts):
        raise ConfigError(f"{len(names)} embodiments for {len(mounts)} robots; give one per "
                          "robot")
    bodies: list[Embodiment] = [get_embodiment(name) for name in names]
    assets = assets or ensure_assets()

    templates, offsets = {}, {}
    for body in bodies:  # one robot template per embodiment
        if body.name not in templates:
            base_mount = mount_position(assets, payload) if body.carries_on_base else None
            templates[body.name] = (robot_spec(assets, base_mount), base_mount)
            offsets[body.name] = _default_pose_grip_offset(templates[body.name][0],
                                                           body.arm_pose)
    grip_offsets = np.array([offsets[body.name] for body in bodies])
    grip_offset = grip_offsets[0]

    spec = mujoco.MjSpec()
    spec.modelname = "paint_transport"
    spec.option.timestep = spot.PHYSICS_DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.density = 1.0  # as in the robot file (no fluid shapes, so no drag)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    spec.worldbody.add_light(pos=[0, 0, 6], dir=[0, 0, -1],
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                             diffuse=[0.7, 0.7, 0.7], castshadow=0)
    _add_terrain(spec, terrain_grid)

    payload_height = spot.STANDING_HEIGHT + grip_offsets[:, 2].max()
    payload_pos = np.array([0.0, 0.0, payload_height])
    c, s = np.cos(payload_yaw), np.sin(payload_yaw)
    rot_payload = np.array([[c, -s], [s, c]])
    drops = grip_offsets[:, 2].max() - grip_offsets[:, 2]
    _add_payload(spec, payload, mounts, payload_pos, drops if drops.any() else None)
    spec.body("payload").quat = [np.cos(payload_yaw / 2), 0, 0, np.sin(payload_yaw / 2)]

    base_poses, used = [], set()
    for k, (mount, body) in enumerate(zip(mounts, bodies)):
        yaw = payload_yaw + mount.yaw
        cy, sy = np.cos(yaw), np.sin(yaw)
        grasp_world = payload_pos[:2] + rot_payload @ np.asarray(mount.grasp_xy)
        base_xy = grasp_world - np.array([[cy, -sy], [sy, cy]]) @ grip_offsets[k, :2]
        base_poses.append((base_xy, yaw))
        frame = spec.worldbody.add_frame(pos=[base_xy[0], base_xy[1], 0.0])
        template, base_mount = templates[body.name]
        spec.attach(robot_spec(assets, base_mount) if body.name in used else template,
                    prefix=f"r{k}/", frame=frame)
        used.add(body.name)
        spec.body(f"r{k}/{spot.BASE_BODY}").pos = [0, 0, spot.STANDING_HEIGHT]
        spec.body(f"r{k}/{spot.BASE_BODY}").quat = [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
        spec.add_equality(name=f"grasp{k}", type=mujoco.mjtEq.mjEQ_WELD,
                          objtype=mujoco.mjtObj.mjOBJ_SITE, name1=f"r{k}/grip",
                          name2=f"payload/grasp{k}", solref=[grasp_time_constant_s, 1.0])
        spec.add_sensor(name=f"r{k}/grip_linvel", type=mujoco.mjtSensor.mjSENS_FRAMELINVEL,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"r{k}/grip")

    model = spec.compile()
    init_qpos = model.qpos0.copy()
    for k, body in enumerate(bodies):
        for name, value in zip(spot.LEG_JOINTS + spot.ARM_JOINTS,
                               np.concatenate([spot.STANDING_LEGS, body.arm_pose])):
            init_qpos[model.joint(f"r{k}/{name}").qposadr[0]] = value
    return Scene(model=model, spec=spec, terrain=terrain_grid, payload=payload, mounts=mounts,
                 init_qpos=init_qpos, grip_offset_base=grip_offset, embodiment=names[0],
                 embodiments=names, grip_offsets=grip_offsets)


def rotated_qpos(init_qpos: np.ndarray, yaw: np.ndarray, free_adrs) -> np.ndarray:
    """(n, nq) copies of ``init_qpos`` with every free body rotated by ``yaw`` about world z."""
    qpos = np.tile(init_qpos, (yaw.size, 1))
    c, s = np.cos(yaw), np.sin(yaw)
    turn = np.stack([np.cos(yaw / 2), np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2)], 1)
    for adr in free_adrs:
        x, y = init_qpos[adr], init_qpos[adr + 1]
        qpos[:, adr], qpos[:, adr + 1] = c * x - s * y, s * x + c * y
        out = np.empty((yaw.size, 4))
        quat_mul(out, turn, np.broadcast_to(init_qpos[adr + 3:adr + 7], (yaw.size, 4)))
        qpos[:, adr + 3:adr + 7] = out
    return qpos
