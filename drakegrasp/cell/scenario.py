"""The typed scenario of a cell: the part and its pose, fingertips, plant, palm camera, visualization.

A :class:`Scenario` is built from Drake's own config structs where they exist
(``MultibodyPlantConfig``, ``CameraConfig``, ``VisualizationConfig``, model
directives) and a few fields of ours (the part, its pose, the first image's
camera placement). Every field has a default, so a YAML file names only what it
changes, and a file may hold several named scenarios::

    part3-close:
      part: part3
      pose: {x: 0.01, y: -0.02, yaw: 0.5}
      palm_camera: {width: 640, height: 480}

Loading such a file and checking every value is
:mod:`drakegrasp.cell.scenario_loading` (:func:`~drakegrasp.cell.scenario_loading.load_scenario`,
:func:`~drakegrasp.cell.scenario_loading.validate_scenario`).

The dataclasses are not frozen because Drake's YAML loader assigns fields one
by one; treat them as values. Lengths in metres, angles in radians, frames in
monogram notation (T: table top, P: part, C: palm camera, M: arm mount).
"""

import math
from dataclasses import dataclass, field
from typing import Optional

from pydrake.geometry import RenderEngineVtkParams, Rgba
from pydrake.multibody.parsing import ModelDirective
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.sensors import CameraConfig
from pydrake.visualization import VisualizationConfig

from drakegrasp.cell.contact_mesh import CONTACT_MESH_CELL
from drakegrasp.hardware import hand, package

#: Name of the scene graph's renderer, and of the palm camera (its ports are ``<name>.rgb_image`` ...).
RENDERER = "drakegrasp_vtk"
PALM_CAMERA = "palm_camera"
#: The palm camera's default image size (pixels) and vertical field of view (deg): 18 deg covers
#: about 550 x 410 mm of table from the first image's 1.3 m (a 280 x 180 mm part at any yaw),
#: 0.42 mm per pixel, as in the paper.
CAMERA_WIDTH = 1280
CAMERA_HEIGHT = 960
CAMERA_FOV_Y_DEG = 18.0
#: Clipping range (m) of the palm camera's colour and depth images.
CAMERA_NEAR = 0.005
CAMERA_FAR = 5.0
#: Samples per pixel and axis: the camera renders k x k samples per pixel and averages them, as a
#: CCD pixel integrates the light over its area (anti-aliased edges, the sub-pixel information the
#: vision stage uses).
SUPERSAMPLING = 3
#: The plant's discrete time step (s); SAP with hydroelastic contact (compliant fingertips and table,
#: rigid part meshes, so that no pair falls back to point contact). At 2 ms instead of 1 ms the cell
#: simulates an execution in 4 to 6 s less wall time (part1 to part3, each with the same verdicts).
TIME_STEP = 2e-3
#: SAP's near-rigid threshold (Drake's ``sap_near_rigid_threshold``, beta in Castro et al. 2021,
#: whose default this is): SAP caps a contact's stiffness so that it acts over at least about this
#: many time steps. At a 2 ms step the cap softens the part's rest on the compliant table: part1
#: sank up to 84 um under a probe (42 um at 1 ms), so a probed height erred by up to 89 um (43 um),
#: while the probe's reading of the pressed surface stayed within 24 um. At 0.3 and 0.1 the probes
#: erred by at most 25 and 48 um, but square-2 (4.5 g) grasps under camera error that hold at
#: 1 ms, and at 2 ms with 1, lost a finger's contact in the held check (one of two at each).
NEAR_RIGID_THRESHOLD = 1.0
#: Half range of a random part position (fraction of the part's diagonal) and of its yaw (rad)
#: when the pose is drawn from the seed.
RANDOM_XY_FRACTION = 0.15
RANDOM_YAW_RANGE = math.pi


