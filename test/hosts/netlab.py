"""Hosts on one machine for the tests: Linux network namespaces joined by veth pairs and a
bridge, and link faults as nftables rules inside them (this kernel has no netem).

Each host is a namespace with ``lo`` and ``eth0`` (10.213.0.N/24); the bridge lives in a
namespace of its own, so nothing of the lab touches the machine's own network. Faults are
tables of their own in a host's namespace (``inet mpd_<name>``), so one can be removed without
touching another, and each rule counts what it dropped.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from collections.abc import Sequence

SUBNET = "10.213.0"


def missing() -> str:
    """Why namespaces cannot be made here ("" if they can)."""
    if os.geteuid() != 0:
        return "network namespaces need root"
    for tool in ("ip", "nft"):
        if shutil.which(tool) is None:
            return f"{tool} is not installed (Debian packages iproute2, nftables)"
    probe = f"mpdprobe{os.getpid()}"
    made = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if made.returncode != 0:
        return f"ip netns add failed: {made.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return ""


def _run(argv: Sequence[str], stdin: str | None = None) -> str:
    done = subprocess.run(list(argv), input=stdin, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} failed: {done.stderr.strip()}")
    return done.stdout


def nft(ns: str, *args: str, stdin: str | None = None) -> str:
    """Run ``nft ARGS`` in the namespace ``ns``; its output."""
    return _run(["ip", "netns", "exec", ns, "nft", *args], stdin=stdin)


def drop_counts(ruleset_json: str) -> dict[str, int]:
    """Packets counted by each commented rule of an ``nft -j list ...`` output, by comment."""
    found: dict[str, int] = {}
    for item in json.loads(ruleset_json)["nftables"]:
        rule = item.get("rule")
        if rule and "comment" in rule:
            packets = sum(e["counter"]["packets"] for e in rule["expr"] if "counter" in e)
            found[rule["comment"]] = found.get(rule["comment"], 0) + packets
    return found


class NetLab:
    """Hosts (network namespaces) on one bridge; a context manager that removes them."""

    def __init__(self, hosts: Sequence[str], tag: str = "") -> None:
        self.tag = tag or f"mpd{os.getpid() % 100000}"
        self.hosts = list(hosts)
        self.address = {h: f"{SUBNET}.{i + 1}" for i, h in enumerate(self.hosts)}
        self.switch = f"{self.tag}-sw"

    def ns(self, host: str) -> str:
        """The namespace of a host."""
        return f"{self.tag}-{host}"

    def prefix(self, host: str) -> list[str]:
        """The command prefix that runs a process on a host."""
        return ["ip", "netns", "exec", self.ns(host)]

    def peers(self, host: str) -> list[str]:
        """The addresses of the other hosts."""
        return [a for h, a in self.address.items() if h != host]

    def up(self) -> NetLab:
        """Make the namespaces, the bridge and one veth pair per host."""
        self.down()
        _run(["ip", "netns", "add", self.switch])
        _run(["ip", "-n", self.switch, "link", "add", "br0", "type", "bridge"])
        _run(["ip", "-n", self.switch, "link", "set", "br0", "up"])
        for i, host in enumerate(self.hosts):
            ns, port = self.ns(host), f"p{i}"
            _run(["ip", "netns", "add", ns])
            _run(["ip", "-n", self.switch, "link", "add", port, "type", "veth", "peer", "name",
                  "eth0", "netns", ns])
            _run(["ip", "-n", self.switch, "link", "set", port, "master", "br0", "up"])
            _run(["ip", "-n", ns, "addr", "add", f"{self.address[host]}/24", "dev", "eth0"])
            _run(["ip", "-n", ns, "link", "set", "eth0", "up"])
            _run(["ip", "-n", ns, "link", "set", "lo", "up"])
        return self

    def down(self) -> None:
        """Remove every namespace of this lab (their veth ends go with them)."""
        for ns in [self.switch, *(self.ns(h) for h in self.hosts)]:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)

    def __enter__(self) -> NetLab:
        return self.up()

    def __exit__(self, *exc) -> None:
        self.down()

    # ----- faults
    def nft(self, host: str, script: str) -> None:
        """Load an nftables script into a host's namespace."""
        nft(self.ns(host), "-f", "-", stdin=script)

    def counters(self, host: str) -> dict[str, int]:
        """Packets counted so far by each rule of a host, by the rule's comment."""
        return drop_counts(nft(self.ns(host), "-j", "list", "ruleset"))


def table(name: str, input_rules: Sequence[str] = (), output_rules: Sequence[str] = (),
          verdict: str = "drop") -> str:
    """An nftables script: table ``inet mpd_<name>`` with filter chains on input and output
    holding the given rules (each counted, with ``verdict``, commented with ``name``)."""
    lines = [f"table inet mpd_{name} {{"]
    for chain, hook, rules in (("in", "input", input_rules), ("out", "output", output_rules)):
        lines.append(f"  chain {chain} {{ type filter hook {hook} priority 0; policy accept;")
        lines += [f'    {rule} counter {verdict} comment "{name}"' for rule in rules]
        lines.append("  }")
    return "\n".join(lines + ["}"]) + "\n"


def traffic() -> str:
    """Counts, drops nothing: UDP packets in on the link ("link") and multicast packets out
    ("multicast")."""
    return ("table inet mpd_traffic {\n"
            "  chain in { type filter hook input priority 0; policy accept;\n"
            '    iifname "eth0" meta l4proto udp counter comment "link"\n  }\n'
            "  chain out { type filter hook output priority 0; policy accept;\n"
            '    ip daddr 224.0.0.0/4 counter comment "multicast"\n  }\n}\n')


def loss(percent: int) -> str:
    """Random loss of ``percent`` % of the packets a host receives on its link."""
    return table("loss", [f'iifname "eth0" numgen random mod 100 < {percent}'])


def cut(peer_address: str, name: str = "cut") -> str:
    """No packets between this host and one peer, either way."""
    return table(name, [f"ip saddr {peer_address}"], [f"ip daddr {peer_address}"])


def partition(name: str = "partition") -> str:
    """No packets between this host and any other."""
    return table(name, ['iifname "eth0"'], ['oifname "eth0"'])


def remove(name: str) -> str:
    """The nftables script that removes a fault table."""
    return f"delete table inet mpd_{name}\n"
