"""``mpd-bag``: inspect and repair the rig's bags (``info``, ``recover``)."""

from __future__ import annotations

import argparse
import sys

import yaml

from ..bags.bagio import recover
from .pipes import pipe_safe


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mpd-bag", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="metadata of a bag and of each of its files").add_argument("bag")
    sub.add_parser("recover", help="rewrite a bag whose recorder was killed into a complete "
                   "bag (MCAP summary and metadata.yaml)").add_argument("bag")
    args = parser.parse_args(argv)
    try:
        if args.command == "recover":
            meta = recover(args.bag)["rosbag2_bagfile_information"]
            print(f"recovered {meta['message_count']} messages, "
                  f"{meta['duration']['nanoseconds'] * 1e-9:.3f} s, into {args.bag} "
                  f"({len(meta['files'])} file(s))")
            return 0
        from pathlib import Path

        meta = yaml.safe_load((Path(args.bag) / "metadata.yaml").read_text())
        info = meta["rosbag2_bagfile_information"]
        print(f"Files:       {len(info['files'])}")
        for f in info["files"]:
            path = Path(args.bag) / f["path"]
            size = f"{path.stat().st_size:12d} B" if path.is_file() else "     missing"
            print(f"  {f['path']:28s} {size}  start "
                  f"{f['starting_time']['nanoseconds_since_epoch'] * 1e-9:11.3f} s  duration "
                  f"{f['duration']['nanoseconds'] * 1e-9:9.3f} s {f['message_count']:8d} msgs")
        print(f"Duration:    {info['duration']['nanoseconds'] * 1e-9:.3f} s")
        print(f"Start:       {info['starting_time']['nanoseconds_since_epoch'] * 1e-9:.3f} s")
        print(f"Messages:    {info['message_count']}")
        for t in info["topics_with_message_count"]:
            md = t["topic_metadata"]
            print(f"  {md['name']:28s} {md['type']:42s} {t['message_count']:8d}")
        return 0
    except (OSError, ValueError, KeyError, TypeError, yaml.YAMLError) as exc:
        print(f"mpd-bag: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
