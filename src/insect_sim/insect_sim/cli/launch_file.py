"""The arguments of ``ros2 launch insect_sim hover.launch.py`` and the nodes they start.

The launch file's graph options are options of `insect-hover launch`, read from that command's
parser: the same names (the option's ``dest``: ``--controller-delay`` is ``controller_delay:=``),
defaults, choices and checks, so there is no second list of them (the inflow and aero choices
come from cli/arguments.add_load_model_arguments and dynamics/paper_loads, the controller's from
insect_stability.control_design.DESIGNS). Given the values, :func:`launch_graph` checks them as
the command does (cli/launch.check_options) and returns the nodes of the command's graph
(cli/launch.graph_specs) with their parameters, less the run settings that config/hover.yaml
gives the launch file (:data:`FILE_SETTINGS`).
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Mapping

from insect_sim.cli.arguments import UsageError

#: the `insect-hover launch` options (argparse dest) that are arguments of the launch file too
GRAPH_OPTIONS = ("inflow", "aero", "controller", "controller_delay", "input_weight_scale", "input_limit_deg",
                 "dither_deg")
#: what the launch file's nodes take from config/hover.yaml and not from the launcher's graph: the
#: run's settings, which the file's user edits (the launcher takes them as options or runs a script)
FILE_SETTINGS = ("steps_per_wingbeat", "load_mode", "max_steps", "method")
#: the launch file's value of an option that has no default (a launch argument is a string): not
#: given, the node's default
NOT_GIVEN = ""


@dataclass(frozen=True)
class LaunchArgument:
    name: str
    default: str
    description: str
    choices: list[str] | None


def _parser() -> argparse.ArgumentParser:
    from insect_sim.cli.launch import add_arguments
    parser = argparse.ArgumentParser(prog="hover.launch.py", exit_on_error=False, add_help=False)
    add_arguments(parser)
    return parser


def _actions(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    by_dest = {a.dest: a for a in parser._actions}
    return [by_dest[name] for name in GRAPH_OPTIONS]


def _text(value) -> str:
    return NOT_GIVEN if value is None else str(value)


def launch_arguments() -> list[LaunchArgument]:
    """The launch file's graph arguments, from `insect-hover launch`'s options."""
    out = []
    for action in _actions(_parser()):
        default = _text(action.default)
        help_text = (action.help or "") % {**vars(action), "default": default}
        out.append(LaunchArgument(action.dest, default, help_text,
                                  [str(c) for c in action.choices] if action.choices else None))
    return out


def _launch_names(message: str, actions) -> str:
    """An error of the command's checks in the launch file's words (``--controller-delay`` is
    ``controller_delay``)."""
    for action in sorted(actions, key=lambda a: -len(a.option_strings[0])):
        message = message.replace(action.option_strings[0], action.dest)
    return message


def parse_launch_arguments(values: Mapping[str, str]) -> argparse.Namespace:
    """The `insect-hover launch` options for the launch file's ``insect`` and graph arguments
    (missing ones: their defaults); a bad value raises UsageError naming the argument."""
    parser = _parser()
    actions = _actions(parser)
    argv = ["--insect", str(values.get("insect", parser.get_default("insect")))]
    for action in actions:
        text = str(values.get(action.dest, _text(action.default)))
        if text != NOT_GIVEN:
            argv += [action.option_strings[0], text]
    try:
        return parser.parse_args(argv)
    except argparse.ArgumentError as error:
        name = error.argument_name or ""
        given = next((str(values.get(a.dest, "")) for a in actions if name in a.option_strings), None)
        prefix = _launch_names(name, actions) + (f":={given}" if given is not None else "")
        raise UsageError(f"{prefix}: {error.message}") from None


def launch_graph(values: Mapping[str, str]) -> list[tuple[str, dict]]:
    """(node name, parameters) of every node the launch file starts, in start order: the nodes
    and parameters of `insect-hover launch`'s graph for these arguments (run until stopped, no
    script, no recorder), less :data:`FILE_SETTINGS`. The arguments are checked as the command
    checks its options (the trim, the controller's design): a bad one raises ValueError with one
    line naming it."""
    from insect_sim.cli.launch import check_options, graph_specs
    from insect_sim.graph.launcher import ros_params_of
    args = parse_launch_arguments(values)
    try:
        options = check_options(args)
    except ValueError as error:        # UsageError, InsectParameterError, TrimError, ...
        raise UsageError(_launch_names(str(error), _actions(_parser()))) from None
    return [(spec.name, {k: v for k, v in ros_params_of(spec.argv).items() if k not in FILE_SETTINGS})
            for spec in graph_specs(args, options)]
