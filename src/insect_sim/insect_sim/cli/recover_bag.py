"""`insect-hover recover-bag DAMAGED.mcap FIXED.mcap`: copy the readable messages of a bag that
was not finalised (a recorder killed with SIGKILL, a file cut short) to a new finalised bag.

Every complete chunk is kept; the chunk that was being written when the recorder died is lost.
The source is validated first (a corrupt or non-ROS file is an error and nothing is written).
"""
import argparse
import sys

from insect_sim.cli.arguments import check_output_file
from insect_sim.recording import bag_io


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('source', metavar='DAMAGED.mcap', help='the bag to recover')
    parser.add_argument('destination', metavar='FIXED.mcap', help='the finalised copy to write')
    parser.add_argument('--force', '--overwrite', dest='overwrite', action='store_true',
                        help='replace FIXED.mcap if it exists (default: refuse)')


def run(args: argparse.Namespace) -> int:
    check_output_file(args.destination, force=args.overwrite)
    try:
        bag = bag_io.recover_bag(args.source, args.destination, overwrite=args.overwrite)
    except FileExistsError as error:
        print(f'recover-bag: error: {error}', file=sys.stderr)
        return 2
    except bag_io.BagError as error:
        print(f'recover-bag: error: {error}', file=sys.stderr)
        return 2
    status = bag.note or 'the source was finalised; all messages copied'
    print(f'recover-bag: {args.source}: {status}')
    print(f'recover-bag: wrote {bag.message_count} messages on {len(bag.topics)} topics to '
          f'{args.destination} (finalised)')
    return 0
