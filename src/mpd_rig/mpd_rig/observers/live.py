"""The live view of a running rig: a Foxglove WebSocket server that serves its time series.

Open Foxglove (app or desktop), "Open connection", Foxglove WebSocket, ``ws://HOST:PORT``;
``config/foxglove_layout.json`` plots every channel. The sample channels (:data:`CHANNELS`)
split the time series columns (:data:`mpd_rig.timeseries.COLUMNS`) by what they show; each
message is one plant step: its sim time ``t`` and that channel's values, the same numbers as
the run's CSV row, stamped with the sim time (the server's clock, broadcast, follows it too).
Samples are ROS 2 messages of float64 fields (``ros2msg`` encoding, CDR: exact float64, NaN
where a value is missing, as in the CSV). :data:`ALARMS` carries every alarm raised or
cleared (JSON).

Publishing never waits for a client: a channel nobody subscribes is not encoded, and the
server keeps a bounded backlog per client, dropping the oldest messages of one that reads
too slowly. No ROS here: :meth:`LiveView.publish` takes columns as
:meth:`mpd_rig.observers.assembly.RunAssembler.pop_final` gives them.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping

import foxglove
import numpy as np
from foxglove import Channel, Context, Schema
from foxglove.websocket import Capability, ChannelView, Client, ServerListener

from ..timeseries import COLUMNS

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
#: messages kept per client that reads too slowly before the oldest are dropped: some 2 s of
#: every channel of a lock-step run at 5000 steps/s (the monitor publishes in bursts of its
#: store period)
BACKLOG = 65_536
#: s wall: how long :meth:`LiveView.close` leaves subscribed clients to take what is queued
#: for them (the server's stop drops it)
LINGER = 1.0
_MAX_T = 9e9  # s: the largest sim time whose stamp (ns) fits an int64
#: the sample channels: topic -> the time series columns each message carries (after t)
CHANNELS: dict[str, tuple[str, ...]] = {
    "/mpd/live/bottomhole": ("r", "p_bit", "p_bit_est", "q_bit", "q_bit_est"),
    "/mpd/live/choke": ("u_c", "z_c", "saturated", "mode"),
    "/mpd/live/adaptive": ("p_bit_hat", "omega_hat", "theta_hat", "sigma_hat", "eta_hat"),
    "/mpd/live/estimator": ("zeta_est", "p_bit_correction"),
    "/mpd/live/topside": ("p_pump", "p_choke", "q_pump", "q_choke", "q_back"),
}
ALARMS = "/mpd/live/alarms"
#: each column's meaning and unit, the comment of its field in the channel's schema
UNITS = {
    "t": "sim time [s]",
    "r": "bottomhole pressure set-point r [bar]",
    "p_bit": "bottomhole pressure p_bit (the plant's truth) [bar]",
    "p_bit_est": "estimated bottomhole pressure p_bar_bit [bar]",
    "q_bit": "bit flow q_bit (the plant's truth) [m^3/s]",
    "q_bit_est": "estimated bit flow q_bar_bit [m^3/s]",
    "u_c": "commanded choke opening u_c [-], 0 closed .. 1 open",
    "z_c": "measured choke opening z_c [-], 0 closed .. 1 open",
    "saturated": "1 if u_c was clipped to the opening limits, else 0",
    "mode": "control mode: 0 L1, 1 hold, 2 manual, 3 PI",
    "p_bit_hat": "state predictor output p_hat_bit [bar]",
    "omega_hat": "adaptive input gain omega_hat [bar/s per unit opening]",
    "theta_hat": "adaptive state parameter theta_hat [1/s]",
    "sigma_hat": "adaptive matched disturbance sigma_hat [bar/s]",
    "eta_hat": "lumped adaptive uncertainty eta_hat [bar/s]",
    "zeta_est": "estimated lumped pressure term zeta_bar [bar]",
    "p_bit_correction": "telemetry bias correction in p_bit_est [bar]",
    "p_pump": "pump (standpipe) pressure p_pump [bar]",
    "p_choke": "choke pressure p_choke [bar]",
    "q_pump": "main pump flow q_pump [m^3/s]",
    "q_choke": "choke flow q_choke [m^3/s]",
    "q_back": "back-pressure pump flow q_back [m^3/s]",
}
_CDR_LE = b"\x00\x01\x00\x00"  # CDR encapsulation header: plain CDR, little endian
_ALARM_SCHEMA = {
    "title": "mpd_live.Alarm",
    "type": "object",
    "properties": {"t": {"type": "number", "description": UNITS["t"]},
                   "node": {"type": "string"}, "code": {"type": "string"},
                   "active": {"type": "boolean", "description": "raised (true), cleared"},
                   "message": {"type": "string"}},
}


#: the layout's plots, three columns of three: title -> the columns plotted
PLOTS: dict[str, tuple[str, ...]] = {
    "Bottomhole pressure [bar]": ("r", "p_bit", "p_bit_est", "p_bit_hat"),
    "Choke opening [-]": ("u_c", "z_c"),
    "Control mode (0 L1, 1 hold, 2 manual, 3 PI), saturated": ("mode", "saturated"),
    "Flows [m^3/s]": ("q_bit", "q_bit_est", "q_pump", "q_choke", "q_back"),
    "Top-side pressures [bar]": ("p_pump", "p_choke"),
    "Estimator: zeta_bar, telemetry correction [bar]": ("zeta_est", "p_bit_correction"),
    "sigma_hat, eta_hat [bar/s]": ("sigma_hat", "eta_hat"),
    "omega_hat [bar/s per unit opening]": ("omega_hat",),
    "theta_hat [1/s]": ("theta_hat",),
}
LAYOUT_FILE = "foxglove_layout.json"  #: in the configuration folder (config/)


class LiveViewError(OSError):
    """The live view's server cannot start (a port in use, an unknown host)."""


