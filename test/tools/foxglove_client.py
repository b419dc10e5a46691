"""A Foxglove WebSocket client for the tests (protocol ``foxglove.sdk.v1``), as the Foxglove app
speaks it: it reads the server's info and advertised channels, subscribes to channels, and
collects the messages (decoded by the channel's encoding: ros2msg CDR with mcap_ros2's own
decoder, JSON) and the server's time. Synchronous, on tornado's WebSocket client."""

from __future__ import annotations

import asyncio
import json
import struct
from collections import defaultdict
from dataclasses import dataclass

from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from tornado.websocket import websocket_connect

SUBPROTOCOL = "foxglove.sdk.v1"
_MESSAGE_DATA, _TIME = 1, 2  # binary opcodes of the server
_POLL = 0.1  # s: how often :meth:`FoxgloveClient.until` checks its condition without messages


@dataclass
class Received:
    """One message of a channel: its timestamp (ns) and decoded content."""

    timestamp: int
    value: object


class FoxgloveClient:
    """Connects at once; :meth:`read` takes what the server sent; :meth:`close` at the end."""

    def __init__(self, url: str, timeout: float = 10.0, decode: bool = True) -> None:
        """``decode`` False: keep each message's payload as bytes."""
        self.decode = decode
        self.loop = asyncio.new_event_loop()

        async def connect():
            return await websocket_connect(url, subprotocols=[SUBPROTOCOL],
                                           connect_timeout=timeout)
        self.conn = self.loop.run_until_complete(connect())
        self.server_info: dict | None = None
        self.channels: dict[str, dict] = {}  #: topic -> its advertisement
        self.messages: dict[str, list[Received]] = defaultdict(list)  #: topic -> received
        self.times: list[int] = []  #: the server's time broadcasts (ns)
        self._subscribed: dict[int, str] = {}  # subscription id -> topic
        self._decoders = DecoderFactory()

    def read(self, timeout: float) -> bool:
        """Take one message from the server, waiting up to ``timeout`` s; False if none came;
        ConnectionError once the server has closed the connection."""
        async def take() -> bool:
            try:
                async with asyncio.timeout(timeout):
                    self._take(await self.conn.read_message())
            except TimeoutError:
                return False
            return True
        return self.loop.run_until_complete(take())

    def until(self, done, timeout: float, what: str) -> None:
        """Read until ``done()`` is true; TimeoutError naming ``what`` after ``timeout`` s,
        ConnectionError if the server closes the connection before."""
        async def take() -> None:
            deadline = self.loop.time() + timeout
            while not done():  # checked at least every _POLL s, messages or not
                if self.loop.time() > deadline:
                    raise TimeoutError(f"timed out after {timeout} s waiting for {what}")
                try:
                    data = await asyncio.wait_for(self.conn.read_message(), _POLL)
                except TimeoutError:
                    continue
                self._take(data)
        self.loop.run_until_complete(take())

    def _take(self, data: str | bytes | None) -> None:
        """Dispatch one message of the server (None: the connection is closed)."""
        if data is None:
            raise ConnectionError("the server closed the connection")
        if isinstance(data, str):
            self._on_text(json.loads(data))
        elif data[0] == _MESSAGE_DATA:
            sub, stamp = struct.unpack_from("<IQ", data, 1)
            topic = self._subscribed[sub]
            payload = data[13:]
            self.messages[topic].append(
                Received(stamp, self._decode(topic, payload) if self.decode else payload))
        elif data[0] == _TIME:
            self.times.append(struct.unpack_from("<Q", data, 1)[0])

    def subscribe(self, topics) -> None:
        """Subscribe to advertised channels by topic."""
        subs = []
        for topic in topics:
            sub = len(self._subscribed) + 1
            self._subscribed[sub] = topic
            subs.append({"id": sub, "channelId": self.channels[topic]["id"]})
        self._send({"op": "subscribe", "subscriptions": subs})

    def _send(self, op: dict) -> None:
        async def send():
            await self.conn.write_message(json.dumps(op))
        self.loop.run_until_complete(send())

    def _on_text(self, op: dict) -> None:
        if op["op"] == "serverInfo":
            self.server_info = op
        elif op["op"] == "advertise":
            self.channels.update({c["topic"]: c for c in op["channels"]})
        elif op["op"] == "unadvertise":
            gone = set(op["channelIds"])
            self.channels = {t: c for t, c in self.channels.items() if c["id"] not in gone}

    def _decode(self, topic: str, payload: bytes) -> object:
        channel = self.channels[topic]
        if channel["encoding"] == "json":
            return json.loads(payload)
        schema = Schema(id=channel["id"], name=channel["schemaName"],
                        encoding=channel["schemaEncoding"], data=channel["schema"].encode())
        decode = self._decoders.decoder_for(channel["encoding"], schema)
        if decode is None:
            raise ValueError(f"{topic}: no decoder for {channel['encoding']} messages")
        return decode(payload)

    def close(self) -> None:
        """Close the connection and the client's event loop."""
        self.conn.close()
        self.loop.close()
