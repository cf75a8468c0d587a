#!/usr/bin/env python3
"""ROS 2's mapping of .msg files to the DDS types a ROS 2 node puts on the wire, and a small
IDL reader, for the tests of dexphase's ROS 2 naming (docs/hil.md, "ROS 2").

A ROS 2 message pkg/msg/Name is the DDS type pkg::msg::dds_::Name_ (rmw_cyclonedds_cpp and
rmw_fastrtps_cpp name it so), keyless, its fields in order with rosidl's type mapping;
constants are not on the wire.

    ros2_idl.py PKG OUT.idl MSG...   writes the IDL of the .msg files (module PKG::msg::dds_)
"""
import os
import re
import sys

# rosidl's primitive types -> IDL (uint8 and byte are both one octet on the wire)
PRIMITIVES = {
    "bool": "boolean", "byte": "octet", "char": "octet", "uint8": "octet", "int8": "int8",
    "int16": "short", "uint16": "unsigned short", "int32": "long", "uint32": "unsigned long",
    "int64": "long long", "uint64": "unsigned long long", "float32": "float", "float64": "double",
    "string": "string",
}
NAME = re.compile(r"^[a-z][a-z0-9_]*$")


class MsgError(Exception):
    pass


def parse_msg(file):
    """[(idl_type, name, [dims])] of a .msg file; errors name file:line."""
    fields = []
    for n, raw in enumerate(open(file), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        where = f"{file}:{n}"
        if re.match(r"^\S+\s+[A-Z][A-Z0-9_]*\s*=", line):  # a constant: not on the wire
            continue
        parts = line.split()
        if len(parts) != 2:
            raise MsgError(f"{where}: expected 'TYPE name', got {line!r}")
        typ, name = parts
        if not NAME.match(name) or "__" in name or name.endswith("_"):
            raise MsgError(f"{where}: field name {name!r} is not a ROS 2 field name")
        m = re.match(r"^(\w+)(<=(\d+))?(\[(<=)?(\d*)\])?$", typ)
        if not m or m.group(1) not in PRIMITIVES:
            raise MsgError(f"{where}: type {typ!r}: expected a primitive, string<=N, or T[N]")
        base = PRIMITIVES[m.group(1)]
        if m.group(3):
            if m.group(1) != "string":
                raise MsgError(f"{where}: only strings take a bound (<=N)")
            base = f"string<{m.group(3)}>"
        dims = []
        if m.group(4):
            if m.group(5) or not m.group(6):
                raise MsgError(f"{where}: {typ}: sequences are not used by dexphase's fixed-size types")
            dims = [int(m.group(6))]
        fields.append((base, name, dims))
    return fields


def msg_to_idl(package, files):
    out = [f"// generated from {', '.join(os.path.basename(f) for f in files)} by ros2_idl.py",
           f"module {package} {{", "module msg {", "module dds_ {", ""]
    for f in files:
        name = os.path.splitext(os.path.basename(f))[0]
        out.append("@final")
        out.append(f"struct {name}_ {{")
        for base, field, dims in parse_msg(f):
            out.append(f"  {base} {field}{''.join(f'[{d}]' for d in dims)};")
        out.append("};")
        out.append("")
    out += ["};", "};", "};", ""]
    return "\n".join(out)


def read_idl(file):
    """{struct name: {"keys": [...], "members": [(type, name, [dims])], "module": "a::b"}} of an
    IDL file of plain structs; array bounds given by constants are resolved."""
    text = open(file).read()
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    consts = {m.group(1): int(m.group(2)) for m in re.finditer(r"const\s+[\w ]+?\s+(\w+)\s*=\s*(\d+)\s*;", text)}
    modules = [m.group(1) for m in re.finditer(r"module\s+(\w+)\s*\{", text)]
    structs = {}
    for m in re.finditer(r"struct\s+(\w+)\s*\{(.*?)\}\s*;", text, flags=re.S):
        members, keys = [], []
        for decl in m.group(2).split(";"):
            decl = " ".join(decl.split())
            if not decl:
                continue
            key = decl.startswith("@key ")
            if key:
                decl = decl[5:]
            d = re.match(r"^(.*?)\s*(\w+)((?:\[\w+\])*)$", decl)
            if not d:
                raise MsgError(f"{file}: cannot read member {decl!r} of {m.group(1)}")
            typ = d.group(1).replace(" <", "<")
            typ = re.sub(r"<(\w+)>", lambda b: f"<{consts.get(b.group(1), b.group(1))}>", typ)
            dims = [int(consts.get(x, x)) for x in re.findall(r"\[(\w+)\]", d.group(3))]
            members.append((typ, d.group(2), dims))
            if key:
                keys.append(d.group(2))
        structs[m.group(1)] = {"keys": keys, "members": members, "module": "::".join(modules)}
    return structs


if __name__ == "__main__":
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    try:
        idl = msg_to_idl(sys.argv[1], sys.argv[3:])
    except MsgError as e:
        sys.exit(f"ros2_idl.py: error: {e}")
    with open(sys.argv[2], "w") as f:
        f.write(idl)