def parse_address(text: str) -> tuple[str, int]:
    """``[HOST:]PORT`` as (host, port); the host defaults to :data:`DEFAULT_HOST`, port 0
    picks a free one; ValueError on anything else."""
    host, sep, port = text.strip().rpartition(":")
    if not sep:
        host = DEFAULT_HOST
    if not port.isdigit() or int(port) > 65535 or (sep and not host):
        raise ValueError(f"live view address must be [HOST:]PORT with PORT in 0..65535, "
                         f"got {text!r}")
    return host, int(port)


def sample_schema(topic: str) -> str:
    """The ros2msg definition of a sample channel's messages: t, then its columns, float64."""
    return "".join(f"# {UNITS[c]}\nfloat64 {c}\n" for c in ("t", *CHANNELS[topic]))


def schema_name(topic: str) -> str:
    """The message type name of a sample channel, e.g. ``mpd_live/msg/Bottomhole``."""
    return "mpd_live/msg/" + topic.rsplit("/", 1)[-1].capitalize()


def topic_of(column: str) -> str:
    """The sample channel that carries a column."""
    return next(topic for topic, columns in CHANNELS.items() if column in columns)


def _split(items: list[tuple[float, object]], direction: str) -> object:
    """Weighted panels (weight, id or tree) as a layout's binary split tree in ``direction``
    ("row": side by side, "column": one above the other)."""
    if len(items) == 1:
        return items[0][1]
    half = len(items) // 2
    first, second = items[:half], items[half:]
    share = sum(w for w, _ in first) / sum(w for w, _ in items)
    return {"first": _split(first, direction), "second": _split(second, direction),
            "direction": direction, "splitPercentage": round(100 * share, 3)}


def layout() -> dict:
    """The Foxglove layout of the live view (the format Foxglove exports and imports): the
    :data:`PLOTS` against sim time, three columns of three, beside the alarms."""
    config: dict[str, dict] = {}
    for i, (title, columns) in enumerate(PLOTS.items()):
        config[f"Plot!live{i}"] = {
            "title": title,
            "paths": [{"value": f"{topic_of(c)}.{c}", "label": c, "enabled": True,
                       "timestampMethod": "receiveTime"} for c in columns],
            "xAxisVal": "timestamp", "xAxisLabel": "sim time [s]", "showLegend": True,
            "legendDisplay": "floating", "showXAxisLabels": True, "showYAxisLabels": True,
            "isSynced": True}
    config["RawMessages!alarms"] = {"topicPath": ALARMS, "expansion": "all"}
    plots = list(config)[:-1]
    columns = [(2.0, _split([(1.0, p) for p in plots[i:i + 3]], "column"))
               for i in range(0, len(plots), 3)]
    return {"configById": config, "globalVariables": {}, "userNodes": {},
            "playbackConfig": {"speed": 1},
            "layout": _split([*columns, (1.0, "RawMessages!alarms")], "row")}


def layout_json() -> str:
    """:func:`layout` as the text of :data:`LAYOUT_FILE` (indented, with a final newline)."""
    return json.dumps(layout(), indent=2) + "\n"


class _Listener(ServerListener):
    """Reports clients subscribing and unsubscribing."""

    def __init__(self, report: Callable[[str], None]) -> None:
        self.report = report

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        self.report(f"client {client.id} subscribed to {channel.topic}")

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        self.report(f"client {client.id} unsubscribed from {channel.topic}")


