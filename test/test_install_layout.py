"""The install that scripts/setup.sh performs is a valid ROS 2 layout.

Every package is registered in the ament index of the venv; every console script that a
package's setup.py declares is installed both in .venv/bin (what runs with no sourcing) and in
.venv/lib/<pkg>/ (where `ros2 run <pkg> <exe>` looks, found as ros2run does it: through
ament_index_python and AMENT_PREFIX_PATH).
"""
import ast
import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from support.processes import HANG_GUARD_S

REPO = Path(__file__).resolve().parents[1]
VENV = Path(sys.prefix)
PYTHON_PACKAGES = ['insect_aero', 'insect_stability', 'insect_sim']
ALL_PACKAGES = ['insect_msgs', *PYTHON_PACKAGES]
#: the pure libraries (docs/ARCHITECTURE.md): no executables, no ROS dependency
LIBRARIES = ['insect_aero', 'insect_stability']


def declared_console_scripts(package: str) -> dict[str, str]:
    """name -> 'module:function' of the console_scripts in src/<package>/setup.py (read, not
    run)."""
    tree = ast.parse((REPO / 'src' / package / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    specs = ast.literal_eval(value)
                    return dict(tuple(part.strip() for part in spec.split('=', 1))
                                for spec in specs)
    return {}


def ros2_run_executables(package: str) -> list[str]:
    """What `ros2 pkg executables <package>` lists (ros2pkg's get_executable_paths)."""
    from ament_index_python.packages import get_package_prefix
    base = Path(get_package_prefix(package)) / 'lib' / package
    return sorted(p.name for p in base.iterdir() if p.is_file() and os.access(p, os.X_OK))


@pytest.fixture(autouse=True)
def ament_prefix(ros_env):
    """AMENT_PREFIX_PATH as the README sets it (ros_env puts the venv in it)."""
    assert str(VENV) in ros_env['AMENT_PREFIX_PATH'].split(os.pathsep)


@pytest.mark.parametrize('package', ALL_PACKAGES)
def test_package_is_registered_in_the_ament_index(package):
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    assert Path(get_package_prefix(package)).resolve() == VENV.resolve()
    manifest = ET.parse(Path(get_package_share_directory(package)) / 'package.xml').getroot()
    assert manifest.get('format') == '3'
    assert manifest.findtext('name') == package
    source = ET.parse(REPO / 'src' / package / 'package.xml').getroot()
    assert manifest.findtext('version') == source.findtext('version')
    build_type = 'ament_cmake' if package == 'insect_msgs' else 'ament_python'
    assert manifest.findtext('export/build_type') == build_type


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_every_console_script_is_where_ros2_run_looks(package):
    declared = declared_console_scripts(package)
    assert set(ros2_run_executables(package)) == set(declared)
    for name in declared:
        for path in (VENV / 'lib' / package / name, VENV / 'bin' / name):
            assert path.is_file() and os.access(path, os.X_OK), path
            assert path.read_text().startswith(f'#!{VENV}/bin/python'), path


@pytest.mark.parametrize('package', LIBRARIES)
def test_libraries_have_no_executables_and_no_ros_dependency(package):
    assert declared_console_scripts(package) == {}
    assert ros2_run_executables(package) == []
    manifest = ET.parse(REPO / 'src' / package / 'package.xml').getroot()
    depends = {d.text for d in manifest.iter() if d.tag.endswith('depend')}
    assert not depends & {'rclpy', 'insect_msgs', 'std_msgs', 'rosgraph_msgs', 'geometry_msgs'}


def test_every_node_executable_is_in_insect_sim():
    assert {'kinematics_node', 'aero_node', 'dynamics_node', 'estimator_node', 'visualizer_node', 'recorder',
            'flight_controller',
            'player', 'insect-hover'} == set(declared_console_scripts('insect_sim'))


def test_setup_cfg_sends_scripts_to_lib_for_colcon(package='insect_sim'):
    text = (REPO / 'src' / package / 'setup.cfg').read_text()
    assert f'script_dir=$base/lib/{package}' in text
    assert f'install_scripts=$base/lib/{package}' in text
    assert (REPO / 'src' / package / 'resource' / package).is_file()


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_installed_entry_points_match_setup_py(package):
    import importlib.metadata
    installed = {ep.name: ep.value for ep in importlib.metadata.distribution(package).entry_points
                 if ep.group == 'console_scripts'}
    assert installed == declared_console_scripts(package)


def test_package_data_is_installed():
    from importlib.resources import files
    assert sorted(p.name for p in (files('insect_aero') / 'data' / 'insects').iterdir()
                  if p.name.endswith('.yaml')), 'insect_aero/data/insects/*.yaml'


def test_interfaces_import_without_sourcing():
    # A clean environment: no AMENT_PREFIX_PATH, PYTHONPATH or LD_LIBRARY_PATH set by anyone.
    env = {'PATH': os.environ['PATH'], 'HOME': os.environ.get('HOME', '/tmp')}
    code = ('import insect_msgs.msg as m, insect_msgs.srv as s; '
            'print(type(m.StabilityReport()).__name__, '
            'type(s.InjectDisturbance.Request()).__name__)')
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         timeout=HANG_GUARD_S)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ['StabilityReport', 'InjectDisturbance_Request']


def test_insect_hover_cli(ros_env):
    exe = VENV / 'bin' / 'insect-hover'
    out = subprocess.run([exe, '--help'], env=ros_env, capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert out.returncode == 0, out.stderr
    assert 'smoke' in out.stdout
    out = subprocess.run([exe, '--version'], env=ros_env, capture_output=True, text=True,
                         timeout=HANG_GUARD_S)
    assert out.returncode == 0 and out.stdout.startswith('insect-hover 0.1.0'), out
    out = subprocess.run([exe, 'no-such-command'], env=ros_env, capture_output=True, text=True,
                         timeout=HANG_GUARD_S)
    assert out.returncode == 2 and 'invalid choice' in out.stderr


def test_smoke_run_through_ros2_run_path(ros_env):
    """`ros2 run insect_sim insect-hover smoke`, as ros2run would execute it."""
    from ament_index_python.packages import get_package_prefix
    exe = Path(get_package_prefix('insect_sim')) / 'lib' / 'insect_sim' / 'insect-hover'
    out = subprocess.run([exe, 'smoke', '--count', '20', '--json'], env=ros_env,
                         capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert out.returncode == 0, out.stdout + out.stderr
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    assert summary['ok'] and summary['echoed'] == 20 and summary['rmw'] == 'rmw_fastrtps_cpp'
    assert summary['domain_id'] == int(ros_env['ROS_DOMAIN_ID'])


def _ament_layout():
    """scripts/ament_layout.py as a module (the set-up's own reading of data_files)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location('ament_layout', REPO / 'scripts' / 'ament_layout.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize('package', PYTHON_PACKAGES)
def test_every_data_file_is_installed(package):
    """Each data_files entry of setup.py is in the venv, with the source's content (ament_python
    packages install launch/, config/, the index marker and package.xml this way)."""
    entries = _ament_layout().data_files(REPO / 'src' / package)
    assert entries, f'{package}: setup.py declares no data_files'
    for directory, files in entries:
        for name in files:
            installed = VENV / directory / Path(name).name
            assert installed.is_file(), installed
            assert installed.read_bytes() == (REPO / 'src' / package / name).read_bytes(), installed


def test_launch_and_parameter_files_are_in_the_share_directory():
    """Where `ros2 launch insect_sim hover.launch.py` and the documented `--params-file` look."""
    from ament_index_python.packages import get_package_share_directory
    share = Path(get_package_share_directory('insect_sim'))
    assert (share / 'launch' / 'hover.launch.py').is_file()
    params = share / 'config' / 'hover.yaml'
    import yaml
    assert yaml.safe_load(params.read_text())['/**']['ros__parameters']['insect'] == 'hoverfly'
    for pattern in ('launch/*.launch.py', 'config/*.yaml'):
        assert ({p.name for p in (REPO / 'src' / 'insect_sim').glob(pattern)}
                == {p.name for p in share.glob(pattern)}), pattern


def test_data_files_install_removes_stale_files(tmp_path):
    """A launch file removed from the package leaves the share directory at the next set-up;
    the data files land where setup.py says."""
    layout = _ament_layout()
    stale = tmp_path / 'share' / 'insect_sim' / 'launch' / 'old.launch.py'
    stale.parent.mkdir(parents=True)
    stale.write_text('# removed from the package\n')
    (tmp_path / 'share' / 'insect_sim' / 'empty_dir').mkdir()
    installed = layout.install_data_files(tmp_path, REPO / 'src' / 'insect_sim')
    assert not stale.exists() and not (tmp_path / 'share' / 'insect_sim' / 'empty_dir').exists()
    assert (tmp_path / 'share' / 'insect_sim' / 'launch' / 'hover.launch.py').is_file()
    assert (tmp_path / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'insect_sim').is_file()
    assert {p.relative_to(tmp_path).as_posix() for p in installed} >= {
        'share/insect_sim/package.xml', 'share/insect_sim/config/hover.yaml'}


def test_data_files_outside_the_prefix_are_refused(tmp_path):
    package = tmp_path / 'pkg'
    package.mkdir()
    (package / 'package.xml').write_text('<package format="3"><name>pkg</name></package>')
    (package / 'setup.py').write_text(
        "from setuptools import setup\nsetup(name='pkg', data_files=[('../etc', ['package.xml'])])\n")
    with pytest.raises(SystemExit, match="not relative to the prefix"):
        _ament_layout().install_data_files(tmp_path / 'prefix', package)


def test_tf2_msgs_is_the_standard_definition():
    """tf2_msgs/msg/TFMessage: from a ROS install, or built from vendor/tf2_msgs with the
    definition of ros2/geometry2 (one field, the same type name)."""
    from ament_index_python.packages import get_package_share_directory
    from tf2_msgs.msg import TFMessage
    assert TFMessage.get_fields_and_field_types() == {'transforms': 'sequence<geometry_msgs/TransformStamped>'}
    installed = Path(get_package_share_directory('tf2_msgs')) / 'msg' / 'TFMessage.msg'
    fields = [line.split('#', 1)[0].strip() for line in installed.read_text().splitlines()]
    assert [f for f in fields if f] == ['geometry_msgs/TransformStamped[] transforms']
    assert (REPO / 'vendor' / 'tf2_msgs' / 'msg' / 'TFMessage.msg').read_text() == \
        'geometry_msgs/TransformStamped[] transforms\n'
    # colcon must never build the partial copy over a ROS install's real package
    assert (REPO / 'vendor' / 'COLCON_IGNORE').is_file()
