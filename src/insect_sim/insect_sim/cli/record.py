"""`insect-hover record FILE.mcap`: run the recorder node (see insect_sim.nodes.recorder_node)."""
import argparse

from insect_sim.nodes import recorder_node


def add_arguments(parser: argparse.ArgumentParser) -> None:
    recorder_node.add_arguments(parser)


def run(args: argparse.Namespace) -> int:
    return recorder_node.run(args)