@dataclass
class PlanarPose:
    """A pose on the table: position x, y (m) of P's origin in T and yaw (rad) about z."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0


def default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(time_step=TIME_STEP, discrete_contact_approximation="sap",
                                contact_model="hydroelastic", sap_near_rigid_threshold=NEAR_RIGID_THRESHOLD)


def default_palm_camera() -> CameraConfig:
    """The palm camera on the hand's frame ``palm_camera`` (looking along -Z of the palm), black background."""
    config = CameraConfig(width=CAMERA_WIDTH, height=CAMERA_HEIGHT, clipping_near=CAMERA_NEAR,
                          clipping_far=CAMERA_FAR, z_near=CAMERA_NEAR, z_far=CAMERA_FAR, name=PALM_CAMERA,
                          renderer_name=RENDERER, renderer_class=RenderEngineVtkParams(),
                          background=Rgba(0.0, 0.0, 0.0, 1.0), rgb=True, depth=True)
    config.focal = CameraConfig.FovDegrees(y=CAMERA_FOV_Y_DEG)
    config.X_PB.base_frame = f"{package.HAND_MODEL}::{hand.CAMERA_FRAME}"
    return config


@dataclass
class ServoGains:
    """In-plant PD gains of a position servo: p (N/m or N m/rad) and d (N s/m or N m s/rad)."""

    p: float = 0.0
    d: float = 0.0


def default_finger_servo() -> ServoGains:
    return ServoGains(*hand.FINGER_PD_GAINS)


def default_arm_servos() -> list[ServoGains]:
    from drakegrasp.hardware.puma import ARM_PD_GAINS

    return [ServoGains(p, d) for p, d in ARM_PD_GAINS]


@dataclass
class Scenario:
    """One cell: part, its pose, fingertips, plant, palm camera and visualization.

    - ``part``: a real part (``part1``...) or any built-in example name.
    - ``pose``: the part's pose in T; ``None`` draws one from ``seed``.
    - ``fingertip``: ``"grooved"`` or ``"plain"``; ``None`` takes the part's default
      (grooved for sheet parts and planar examples, plain for solid parts).
    - ``directives``: the cell's model directives; empty means the cell of
      ``models/`` for the part and fingertip (``cells/<part>.dmd.yaml``, or
      ``cell_<fingertip>.dmd.yaml`` with ``parts/<part>.dmd.yaml``). Given ones
      must use the instance names of :mod:`drakegrasp.hardware.package`.
    - ``camera_height``: height of the palm camera above the table for the first
      image (m); ``None`` chooses 1.3 m for the real parts and a height that
      makes smaller shapes fill the image (see :mod:`drakegrasp.cell.first_image`).
    - ``camera_xy``: position over the table (m, in T) of the first image.
    - ``supersampling``: rendered samples per pixel and axis (averaged).
    - ``fingertip_friction``: Coulomb friction coefficient (static and dynamic) of
      the fingertips' collision geometries, replacing the model files' (0.3);
      ``None`` keeps them. Drake combines it with the part's as 2 mu_a mu_b /
      (mu_a + mu_b), so 0 makes every fingertip contact frictionless (the full
      check's test of a sheet part held by its grooves alone).
    - ``fingertip_contact_cell``: grid cell (m) of the part's surface as the
      fingertips meet it (:mod:`drakegrasp.cell.contact_mesh`: the collision body
      with no triangle wider than a cell, about half the contact cost of the model
      file's mesh); 0 gives the fingertips the model file's collision mesh itself.
    - ``finger_servo``: the PD gains of every finger axis; ``arm_servos``: of each
      arm joint (six). They are set on the plant's actuators before it is finalized
      (Drake cannot change them after); the model files hold the same defaults.
    - ``plant_config``, ``palm_camera``, ``visualization``: Drake's config
      structs (the camera's ``X_PB`` places it on the palm).
    """

    part: str = "part1"
    pose: Optional[PlanarPose] = None
    seed: int = 0
    fingertip: Optional[str] = None
    directives: list[ModelDirective] = field(default_factory=list)
    camera_height: Optional[float] = None
    camera_xy: list[float] = field(default_factory=lambda: [0.0, 0.0])
    supersampling: int = SUPERSAMPLING
    fingertip_friction: Optional[float] = None
    fingertip_contact_cell: float = CONTACT_MESH_CELL
    finger_servo: ServoGains = field(default_factory=default_finger_servo)
    arm_servos: list[ServoGains] = field(default_factory=default_arm_servos)
    plant_config: MultibodyPlantConfig = field(default_factory=default_plant_config)
    palm_camera: CameraConfig = field(default_factory=default_palm_camera)
    visualization: VisualizationConfig = field(default_factory=VisualizationConfig)
