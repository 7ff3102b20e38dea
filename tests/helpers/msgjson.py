"""Message <-> plain JSON-able dict conversion for any rosidl Python message."""
import importlib


def msg_class(type_name):
    """'rsra_msgs/msg/FuselageAccel' or 'rsra_msgs/FuselageAccel' -> class."""
    parts = type_name.split('/')
    pkg, name = parts[0], parts[-1]
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def to_dict(msg):
    out = {}
    for field in msg.get_fields_and_field_types():
        value = getattr(msg, field)
        if hasattr(value, 'get_fields_and_field_types'):
            out[field] = to_dict(value)
        elif isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
            out[field] = [to_dict(v) if hasattr(v, 'get_fields_and_field_types') else
                          (v.item() if hasattr(v, 'item') else v)
                          for v in (value.tolist() if hasattr(value, 'tolist') else value)]
        else:
            out[field] = value
    return out


def from_dict(cls, data):
    msg = cls()
    types = cls.get_fields_and_field_types()
    for field, value in data.items():
        current = getattr(msg, field)
        if isinstance(value, dict):
            setattr(msg, field, from_dict(type(current), value))
        else:
            if types[field] in ('float', 'double') and isinstance(value, int):
                value = float(value)
            setattr(msg, field, value)
    return msg
