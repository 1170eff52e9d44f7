"""Complete ROS 2 message definitions (``ros2msg`` schema encoding) for MCAP files.

A reader without the ROS install decodes a message from its schema alone, so the schema must
carry every definition a field refers to, recursively. The format is rosbag2's (see
rosbag2/docs/message_definition_encoding.md and rosbag2_storage_mcap's message definition
cache): the top-level ``.msg`` text as written in the package, then, for each dependency in
depth-first order (dependencies of one definition sorted by name, each type once), a line of
80 ``=``, a line ``MSG: pkg/Type`` and that type's ``.msg`` text. ``builtin_interfaces/Time``
and ``Duration`` are included like any other type.

The ``.msg`` files are found as ``share/<pkg>/msg/<Type>.msg`` through the ament index; the
venv holding the ROS wheels is an ament prefix, so it is added to ``AMENT_PREFIX_PATH`` when that
variable does not list it (:func:`ensure_ament_prefix`).
"""
from __future__ import annotations

import os
import re
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

SEPARATOR = '=' * 80

PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string', 'wstring',
})

_TYPE_RE = re.compile(r'^(?P<base>[A-Za-z_][\w/]*)(?:<=\d+)?(?:\[[^\]]*\])?$')


class SchemaError(LookupError):
    """A message definition that cannot be found or parsed (the message names the type)."""


@dataclass(frozen=True)
class TypeName:
    """A message type name split into package and type (``pkg/msg/Type`` or ``pkg/Type``)."""

    package: str
    name: str

    @classmethod
    def parse(cls, text: str) -> 'TypeName':
        parts = text.strip().split('/')
        if len(parts) == 3 and parts[1] == 'msg':
            return cls(parts[0], parts[2])
        if len(parts) == 2:
            return cls(parts[0], parts[1])
        raise SchemaError(f'{text!r} is not a message type name (expected pkg/msg/Type)')

    @property
    def full(self) -> str:
        """``pkg/msg/Type``: the ROS 2 topic type and the MCAP schema name."""
        return f'{self.package}/msg/{self.name}'

    @property
    def short(self) -> str:
        """``pkg/Type``: the name after ``MSG:`` in a concatenated definition."""
        return f'{self.package}/{self.name}'


def ensure_ament_prefix() -> None:
    """Put this interpreter's prefix (the venv with the ROS wheels) on AMENT_PREFIX_PATH."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if sys.prefix not in prefixes and (Path(sys.prefix) / 'share' / 'ament_index').is_dir():
        os.environ['AMENT_PREFIX_PATH'] = os.pathsep.join(prefixes + [sys.prefix])


@lru_cache(maxsize=None)
def msg_file(type_name: TypeName) -> Path:
    """Path of the ``.msg`` file of a type, found through the ament index."""
    ensure_ament_prefix()
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    try:
        share = Path(get_package_share_directory(type_name.package, print_warning=False))
    except PackageNotFoundError:
        raise SchemaError(f'{type_name.full}: package {type_name.package!r} is not in the ament '
                          f'index (AMENT_PREFIX_PATH={os.environ.get("AMENT_PREFIX_PATH", "")})'
                          ) from None
    path = share / 'msg' / f'{type_name.name}.msg'
    if not path.is_file():
        raise SchemaError(f'{type_name.full}: no definition file {path}')
    return path


@lru_cache(maxsize=None)
def msg_text(type_name: TypeName) -> str:
    """The ``.msg`` text of a type, as installed (comments kept, trailing newlines removed)."""
    return msg_file(type_name).read_text(encoding='utf-8').rstrip('\n')


def field_types(text: str, package: str) -> list[TypeName]:
    """The non-primitive types used by the fields of a ``.msg`` text (in order, with repeats).

    ``package`` resolves unqualified names (``WingLoads`` inside insect_msgs); ``Header`` alone
    means ``std_msgs/Header`` as in rosidl. Constant lines (``TYPE NAME=value``) have primitive
    types, so they are skipped with the primitive fields.
    """
    found = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split('#', 1)[0].strip()
        if not line:
            continue
        tokens = line.split(None, 1)
        if len(tokens) < 2:
            raise SchemaError(f'{package}: line {number}: cannot parse field {raw!r}')
        type_token = tokens[0]  # constants (TYPE NAME=value) have primitive types
        match = _TYPE_RE.match(type_token)
        if not match:
            raise SchemaError(f'{package}: line {number}: bad type {type_token!r}')
        base = match.group('base')
        if base in PRIMITIVE_TYPES:
            continue
        if '/' in base:
            found.append(TypeName.parse(base))
        elif base == 'Header':
            found.append(TypeName('std_msgs', 'Header'))
        else:
            found.append(TypeName(package, base))
    return found


@lru_cache(maxsize=None)
def full_definition(type_text: str) -> str:
    """The complete ``ros2msg`` definition of ``type_text`` (``pkg/msg/Type`` or ``pkg/Type``).

    Raises :class:`SchemaError` if a definition file is missing or unparsable.
    """
    top = TypeName.parse(type_text)
    parts = [msg_text(top)]
    seen = {top}

    def append_dependencies(type_name: TypeName) -> None:
        deps = sorted(set(field_types(msg_text(type_name), type_name.package)),
                      key=lambda t: t.short)
        for dep in deps:
            if dep in seen:
                continue
            seen.add(dep)
            parts.append(f'{SEPARATOR}\nMSG: {dep.short}\n{msg_text(dep)}')
            append_dependencies(dep)

    append_dependencies(top)
    return '\n'.join(parts) + '\n'


def definition_names(definition: str) -> list[str]:
    """The ``MSG:`` names of a concatenated definition (the dependencies, in order)."""
    return re.findall(r'^MSG:\s+(\S+)$', definition, flags=re.MULTILINE)


def _first_field_type(type_name: TypeName) -> str | None:
    for raw in msg_text(type_name).splitlines():
        line = raw.split('#', 1)[0].strip()
        if line and '=' not in line:
            return line.split()[0]
    return None


_STAMP_TYPES = ('std_msgs/Header', 'Header', 'builtin_interfaces/Time')


def stamp_at_start(type_text: str) -> bool:
    """Whether the first field of the type is a ``std_msgs/Header`` or a
    ``builtin_interfaces/Time`` (e.g. rosgraph_msgs/Clock), so that a stamp sits at a fixed
    place, right after the 4-byte encapsulation header, at the start of the CDR payload."""
    return _first_field_type(TypeName.parse(type_text)) in _STAMP_TYPES


def stamp_in_first_element(type_text: str) -> bool:
    """Whether the first field is an unbounded sequence of a type that starts with a stamp (e.g.
    tf2_msgs/TFMessage: ``geometry_msgs/TransformStamped[] transforms``): the first element's
    stamp then sits right after the sequence length (CDR offset 8) when the sequence is not empty."""
    type_name = TypeName.parse(type_text)
    first = _first_field_type(type_name)
    if first is None or not first.endswith('[]'):
        return False
    base = first[:-2]
    if base in PRIMITIVE_TYPES:
        return False
    element = TypeName.parse(base) if '/' in base else TypeName(type_name.package, base)
    return _first_field_type(element) in _STAMP_TYPES
