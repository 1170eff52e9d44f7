#!/usr/bin/env bash
# The project's two commands (README.md). Both set up .venv first (scripts/setup.sh; quick when
# nothing changed), then:
#
#   scripts/hover.sh demo [ARGS...]   run the main job end to end (`insect-hover demo ARGS...`:
#                                     analysis vs the paper, a recorded bus run, identification
#                                     online and offline, report in out/<insect>/report.md)
#   scripts/hover.sh test [ARGS...]   lint (ruff, config in ruff.toml), then the tests (pytest
#                                     over test/ and src/*/test/; ARGS go to pytest); a lint
#                                     finding fails the command before any test runs
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv=${INSECT_HOVER_VENV:-$repo/.venv}

usage() { sed -n '2,10p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
[ $# -ge 1 ] || { usage >&2; exit 2; }
command=$1; shift
case "$command" in
  demo|test) ;;
  -h|--help|help) usage; exit 0 ;;
  *) printf 'hover.sh: unknown command %s\n' "$command" >&2; usage >&2; exit 2 ;;
esac

"$repo/scripts/setup.sh"

# What `ros2 run` needs to find the packages (the wheels' ament index is in the venv too), and
# the bus settings of every local run: no multicast on the LAN, Fast DDS.
export AMENT_PREFIX_PATH=$venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
export RMW_IMPLEMENTATION=${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}
export PYTHONUNBUFFERED=1

case "$command" in
  demo) exec "$venv/bin/insect-hover" demo "$@" ;;
  test)
    cd "$repo"
    "$venv/bin/ruff" check --quiet . || { printf 'hover.sh: lint failed (ruff check, see above)\n' >&2; exit 1; }
    exec "$venv/bin/python" -m pytest "$@" ;;
esac
