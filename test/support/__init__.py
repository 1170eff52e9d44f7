"""Helpers shared by the tests in test/ and src/*/test/ (importable as ``support`` once the root
conftest.py has put test/ on sys.path): :mod:`.ros_domains` (domain ids held by lock files) and
:mod:`.processes` (child processes and their ROS environment)."""
