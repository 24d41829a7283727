"""The generated Drake package: regenerates byte for byte, parses, and is true to the planner's shapes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drakegrasp.catalog import parts
from drakegrasp import modelgen
from drakegrasp.catalog.bodies import part_prisms
from drakegrasp.geometry import mesh
from drakegrasp.hardware import hand, package, puma
from drakegrasp.hardware.fingertips import FINGERTIPS

pytestmark = pytest.mark.sim

#: Largest difference (m) between Drake's flange pose and the DH product
#: (the URDF keeps 15 significant digits).
FK_TOLERANCE = 1e-12
#: Relative tolerance on the mass properties of the part meshes against Drake's own computation.
MASS_RTOL = 1e-6
#: Distance (m) by which a part's 3D footprint may depart from the planner's
#: outline: the body's arcs are polygonized to 1e-3 of their radius, 45 um on
#: the largest (45 mm) bay.
FOOTPRINT_TOLERANCE = 50e-6
#: Relative area deficit of the footprint: a full circle polygonized at 1e-3
#: of its radius (70 sides) loses 1.3e-3 of its area.
FOOTPRINT_AREA_RTOL = 2e-3
N_FK_SAMPLES = 25


def _plant_with(*relative_paths):
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), DiagramBuilder())
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(package.package_xml_path()))
    instances = [parser.AddModels(url=f"package://drakegrasp/{rel}")[0] for rel in relative_paths]
    return plant, instances


def _actuator(plant, i: int):
    from pydrake.multibody.tree import JointActuatorIndex

    return plant.get_joint_actuator(JointActuatorIndex(i))


def test_committed_models_are_what_the_generator_writes():
    root = package.package_dir()
    generated = modelgen.generated_files()
    for rel, text in generated.items():
        assert (root / rel).read_text() == text, f"{rel} is stale: run tools/generate_models.py"
    committed = {p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()}
    assert committed == set(generated) | set(modelgen.HAND_WRITTEN), \
        f"files the generator does not write: {committed - set(generated)}"


def test_generator_output_is_deterministic():
    assert modelgen.generated_files() == modelgen.generated_files()


def test_drake_forward_kinematics_equals_dh_product():
    plant, (arm,) = _plant_with(package.ARM_URDF)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(puma.ARM_LINKS[0], arm))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    flange = plant.GetFrameByName(puma.ARM_LINKS[-1], arm)
    rng = np.random.default_rng(7)
    limits = np.array([row.limit for row in puma.PUMA_DH])
    for _ in range(N_FK_SAMPLES):
        q = rng.uniform(-limits, limits)
        plant.SetPositions(context, arm, q)
        X_MF = plant.CalcRelativeTransform(context, plant.world_frame(), flange).GetAsMatrix4()
        np.testing.assert_allclose(X_MF, puma.flange_pose_in_mount(q), atol=FK_TOLERANCE)


def test_arm_joint_limits_follow_the_dh_table():
    plant, (arm,) = _plant_with(package.ARM_URDF)
    plant.Finalize()
    for name, row in zip(puma.ARM_JOINTS, puma.PUMA_DH):
        joint = plant.GetJointByName(name, arm)
        assert joint.position_lower_limits()[0] == pytest.approx(-row.limit)
        assert joint.position_upper_limits()[0] == pytest.approx(row.limit)
    assert plant.num_actuators() == 6 and all(_actuator(plant, i).has_controller() for i in range(6))
    for body in (plant.GetBodyByName(n, arm) for n in puma.ARM_LINKS[1:-1]):
        assert body.default_mass() > 0


@pytest.mark.parametrize("fingertip", FINGERTIPS)
def test_hand_has_nine_actuated_prismatic_joints_and_a_downward_camera(fingertip):
    from pydrake.multibody.tree import PrismaticJoint

    plant, (model,) = _plant_with(package.hand_sdf_path(fingertip))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(hand.PALM_BODY, model))
    plant.Finalize()
    joints = [plant.GetJointByName(n, model) for n in hand.hand_joint_names()]
    assert all(isinstance(j, PrismaticJoint) for j in joints)
    assert plant.num_actuators() == 9
    assert all(_actuator(plant, i).has_controller() for i in range(9)), "finger axes are position controlled"
    for i in range(1, 4):
        (lx, ux), (ly, uy), (lz, uz) = finger_limits = hand.finger_joint_limits(i)
        hx, hy, _ = hand.FINGER_HOMES[i - 1]
        assert hx + lx <= -0.15 and hx + ux >= 0.15 and hy + ly <= -0.10 and hy + uy >= 0.10
        assert uz - lz >= 0.08
        for joint, (lo, hi) in zip((plant.GetJointByName(n, model) for n in hand.finger_joint_names(i)),
                                   finger_limits):
            assert joint.position_lower_limits()[0] == pytest.approx(lo)
            assert joint.position_upper_limits()[0] == pytest.approx(hi)
    X_HC = plant.GetFrameByName(hand.CAMERA_FRAME, model).GetFixedPoseInBodyFrame()
    np.testing.assert_allclose(X_HC.rotation().matrix() @ [0, 0, 1], [0, 0, -1], atol=1e-14)
    inspector_geometries = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("finger1", model))
    assert len(inspector_geometries) == (1 if fingertip == "plain" else 4)
    for body in ("palm", "finger1_x_carriage", "finger1_y_carriage"):  # checked against the part and table
        assert len(plant.GetCollisionGeometriesForBody(plant.GetBodyByName(body, model))) == 1


@pytest.mark.parametrize("name", list(parts.PARTS) + ["square-1", "plate-holes"])
def test_part_model_parses_with_rigid_hydroelastic_mesh_and_drake_mass_properties(name):
    from pydrake.geometry import Mesh, SceneGraph
    from pydrake.multibody.tree import CalcSpatialInertia
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.parsing import Parser

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(package.package_xml_path()))
    (model,) = parser.AddModels(url=f"package://drakegrasp/{package.part_sdf_path(name)}")
    plant.Finalize()
    body = plant.GetBodyByName("part", model)
    inspector = scene_graph.model_inspector()
    geometries = {inspector.GetName(g).split("::")[-1]: g for g in plant.GetCollisionGeometriesForBody(body)}
    assert set(geometries) == {package.PART_MESH_COLLISION, package.PART_FOOT_COLLISION}
    for geometry in geometries.values():
        props = inspector.GetProximityProperties(geometry)
        assert props.HasProperty("hydroelastic", "compliance_type")
    _, density = part_prisms(name)
    expected = CalcSpatialInertia(Mesh(str(package.package_dir() / package.part_mesh_path(name))), density)
    actual = body.default_spatial_inertia()
    assert actual.get_mass() == pytest.approx(expected.get_mass(), rel=MASS_RTOL)
    np.testing.assert_allclose(actual.get_com(), expected.get_com(), atol=1e-9)
    np.testing.assert_allclose(actual.CalcRotationalInertia().CopyToFullMatrix3(),
                               expected.CalcRotationalInertia().CopyToFullMatrix3(),
                               rtol=1e-5, atol=1e-12)
    del SceneGraph


@pytest.mark.parametrize("name", list(parts.PARTS) + ["square-3", "plate-holes", "disc"])
def test_part_mesh_is_closed_and_its_footprint_is_the_planner_outline(name):
    import shapely

    prisms, _ = part_prisms(name)
    surface = mesh.prisms_mesh(prisms)
    edges = {}
    for tri in surface.triangles:
        for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            edges[(int(a), int(b))] = edges.get((int(a), int(b)), 0) + 1
    assert all(count == 1 for count in edges.values())
    assert all((b, a) in edges for a, b in edges), "an edge has no opposite: the surface is open"
    footprint = shapely.union_all([p.footprint for p in prisms])
    from drakegrasp.catalog import get_example

    outline = parts.PARTS[name].shape.polygon() if name in parts.PARTS else get_example(name).shape.polygon()
    assert footprint.hausdorff_distance(outline) < FOOTPRINT_TOLERANCE
    assert footprint.area == pytest.approx(outline.area, rel=FOOTPRINT_AREA_RTOL)


def test_sheet_parts_have_three_levels_and_solid_part_is_forty_mm():
    for name in ("part1", "part2"):
        spec = parts.PARTS[name]
        heights = sorted({round(p.z_top, 6) for p in spec.prisms()})
        assert len(spec.levels) == 3 and len(heights) >= 3
        assert min(p.z_bottom for p in spec.prisms()) == pytest.approx(0.0, abs=1e-12)
    assert parts.PARTS["part3"].height == pytest.approx(0.040)
    assert math.isclose(parts.PARTS["part3"].finger_radius, 6.4e-3)


@pytest.mark.parametrize("name", ["part1", "part3", "plate-holes"])
def test_the_foot_is_coarse_and_lies_under_the_part(name):
    """The table meets only the foot: a few tens of faces under the resting footprint, 1 mm high."""
    import shapely

    from drakegrasp.modelgen.part_sdf import FOOT_HEIGHT, FOOT_SIMPLIFY_TOLERANCE, foot_mesh

    foot, body = foot_mesh(name), mesh.prisms_mesh(part_prisms(name)[0])
    assert len(foot.triangles) < 0.1 * len(body.triangles)
    assert foot.vertices[:, 2].min() == 0.0 and foot.vertices[:, 2].max() == pytest.approx(FOOT_HEIGHT)
    resting = shapely.union_all([p.footprint for p in part_prisms(name)[0] if p.z_bottom == 0.0])
    outline = shapely.MultiPoint(foot.vertices[:, :2]).convex_hull
    assert shapely.Polygon(resting.convex_hull).buffer(FOOT_SIMPLIFY_TOLERANCE).contains(outline)
