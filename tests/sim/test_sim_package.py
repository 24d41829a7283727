"""The model package as a Drake user meets it: directives load with the parser alone, also from a wheel."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from drakegrasp.hardware import package

pytestmark = pytest.mark.sim

REPO = Path(__file__).resolve().parents[2]
DIRECTIVES = sorted(p.relative_to(REPO / "models").as_posix() for p in (REPO / "models").rglob("*.dmd.yaml"))

#: What a Drake user runs (the README's lines): nothing of drakegrasp but the package's files.
LOAD_CELL = """
import sys
from pydrake.multibody.parsing import LoadModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import MultibodyPlant

plant = MultibodyPlant(time_step=1e-3)
parser = Parser(plant)
parser.package_map().AddPackageXml(sys.argv[1] + "/package.xml")
ProcessModelDirectives(LoadModelDirectives(sys.argv[1] + "/" + sys.argv[2]), plant, parser)
plant.Finalize()
print(plant.num_model_instances(), plant.num_positions(), plant.num_actuators())
"""


def test_the_package_holds_a_directives_file_per_part_and_fingertip():
    from drakegrasp.catalog import example_names
    from drakegrasp.hardware.fingertips import FINGERTIPS

    expected = {package.cell_directives_path(n) for n in example_names()} | \
               {package.part_directives_path(n) for n in example_names()} | \
               {package.base_cell_directives_path(t) for t in FINGERTIPS}
    assert set(DIRECTIVES) == expected
    assert (REPO / "models" / "package.xml").is_file()


@pytest.mark.parametrize("relative", DIRECTIVES)
def test_every_directives_file_loads_in_a_bare_plant(relative):
    from pydrake.multibody.parsing import LoadModelDirectives, Parser, ProcessModelDirectives
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(time_step=1e-3)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(REPO / "models" / "package.xml"))
    added = ProcessModelDirectives(LoadModelDirectives(str(REPO / "models" / relative)), plant, parser)
    plant.Finalize()
    names = {info.model_name for info in added}
    if relative.startswith("parts/"):
        assert names == {Path(relative).name.removesuffix(".dmd.yaml")} and plant.num_positions() == 7
    else:
        assert {package.TABLE_MODEL, package.ARM_MODEL, package.HAND_MODEL} <= names
        assert plant.num_actuators() == 6 + 9
        assert plant.num_positions() == 6 + 9 + (7 if relative.startswith("cells/") else 0)


def test_a_wheel_installed_elsewhere_finds_and_loads_its_models(tmp_path):
    """``pip wheel .``, installed into a folder of its own; run with no site hooks (so no editable
    install is seen) from outside the source tree: the installed package's models load."""
    wheels, site = tmp_path / "wheels", tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", str(wheels), str(REPO)],
                   check=True, capture_output=True, timeout=600)
    (wheel,) = wheels.glob("drakegrasp-*.whl")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site),
                    str(wheel)], check=True, capture_output=True, timeout=300)
    code = ("import sys; sys.path[:0] = [sys.argv[1], sys.argv[2]]\n"
            "from drakegrasp.hardware.package import package_dir\n"
            "root = package_dir(); assert str(root).startswith(sys.argv[1]), root\n"
            "sys.argv[1:] = [str(root), 'cells/part1.dmd.yaml']\n" + LOAD_CELL)
    done = subprocess.run([sys.executable, "-S", "-c", code, str(site), sysconfig.get_paths()["purelib"]],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path,
                          env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["7", "22", "15"]
