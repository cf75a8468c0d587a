#!/usr/bin/env python3
"""The bridge's IDL in the form eProsima's fastddsgen 2.3 (Debian 12) generates correctly.

fastddsgen 2.3 writes an array of bounded strings (`string<63> joint_names[32]`, in Hello)
but its generated deserialize() silently skips it: a Fast DDS reader would see every joint
name empty and read the members after it from the wrong bytes. An array of a struct that
holds one bounded string is generated correctly, and its CDR is the same bytes (a struct's
members follow each other without a header in XCDR1), so a Fast DDS program built from the
rewritten IDL reads and writes the samples Cyclone's types do.

Usage: fastdds_idl.py IN.idl OUT.idl

Every `string<N> NAME[M];` member becomes `FastddsString<N> NAME[M];` with
`@final struct FastddsString<N> { string<N> value; };` declared at the top of the first
module that holds a struct. Nothing else changes (the type and module names are the
wire's). Exit 1, naming the file, when it cannot be read or holds a string array outside
any struct.
"""
import os
import re
import sys

MEMBER = re.compile(r"^(\s*)string<(\d+)>\s+(\w+)\s*\[(\w+)\]\s*;(.*)$")


def rewrite(text):
    lines = text.splitlines(keepends=False)
    bounds = []
    out = []
    for line in lines:
        m = MEMBER.match(line)
        if m:
            indent, n, name, count, rest = m.groups()
            if n not in bounds:
                bounds.append(n)
            out.append(f"{indent}FastddsString{n} {name}[{count}];{rest}")
        else:
            out.append(line)
    if not bounds:
        return text, 0
    # the helper structs go before the first struct (inside its module)
    first = next((i for i, line in enumerate(out) if re.match(r"^\s*(@\w+\s*)*struct\s", line)), None)
    if first is None:
        raise ValueError("a string array outside any struct")
    while first > 0 and re.match(r"^\s*(@\w+)\s*$", out[first - 1]):
        first -= 1  # an annotation line of its own belongs to the struct
    helpers = [f"// fastdds_idl.py: one bounded string, for arrays fastddsgen 2.3 reads back\n"
               f"@final\nstruct FastddsString{n} {{ string<{n}> value; }};\n" for n in bounds]
    out[first:first] = "".join(helpers).splitlines()
    return "\n".join(out) + "\n", len(bounds)


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[0], file=sys.stderr)
        print("usage: fastdds_idl.py IN.idl OUT.idl", file=sys.stderr)
        return 2
    try:
        text = open(argv[1]).read()
    except OSError as e:
        print(f"fastdds_idl.py: error: {argv[1]}: {e.strerror}", file=sys.stderr)
        return 1
    try:
        new, _ = rewrite(text)
    except ValueError as e:
        print(f"fastdds_idl.py: error: {argv[1]}: {e}", file=sys.stderr)
        return 1
    with open(argv[2] + ".tmp", "w") as f:
        f.write(new)
    os.replace(argv[2] + ".tmp", argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
