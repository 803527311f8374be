"""vrl.bridge: the protocol side of a device or tracker bridge; the module vrl_bridge, which a
bridge machine can import without vrl's C++ core (see its docstring)."""

from vrl_bridge import PROTOCOL, Bridge, Handler, load_messages, pb  # noqa: F401

__all__ = ["PROTOCOL", "Bridge", "Handler", "load_messages", "pb"]
