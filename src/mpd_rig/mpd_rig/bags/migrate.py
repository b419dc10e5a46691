"""Messages recorded under an older definition of their type, carried into today's type.

A bag stores each topic's message definition (the MCAP schema, ``ros2msg``: the ``.msg`` text
and its dependencies, :mod:`mpd_rig.bags.msgdefs`). When a type of ``mpd_interfaces`` has changed
since the bag was recorded (``BottomholeEstimateFrame`` gained ``p_choke``, for example), its
recorded CDR bytes no longer decode as today's type. :func:`decode` reads such a message with
the definition the bag stores (rosbags) and copies it into today's class: a field of both is
copied, a field since removed is dropped, and a field added since keeps its default (0, "",
an empty array), except a float array of a frame (a type with a per-sample ``step`` array):
it is filled with NaN, one per sample ("not recorded"), since every array of a frame is as
long as ``step``. A field whose type changed cannot be carried over: :class:`SchemaError`.
Definitions are compared without their comments and blank lines.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message

from .msgdefs import full_definition, message_class


class SchemaError(ValueError):
    """A recorded message that cannot be carried into today's type."""


def _fields(definition: str) -> tuple[str, ...]:
    """The definition's field and separator lines, without comments and spacing."""
    lines = (" ".join(line.split("#", 1)[0].split()) for line in definition.splitlines())
    return tuple(line for line in lines if line)


def _declared(definition: str) -> dict[str, str]:
    """{field name: declared type} of the definition's own type (not its dependencies)."""
    declared = {}
    for line in _fields(definition):
        if line.startswith("=="):
            break
        kind, _, rest = line.partition(" ")
        if "=" not in rest:  # not a constant
            declared[rest.split(" ", 1)[0]] = kind
    return declared


@functools.cache
def is_current(type_name: str, schema: str) -> bool:
    """True when ``schema`` (a stored definition; "" for none) is today's definition of the
    type, or when there is nothing to compare (no stored definition, or no ``.msg`` file)."""
    if not schema:
        return True
    try:
        today = full_definition(type_name)
    except FileNotFoundError:
        return True
    return _fields(schema) == _fields(today)


@functools.cache
def _typestore(type_name: str, schema: str):
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    try:
        store.register(get_types_from_msg(schema, type_name))
    except Exception as exc:  # rosbags raises its own parser errors
        raise SchemaError(f"{type_name}: the recorded definition cannot be read "
                          f"({type(exc).__name__}: {exc})") from None
    return store


def _value(old: object, target: object, name: str, kind: str) -> object:
    """The recorded value of field ``name`` (rosbags form) in today's form (rclpy takes an
    int for a ``byte`` field and serializes garbage: a byte is given as bytes)."""
    if kind == "octet":
        return bytes([old])
    if isinstance(old, np.ndarray):
        if kind.startswith("sequence<octet") or kind.startswith("octet["):
            return [bytes([int(b)]) for b in old]
        return old.tolist()
    if hasattr(old, "__msgtype__"):  # a nested message: filled field by field
        _copy(old, getattr(target, name))
        return getattr(target, name)
    if isinstance(old, list):  # a sequence of messages
        element = message_class(kind.split("<", 1)[1].split(",", 1)[0].rstrip(">"))
        items = []
        for item in old:
            new = element()
            _copy(item, new)
            items.append(new)
        return items
    return old


def _copy(old: object, target: object) -> None:
    """Copy every field ``old`` (rosbags) and ``target`` (rclpy) share into ``target``; a
    float array added since to a frame gets a NaN per sample."""
    fields = target.get_fields_and_field_types()
    for name, kind in fields.items():
        if not hasattr(old, name):  # added since the recording
            if kind == "sequence<double>" and fields.get("step", "").startswith("sequence<"):
                setattr(target, name, [math.nan] * len(old.step))
            continue
        value = _value(getattr(old, name), target, name, kind)
        if value is getattr(target, name):
            continue
        try:
            setattr(target, name, value)
        except (AssertionError, TypeError, ValueError) as exc:
            raise SchemaError(f"{type(target).__name__}.{name} was recorded as "
                              f"{type(getattr(old, name)).__name__}, today it is {kind}: "
                              f"{exc}") from None


@functools.cache
def _check_types(type_name: str, schema: str) -> None:
    """SchemaError if a field of both definitions changed its declared type."""
    today = _declared(full_definition(type_name))
    changed = [f"{name} was {kind}, today {today[name]}"
               for name, kind in _declared(schema).items() if today.get(name, kind) != kind]
    if changed:
        raise SchemaError(f"{type_name}: a field changed its type since the recording: "
                          + "; ".join(changed))


def decode(type_name: str, schema: str, data: bytes) -> object:
    """The message of ``data`` (CDR, recorded with definition ``schema``) as today's class."""
    cls = message_class(type_name)
    if is_current(type_name, schema):
        return deserialize_message(data, cls)
    _check_types(type_name, schema)
    try:
        old = _typestore(type_name, schema).deserialize_cdr(data, type_name)
    except SchemaError:
        raise
    except Exception as exc:  # rosbags raises its own errors, and KeyError for unknown types
        raise SchemaError(f"{type_name}: a message does not decode with the recorded "
                          f"definition ({type(exc).__name__}: {exc})") from None
    new = cls()
    _copy(old, new)
    return new


def encode_current(type_name: str, schema: str, data: bytes) -> bytes:
    """``data`` re-encoded as today's type when recorded under another definition."""
    if is_current(type_name, schema):
        return data
    return serialize_message(decode(type_name, schema, data))
