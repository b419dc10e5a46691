"""``mpd-hosts-env``: the Fast DDS profile and environment of a rig process on this host, for a
rig across hosts (:mod:`mpd_rig.processes.hosts`)."""

from __future__ import annotations

import argparse
import ipaddress
import shlex
from pathlib import Path

from ..processes.hosts import HEARTBEAT_PERIOD, host_env, profile_xml
from .pipes import pipe_safe


def _address(text: str) -> str:
    try:
        return str(ipaddress.IPv4Address(text))
    except ValueError:
        if text and all(c.isalnum() or c in "-." for c in text):
            return text  # a host name
        raise argparse.ArgumentTypeError(f"not an IPv4 address or host name: {text!r}") \
            from None


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    """``mpd-hosts-env``: write the Fast DDS profile and print the ``export`` lines of a rig
    process on this host (``eval "$(mpd-hosts-env --peer 10.0.0.2 --peer 10.0.0.3)"``)."""
    p = argparse.ArgumentParser(prog="mpd-hosts-env", description=main.__doc__)
    p.add_argument("--peer", action="append", type=_address, required=True,
                   help="address of another host of the rig (repeat for each)")
    p.add_argument("--profile", default="mpd_fastdds.xml",
                   help="the Fast DDS profile to write (default: ./mpd_fastdds.xml)")
    p.add_argument("--heartbeat", type=float, default=HEARTBEAT_PERIOD,
                   help=f"reliable writers' heartbeat period, s (default {HEARTBEAT_PERIOD})")
    args = p.parse_args(argv)
    try:
        xml = profile_xml(args.heartbeat)
    except ValueError as e:
        p.error(str(e))
    Path(args.profile).write_text(xml)
    for name, value in host_env(args.peer, args.profile).items():
        print(f"export {name}={shlex.quote(value)}")
    return 0
