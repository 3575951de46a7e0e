#!/usr/bin/env python3
"""Checks that the IDL pointact compiles with idlc and the ROS 2 .msg files describe the same messages:
the same fields, in the same order, with the same types and array lengths, and the same constants.
A mismatch would make ROS 2 nodes decode pointact's samples as garbage (the wire layout is the field list).

  check_idl_matches_msg.py IDL_FILE MSG_DIR
"""
import os
import re
import sys

IDL_TO_MSG = {"double": "float64", "float": "float32", "boolean": "bool", "octet": "uint8", "char": "char"}


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return re.sub(r"//[^\n]*", "", text)


def parse_idl(path):
    text = strip_comments(open(path).read())
    structs, constants = {}, {}
    for m in re.finditer(r"module\s+(\w+)_Constants\s*\{(.*?)\};", text, flags=re.S):
        items = []
        for c in re.finditer(r"const\s+(\w+)\s+(\w+)\s*=\s*([^;]+);", m.group(2)):
            items.append((IDL_TO_MSG.get(c.group(1), c.group(1)), c.group(2), c.group(3).strip()))
        constants[m.group(1)] = items
    for m in re.finditer(r"@final\s+struct\s+(\w+)_\s*\{(.*?)\};", text, flags=re.S):
        fields = []
        for line in m.group(2).split(";"):
            line = line.strip()
            if not line:
                continue
            f = re.fullmatch(r"([\w:]+)\s+(\w+)(?:\[(\d+)\])?", line)
            if not f:
                raise SystemExit("%s: struct %s_: cannot read member '%s'" % (path, m.group(1), line))
            typ = f.group(1)
            if "::" in typ:  # pkg::msg::dds_::Name_ -> Name (same package)
                typ = typ.split("::")[-1].rstrip("_")
            typ = IDL_TO_MSG.get(typ, typ)
            if f.group(3):
                typ += "[%s]" % f.group(3)
            fields.append((typ, f.group(2)))
        structs[m.group(1)] = fields
    return structs, constants


def parse_msg(path):
    fields, constants = [], []
    for raw in open(path):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        c = re.fullmatch(r"(\w+)\s+(\w+)\s*=\s*(\S+)", line)
        if c:
            constants.append((c.group(1), c.group(2), c.group(3)))
            continue
        f = re.fullmatch(r"([\w/]+(?:\[\d+\])?)\s+(\w+)", line)
        if not f:
            raise SystemExit("%s: cannot read line '%s'" % (path, line))
        fields.append((f.group(1), f.group(2)))
    return fields, constants


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    structs, idl_constants = parse_idl(sys.argv[1])
    msg_dir = sys.argv[2]
    msgs = sorted(f[:-4] for f in os.listdir(msg_dir) if f.endswith(".msg"))
    problems = []
    if sorted(structs) != msgs:
        problems.append("IDL structs %s vs .msg files %s" % (sorted(structs), msgs))
    for name in sorted(set(structs) & set(msgs)):
        fields, constants = parse_msg(os.path.join(msg_dir, name + ".msg"))
        if fields != structs[name]:
            for i in range(max(len(fields), len(structs[name]))):
                a = structs[name][i] if i < len(structs[name]) else None
                b = fields[i] if i < len(fields) else None
                if a != b:
                    problems.append("%s field %d: IDL %s vs .msg %s" % (name, i, a, b))
                    break
        if constants != idl_constants.get(name, []):
            problems.append("%s constants: IDL %s vs .msg %s" % (name, idl_constants.get(name, []), constants))
    for name in sorted(set(idl_constants) - set(structs)):
        problems.append("IDL constants module %s_Constants has no struct" % name)
    if problems:
        print("\n".join(problems))
        return 1
    print("%d messages agree (%d fields, %d constants)" % (
        len(msgs), sum(len(v) for v in structs.values()), sum(len(v) for v in idl_constants.values())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
