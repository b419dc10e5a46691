"""A Foxglove client of the rig's live view for the lock-step benchmark, as Foxglove with the
layout open: every channel subscribed, every message taken (not decoded).

``python live_client.py URL --out FILE``: connects to the observer's live view at URL,
subscribes to every advertised channel and reads until the server closes the connection (the
observer's end) or SIGTERM; then writes JSON ``{"received": {topic: n}, "times": n}``. The
client is the tests' (test/tools/foxglove_client.py).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from mpd_rig.observers.live import ALARMS, CHANNELS

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test" / "tools"))
from foxglove_client import FoxgloveClient  # noqa: E402


def _stop(signum, frame) -> None:
    raise SystemExit(0)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("url")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    signal.signal(signal.SIGTERM, _stop)
    client = FoxgloveClient(args.url, decode=False)
    try:
        client.until(lambda: set(client.channels) == {*CHANNELS, ALARMS}, 30.0,
                     "the advertised channels")
        client.subscribe([*CHANNELS, ALARMS])
        client.until(lambda: False, 1e9, "the end of the run")
    except ConnectionError:
        pass
    finally:
        args.out.write_text(json.dumps({
            "received": {t: len(m) for t, m in client.messages.items()},
            "times": len(client.times)}))
        client.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
