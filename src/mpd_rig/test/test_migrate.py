"""Messages recorded under an older definition of their type (mpd_rig.bags.migrate)."""

import math

import numpy as np
import pytest
from mpd_interfaces.msg import BottomholeEstimateFrame, TopsideFrame
from mpd_rig.bags.migrate import SchemaError, decode, encode_current, is_current
from mpd_rig.bags.msgdefs import full_definition
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ESTIMATE = "mpd_interfaces/msg/BottomholeEstimateFrame"


def _older(type_name: str, drop: str) -> str:
    """Today's definition of the type without the line declaring field ``drop``."""
    return "\n".join(line for line in full_definition(type_name).splitlines()
                     if not line.strip().endswith(f" {drop}"))


def _recorded(type_name: str, schema: str, **fields) -> bytes:
    """CDR bytes of a message written under ``schema`` (rosbags, as a recorder would)."""
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(schema, type_name))
    cls = store.types[type_name]
    header = store.types["std_msgs/msg/Header"](
        stamp=store.types["builtin_interfaces/msg/Time"](sec=3, nanosec=50_000_000),
        frame_id="")
    values = {}
    for name, _ in store.fielddefs[type_name][1]:
        if name == "header":
            values[name] = header
        elif name in fields:
            values[name] = fields[name]
        elif name == "status":
            values[name] = ""
        else:
            values[name] = np.array([], dtype=np.float64)
    return store.serialize_cdr(cls(**values), type_name)


def test_an_estimate_frame_without_p_choke_is_read_into_todays_type():
    schema = _older(ESTIMATE, "p_choke")
    assert not is_current(ESTIMATE, schema)
    data = _recorded(ESTIMATE, schema, step=np.array([304, 305], dtype=np.uint64),
                     t=np.array([3.04, 3.05]), p_bit_est=np.array([340.5, 340.25]),
                     valid=np.array([True, False]), status="ok")
    msg = decode(ESTIMATE, schema, data)
    assert isinstance(msg, BottomholeEstimateFrame)
    assert list(msg.step) == [304, 305] and list(msg.t) == [3.04, 3.05]
    assert list(msg.p_bit_est) == [340.5, 340.25] and list(msg.valid) == [True, False]
    # added since: "not recorded", one per sample (every array of a frame is as long as step)
    assert len(msg.p_choke) == 2 and all(math.isnan(p) for p in msg.p_choke)
    assert msg.status == "ok"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (3, 50_000_000)
    again = deserialize_message(encode_current(ESTIMATE, schema, data), BottomholeEstimateFrame)
    assert list(again.p_bit_est) == list(msg.p_bit_est) and len(again.p_choke) == 2


def test_todays_definition_is_decoded_as_it_is():
    frame = TopsideFrame(step=[1], t=[0.01], p_pump=[90.0])
    data = serialize_message(frame)
    name = "mpd_interfaces/msg/TopsideFrame"
    # comments and spacing do not make a definition another one
    commented = "# a comment\n\n" + full_definition(name).replace("float64 dt", "float64   dt  # s")
    for schema in ("", full_definition(name), commented):
        assert is_current(name, schema)
        assert encode_current(name, schema, data) is data
        assert decode(name, schema, data) == frame


def test_a_field_whose_type_changed_is_an_error_naming_it():
    schema = full_definition(ESTIMATE).replace("bool[] valid", "float64[] valid")
    data = _recorded(ESTIMATE, schema, step=np.array([1], dtype=np.uint64),
                     valid=np.array([0.5]))
    with pytest.raises(SchemaError, match=r"valid was float64\[\], today bool\[\]"):
        decode(ESTIMATE, schema, data)


def test_an_unreadable_recorded_definition_is_an_error():
    with pytest.raises(SchemaError, match="does not decode with the recorded definition"):
        decode(ESTIMATE, "float64[] t\nthis is not a field line !!\n", b"\x00\x01\x00\x00")


def test_nested_messages_and_sequences_of_them_are_carried_over():
    # /diagnostics as recorded when DiagnosticStatus had no hardware_id (a made-up older
    # definition): every status and key-value pair is copied, hardware_id takes its default
    name = "diagnostic_msgs/msg/DiagnosticArray"
    schema = _older(name, "hardware_id")
    assert not is_current(name, schema)
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(schema, name))
    t = store.types
    status = [t["diagnostic_msgs/msg/DiagnosticStatus"](
        level=b, name=f"mpd/{who}", message="ok",
        values=[t["diagnostic_msgs/msg/KeyValue"](key="step", value=str(100 * b))])
        for b, who in ((0, "plant"), (1, "estimator"))]
    header = t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=7, nanosec=0),
                                      frame_id="")
    data = store.serialize_cdr(t[name](header=header, status=status), name)
    msg = decode(name, schema, data)
    assert [(s.level, s.name, s.message, s.hardware_id) for s in msg.status] == [
        (b"\x00", "mpd/plant", "ok", ""), (b"\x01", "mpd/estimator", "ok", "")]
    assert [(kv.key, kv.value) for s in msg.status for kv in s.values] == [
        ("step", "0"), ("step", "100")]
    assert msg.header.stamp.sec == 7
    again = deserialize_message(serialize_message(msg), type(msg))  # as mpd-replay sends it
    assert [s.level for s in again.status] == [b"\x00", b"\x01"]