class LiveView:
    """A Foxglove WebSocket server with the rig's channels; :meth:`publish` the time series
    as it goes, :meth:`alarm` each alarm, :meth:`close` at the end."""

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                 name: str = "mpd rig", report: Callable[[str], None] | None = None,
                 backlog: int = BACKLOG) -> None:
        """Serve on ``host``:``port`` (0: a free port, see :attr:`port`); LiveViewError if it
        cannot (the port in use, the host unknown). ``report`` is told of each client's
        subscriptions (from the server's thread); ``backlog``: messages kept per client."""
        self.context = Context()
        try:
            self.server = foxglove.start_server(
                name=name, host=host, port=port, context=self.context,
                capabilities=[Capability.Time], message_backlog_size=backlog,
                server_listener=_Listener(report) if report else None)
        except RuntimeError as exc:
            raise LiveViewError(f"live view: cannot serve on {host}:{port} ({exc}); another "
                                "live view or program may use the port: give another port, "
                                "or 0 for a free one") from None
        self.host = host
        self.port: int = self.server.port  #: the port served (the free one picked for 0)
        self.samples = {topic: Channel(topic, message_encoding="cdr", context=self.context,
                                       schema=Schema(name=schema_name(topic),
                                                     encoding="ros2msg",
                                                     data=sample_schema(topic).encode()))
                        for topic in CHANNELS}
        self.alarms = Channel(ALARMS, schema=_ALARM_SCHEMA, context=self.context)
        self.report = report
        self.published = 0  #: sample messages logged to a subscribed channel so far
        self.unstamped = 0  #: rows and alarms not served: no sim time in 0 .. 9e9 s

    @property
    def url(self) -> str:
        """The address a Foxglove client opens."""
        return f"ws://{self.host}:{self.port}"

    @property
    def app_url(self) -> str:
        """The Foxglove web app's address that opens :attr:`url` as its data source."""
        return self.server.app_url() or ""

    def publish(self, columns: Mapping[str, np.ndarray]) -> int:
        """Serve rows of the time series (columns of :data:`COLUMNS`, ``t`` in sim s): one
        message per row on each subscribed channel; return how many messages. A row whose
        ``t`` cannot be a stamp (NaN, negative: a forged frame's) is counted in
        :attr:`unstamped`, not served."""
        missing = set(COLUMNS) - set(columns)
        if missing:
            raise ValueError(f"live view: rows without the columns {sorted(missing)}")
        t = np.asarray(columns["t"], dtype=float)
        usable = np.isfinite(t) & (t >= 0.0) & (t <= _MAX_T)
        if not usable.all():
            self.unstamped += int((~usable).sum())
            columns = {c: np.asarray(v)[usable] for c, v in columns.items()}
            t = t[usable]
        if not len(t):
            return 0
        stamps = np.rint(t * 1e9).astype(np.int64).tolist()  # sim time [ns]
        sent = 0
        for topic, channel in self.samples.items():
            if not channel.has_sinks():
                continue
            table = np.column_stack([t, *(columns[c] for c in CHANNELS[topic])])
            data = np.ascontiguousarray(table, dtype="<f8").tobytes()
            size = 8 * table.shape[1]  # bytes of one message's fields
            log = channel.base.log  # Channel.log without its per-call type checks: bytes
            for i, stamp in enumerate(stamps):
                log(_CDR_LE + data[i * size:(i + 1) * size], stamp, None)
            sent += len(stamps)
        self.server.broadcast_time(stamps[-1])
        self.published += sent
        return sent

    def alarm(self, t: float, node: str, code: str, active: bool, message: str) -> None:
        """Serve an alarm raised (``active``) or cleared at sim time ``t`` (s); one whose
        ``t`` cannot be a stamp is counted in :attr:`unstamped`, not served."""
        if not (math.isfinite(t) and 0.0 <= t <= _MAX_T):
            self.unstamped += 1
        elif self.alarms.has_sinks():
            text = json.dumps({"t": t, "node": node, "code": code, "active": bool(active),
                               "message": message})
            self.alarms.log(text, log_time=round(t * 1e9))

    def close(self) -> None:
        """Stop the server (its clients are disconnected); if a client is subscribed, after
        :data:`LINGER` s, for it to take the end of the run."""
        subscribed = any(c.has_sinks() for c in (*self.samples.values(), self.alarms))
        if subscribed:
            time.sleep(LINGER)
        self.server.stop()
        if self.unstamped and self.report:
            self.report(f"{self.unstamped} rows and alarms not served: no sim time in "
                        f"0 .. {_MAX_T:g} s")


def main() -> None:
    """``python -m mpd_rig.observers.live``: print the layout file's text
    (config/foxglove_layout.json)."""
    print(layout_json(), end="")


if __name__ == "__main__":
    main()
