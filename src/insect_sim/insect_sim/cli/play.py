"""`insect-hover play FILE.mcap`: run the player node (see insect_sim.nodes.player_node)."""
import argparse

from insect_sim.nodes import player_node


def add_arguments(parser: argparse.ArgumentParser) -> None:
    player_node.add_arguments(parser)


def run(args: argparse.Namespace) -> int:
    return player_node.run(args)
