"""Lay pip-installed ament_python packages out the way colcon would, inside a prefix.

`pip install` puts console scripts in <prefix>/bin, but `ros2 run <pkg> <exe>` (through
ament_index_python) looks in <prefix>/lib/<pkg>/<exe> of the prefix that holds the package's
ament index marker. For each package directory given, this script:

- reads the package name from package.xml and the console scripts from the installed
  distribution's entry points (as declared in setup.py),
- copies each <prefix>/bin/<exe> that pip wrote to <prefix>/lib/<pkg>/<exe> (same interpreter
  line, so it runs with the venv's python), removing stale executables there,
- installs every ``data_files`` entry of the package's setup.py (read from setup.py itself, the
  one list: the ament index marker, package.xml, launch/, config/, ...) into the prefix, as
  ``setup.py install`` and colcon do and an editable pip install does not, as symbolic links to
  the sources (colcon's ``--symlink-install``: an edited launch or parameter file is live, like
  the editable Python code); files under <prefix>/share/<pkg>/ that are no longer listed are
  removed.

Usage: python scripts/ament_layout.py --prefix .venv src/insect_aero src/insect_sim ...
Run with the prefix's own python (it reads that environment's installed metadata).
"""
import argparse
import importlib.metadata
import os
import runpy
import shutil
import sys
import xml.etree.ElementTree as ET
from contextlib import chdir
from pathlib import Path
from unittest import mock


def package_name(package_dir: Path) -> str:
    """Name of the ROS package in package_dir (the <name> of its package.xml)."""
    name = ET.parse(package_dir / 'package.xml').getroot().findtext('name')
    if not name:
        raise SystemExit(f'{package_dir / "package.xml"}: no <name> element')
    return name.strip()


def console_scripts(distribution: str) -> list[str]:
    """Names of the console scripts the installed distribution declares."""
    try:
        dist = importlib.metadata.distribution(distribution)
    except importlib.metadata.PackageNotFoundError:
        raise SystemExit(f'{distribution} is not installed in {sys.prefix}: pip install it first')
    return sorted(ep.name for ep in dist.entry_points if ep.group == 'console_scripts')


def data_files(package_dir: Path) -> list[tuple[str, list[str]]]:
    """The ``data_files`` argument of package_dir/setup.py: (install directory relative to the
    prefix, [source files relative to package_dir]). setup.py is run (its globs are relative to
    its directory) with ``setuptools.setup`` replaced by a function that keeps its arguments."""
    import setuptools
    seen: dict = {}
    with chdir(package_dir), mock.patch.object(setuptools, 'setup', lambda **kw: seen.update(kw)):
        runpy.run_path(str(package_dir / 'setup.py'), run_name='__main__')
    entries = []
    for entry in seen.get('data_files', []):
        directory, files = entry
        if Path(directory).is_absolute() or '..' in Path(directory).parts:
            raise SystemExit(f'{package_dir / "setup.py"}: data_files directory {directory!r} '
                             'is not relative to the prefix')
        entries.append((directory, list(files)))
    return entries


def install_data_files(prefix: Path, package_dir: Path) -> list[Path]:
    """Link every data_files entry of the package into ``prefix``; remove files under
    <prefix>/share/<pkg>/ that no entry lists any more. Returns the installed paths."""
    pkg = package_name(package_dir)
    installed = []
    for directory, files in data_files(package_dir):
        target_dir = prefix / directory
        target_dir.mkdir(parents=True, exist_ok=True)
        for name in files:
            source = package_dir / name
            if not source.is_file():
                raise SystemExit(f'{package_dir / "setup.py"}: data file {name} does not exist')
            target = target_dir / source.name
            if target.is_symlink() or target.exists():
                target.unlink()
            target.symlink_to(source.resolve())
            installed.append(target)
    share = prefix / 'share' / pkg
    if share.is_dir():
        keep = set(installed)
        for stale in sorted(share.rglob('*'), reverse=True):     # files before their directories
            if (stale.is_symlink() or stale.is_file()) and stale not in keep:
                stale.unlink()
            elif stale.is_dir() and not any(stale.iterdir()):
                stale.rmdir()
    return installed


def lay_out(prefix: Path, package_dir: Path) -> list[Path]:
    """Install the data files (ament index marker, package.xml, launch, config) and the
    executables of one package; returns the executables."""
    pkg = package_name(package_dir)
    install_data_files(prefix, package_dir)
    for required in (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg,
                     prefix / 'share' / pkg / 'package.xml'):
        if not required.is_file():
            raise SystemExit(f'{package_dir / "setup.py"}: data_files do not install {required}')

    lib = prefix / 'lib' / pkg
    lib.mkdir(parents=True, exist_ok=True)
    names = console_scripts(pkg)
    for stale in lib.iterdir():
        if stale.name not in names:
            stale.unlink()
    installed = []
    for name in names:
        source = prefix / 'bin' / name
        if not source.is_file():
            raise SystemExit(f'{source}: console script {name} of {pkg} was not installed by pip')
        target = lib / name
        shutil.copyfile(source, target)
        os.chmod(target, 0o755)
        installed.append(target)
    return installed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--prefix', type=Path, required=True, help='install prefix (the venv)')
    parser.add_argument('package_dirs', type=Path, nargs='+', help='ament_python package dirs')
    args = parser.parse_args()
    for package_dir in args.package_dirs:
        installed = lay_out(args.prefix.resolve(), package_dir.resolve())
        print(f'{package_dir.name}: {" ".join(p.name for p in installed)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
