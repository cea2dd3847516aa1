#!/usr/bin/env python3
"""Writes the raw-bytes validator's message schemas (env/net/wire.h) from .lcm files.

    lcm_schema_gen.py [--all FUNCTION] OUTPUT.h FILE.lcm...

Each struct of each file becomes one `const MessageSchema& <Name>Schema()` (spec_reply_t =>
SpecReplySchema) whose fields are the struct's members in order, and FUNCTION() (default
AllSchemas) lists them.
The fingerprint is computed here as lcm-gen computes it (lcmgen.c's lcm_struct_hash, then the
generated getHash()'s rotate by one) and passed with lcm-gen's own getHash() to BuildSchema,
which throws when the two disagree. The LCM type language handled: `package`, `struct`,
`const` lines (skipped: constants are not encoded), members of the primitive types, 1-D and
2-D arrays sized by earlier int32_t members, and fixed 1-D arrays (walked as that many
scalars). Nested struct members are refused (armenv has none).
"""
import re
import sys

KINDS = {"int8_t": "kI8", "byte": "kI8", "boolean": "kI8", "int16_t": "kI16",
         "int32_t": "kI32", "int64_t": "kI64", "float": "kF32", "double": "kF64",
         "string": "kStr"}
MASK = (1 << 64) - 1


def signed(v):
    v &= MASK
    return v - (1 << 64) if v >> 63 else v


def hash_update(v, c):
    # lcmgen.c: v = ((v << 8) ^ (v >> 55)) + c on int64_t (arithmetic shift), c a signed char
    c = c - 256 if c > 127 else c
    return signed(((v << 8) ^ (v >> 55)) + c)


def hash_string_update(v, s):
    data = s.encode()
    v = hash_update(v, len(data) & 0xFF)
    for c in data:
        v = hash_update(v, c)
    return v


def fingerprint(members):
    """([(name, type, [(is_var, size text)])]) => lcm-gen's getHash() as an unsigned 64-bit."""
    v = 0x12345678
    for name, typ, dims in members:
        v = hash_string_update(v, name)
        v = hash_string_update(v, typ)  # every member here is primitive
        v = hash_update(v, len(dims))
        for is_var, size in dims:
            v = hash_update(v, 1 if is_var else 0)  # LCM_VAR = 1, LCM_CONST = 0
            v = hash_string_update(v, size)
    u = v & MASK
    return ((u << 1) + (u >> 63)) & MASK


def fail(path, line, what):
    sys.exit("%s:%d: %s" % (path, line, what))


def parse(path):
    """(.lcm path) => (package, [(struct name, [(member, type, dims)])])"""
    text = open(path, encoding="utf-8").read()
    # comments out, line numbers kept
    text = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    package, structs, current = "", [], None
    statement, start = "", 1
    for number, raw in enumerate(text.split("\n"), 1):
        for ch in raw + "\n":
            if ch in ";{}":
                body = " ".join(statement.split())
                statement_line = start
                statement = ""
                start = number
                if ch == "{":
                    m = re.fullmatch(r"struct\s+(\w+)", body)
                    if not m or current is not None:
                        fail(path, statement_line, "expected 'struct NAME {', got '%s {'" % body)
                    current = (m.group(1), [])
                elif ch == "}":
                    if current is None or body:
                        fail(path, statement_line, "unexpected '}'")
                    structs.append(current)
                    current = None
                else:
                    if not body:
                        continue
                    if body.startswith("package "):
                        package = body.split()[1]
                        continue
                    if current is None:
                        fail(path, statement_line, "'%s' outside a struct" % body)
                    if body.startswith("const "):
                        continue
                    m = re.fullmatch(r"(\w+)\s+(\w+)\s*((?:\[\s*\w+\s*\]\s*)*)", body)
                    if not m:
                        fail(path, statement_line, "cannot read member '%s'" % body)
                    typ, name = m.group(1), m.group(2)
                    if typ not in KINDS:
                        fail(path, statement_line, "member %s: type %s is not a primitive LCM "
                             "type (nested types are not supported)" % (name, typ))
                    dims = []
                    for size in re.findall(r"\[\s*(\w+)\s*\]", m.group(3)):
                        dims.append((not size.isdigit(), size))
                    current[1].append((name, typ, dims, statement_line))
            else:
                if not statement.strip():
                    start = number
                statement += ch
    if current is not None:
        fail(path, start, "struct %s is not closed" % current[0])
    return package, structs


def camel(type_name):
    base = type_name[:-2] if type_name.endswith("_t") else type_name
    return "".join(p[:1].upper() + p[1:] for p in base.split("_"))


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    args = sys.argv[1:]
    all_name = "AllSchemas"
    if args[:1] == ["--all"]:
        all_name, args = args[1], args[2:]
    if len(args) < 2:
        sys.exit(__doc__)
    out_path, files = args[0], args[1:]
    includes, bodies, names = [], [], []
    for path in files:
        package, structs = parse(path)
        for struct, members in structs:
            rows = []
            seen = {}
            for name, typ, dims, line in members:
                for is_var, size in dims:
                    if is_var and seen.get(size) != "int32_t":
                        fail(path, line, "member %s: dimension %s is not an earlier int32_t "
                             "member" % (name, size))
                kind = KINDS[typ]
                if not dims:
                    rows.append('{"%s", %s}' % (name, kind))
                elif len(dims) == 1 and not dims[0][0]:
                    # a fixed array: that many scalars, named name[k]
                    rows += ['{"%s[%d]", %s}' % (name, k, kind) for k in range(int(dims[0][1]))]
                elif all(is_var for is_var, _ in dims) and len(dims) <= 2:
                    rows.append('{"%s", %s, %s}' % (name, kind,
                                                   ", ".join('"%s"' % s for _, s in dims)))
                else:
                    fail(path, line, "member %s: only 1-D fixed and 1-D or 2-D variable arrays "
                         "are supported" % name)
                seen[name] = typ if not dims else None
            fp = fingerprint([(n, t, d) for n, t, d, _ in members])
            qualified = "%s::%s" % (package, struct) if package else struct
            includes.append("#include <%s%s.hpp>" % (package + "/" if package else "", struct))
            func = camel(struct) + "Schema"
            names.append(func)
            bodies.append(
                "// %s (%s)\n"
                "inline const MessageSchema& %s() {\n"
                "  static const MessageSchema s = BuildSchema(\n"
                "      \"%s\", static_cast<int64_t>(UINT64_C(0x%016x)), %s::getHash(),\n"
                "      {%s});\n"
                "  return s;\n"
                "}\n" % (struct, path.split("/")[-1], func, struct, fp, qualified,
                         ",\n       ".join(rows)))
    with open(out_path, "w", encoding="utf-8") as out:
        out.write("// Generated by lcm_types/lcm_schema_gen.py from %s: do not edit.\n"
                  % " ".join(p.split("/")[-1] for p in files))
        out.write("// Included by env/net/wire.h (or after it): one schema per LCM type.\n")
        out.write("#pragma once\n\n")
        out.write("\n".join(includes) + "\n\n")
        out.write("namespace armenv::net {\n\n")
        out.write("\n".join(bodies) + "\n")
        out.write("// every schema above, in file order\n"
                  "inline std::vector<const MessageSchema*> %s() {\n  return {%s};\n}\n\n"
                  % (all_name, ", ".join("&%s()" % n for n in names)))
        out.write("}  // namespace armenv::net\n")


if __name__ == "__main__":
    main()
