#!/usr/bin/env python3
"""marc_idlgen: reads the project's IDL files and writes the code that fastddsgen and idlc do
not: a vendor-neutral reflection of every struct (field names, keys, @range limits, bounds,
unit comments) and the per-type converters between fastddsgen's C++ classes and idlc's C
structs for the Cyclone DDS backend.

It understands the subset of IDL 4 the project uses (modules, enums, @final structs, @key,
@range(min, max), primitive types, bounded strings and sequences, fixed arrays, nested structs)
and refuses anything else with file:line, so a new construct cannot be silently mistranslated.

Usage: marc_idlgen.py --out DIR FILE.idl...
"""
import argparse
import os
import re
import sys

PRIMITIVES = {
    "boolean": "bool", "char": "char", "octet": "uint8_t", "uint8": "uint8_t", "int8": "int8_t",
    "int16": "int16_t", "uint16": "uint16_t", "int32": "int32_t", "uint32": "uint32_t",
    "int64": "int64_t", "uint64": "uint64_t", "float": "float", "double": "double",
    "short": "int16_t", "long": "int32_t",
}
# Name of Cyclone's generated sequence type for a primitive element (dds_sequence_<x>).
CYCLONE_SEQ = {
    "bool": "boolean", "char": "char", "uint8_t": "uint8", "int8_t": "int8", "int16_t": "int16",
    "uint16_t": "uint16", "int32_t": "int32", "uint32_t": "uint32", "int64_t": "int64",
    "uint64_t": "uint64", "float": "float", "double": "double",
}


class IdlError(Exception):
    pass


class Field:
    def __init__(self, name, type_, key, rng, array, seq_bound, str_bound, doc, where):
        self.name, self.type, self.key, self.range = name, type_, key, rng
        self.array, self.seq_bound, self.str_bound = array, seq_bound, str_bound
        self.doc, self.where = doc, where


class Struct:
    def __init__(self, scoped, fields):
        self.scoped, self.fields = scoped, fields


class Enum:
    def __init__(self, scoped, values):
        self.scoped, self.values = scoped, values


def strip_block_comments(text):
    return re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)


def parse(path, structs, enums):
    text = strip_block_comments(open(path, encoding="utf-8").read())
    modules = []
    pending = []        # annotations seen before a declaration
    current = None      # Struct being filled, or ("enum", scoped, values)
    for lineno, raw in enumerate(text.splitlines(), 1):
        where = f"{path}:{lineno}"
        doc = ""
        line = raw
        if "//" in line:
            line, doc = line.split("//", 1)
            doc = doc.strip()
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if isinstance(current, tuple):  # inside an enum
            if line.startswith("}"):
                structs_or = current
                enums[structs_or[1]] = Enum(structs_or[1], structs_or[2])
                current = None
                continue
            for tok in line.split(","):
                tok = tok.strip()
                if tok:
                    if not re.fullmatch(r"[A-Za-z_]\w*", tok):
                        raise IdlError(f"{where}: enumerator '{tok}' not understood")
                    current[2].append(tok)
            continue
        m = re.fullmatch(r"module\s+(\w+)\s*\{", line)
        if m:
            modules.append(m.group(1))
            continue
        if re.fullmatch(r"\}\s*;", line):
            if isinstance(current, Struct):
                structs[current.scoped] = current
                current = None
            elif modules:
                modules.pop()
            else:
                raise IdlError(f"{where}: unbalanced '}}'")
            continue
        annots = re.findall(r"@(\w+)(\([^)]*\))?", line)
        body = re.sub(r"@(\w+)(\([^)]*\))?", "", line).strip()
        if not body:
            pending.extend(annots)
            continue
        annots = pending + annots
        pending = []
        m = re.fullmatch(r"enum\s+(\w+)\s*\{(.*)", body)
        if m:
            scoped = "::".join(modules + [m.group(1)])
            current = ("enum", scoped, [])
            rest = m.group(2).strip()
            if rest:
                if "}" in rest:
                    vals = rest.split("}")[0]
                    enums[scoped] = Enum(scoped, [v.strip() for v in vals.split(",") if v.strip()])
                    current = None
                else:
                    current[2].extend(v.strip() for v in rest.split(",") if v.strip())
            continue
        m = re.fullmatch(r"struct\s+(\w+)\s*\{", body)
        if m:
            names = [a[0] for a in annots]
            if "final" not in names:
                raise IdlError(f"{where}: struct {m.group(1)} must be @final (interop rule, "
                               "docs/bus.md)")
            current = Struct("::".join(modules + [m.group(1)]), [])
            continue
        if isinstance(current, Struct):
            current.fields.append(parse_field(body, annots, doc, modules, where))
            continue
        raise IdlError(f"{where}: not understood: '{raw.strip()}'")
    if modules or current is not None:
        raise IdlError(f"{path}: unterminated module/struct/enum at end of file")


def parse_field(body, annots, doc, modules, where):
    m = re.fullmatch(r"(.+?)\s+(\w+)\s*(\[\s*(\d+)\s*\])?\s*;", body)
    if not m:
        raise IdlError(f"{where}: field not understood: '{body}'")
    tspec, name, array = m.group(1).strip(), m.group(2), m.group(4)
    seq_bound = str_bound = None
    ms = re.fullmatch(r"sequence\s*<\s*(.+?)\s*,\s*(\d+)\s*>", tspec)
    if ms:
        tspec, seq_bound = ms.group(1), int(ms.group(2))
    elif tspec.startswith("sequence"):
        raise IdlError(f"{where}: sequence '{name}' must be bounded: sequence<T, N>")
    mstr = re.fullmatch(r"string\s*<\s*(\d+)\s*>", tspec)
    if mstr:
        tspec, str_bound = "string", int(mstr.group(1))
    elif tspec == "string":
        raise IdlError(f"{where}: string '{name}' must be bounded: string<N>")
    key = False
    rng = None
    for aname, aargs in annots:
        if aname == "key":
            key = True
        elif aname == "range":
            mr = re.fullmatch(r"\(\s*min\s*=\s*([-+.\deE]+)\s*,\s*max\s*=\s*([-+.\deE]+)\s*\)",
                              aargs or "")
            if not mr:
                raise IdlError(f"{where}: @range must be @range(min = A, max = B)")
            rng = (float(mr.group(1)), float(mr.group(2)))
            if rng[0] > rng[1]:
                raise IdlError(f"{where}: @range min > max")
        else:
            raise IdlError(f"{where}: annotation @{aname} is not supported by marc_idlgen")
    return Field(name, tspec, key, rng, int(array) if array else None, seq_bound, str_bound, doc,
                 where)


def resolve(tname, scope, structs, enums, where):
    """Returns ('prim', ctype) | ('string', None) | ('enum', scoped) | ('struct', scoped)."""
    if tname in PRIMITIVES:
        return ("prim", PRIMITIVES[tname])
    if tname == "string":
        return ("string", None)
    candidates = [tname] if "::" in tname else []
    parts = scope.split("::")
    for i in range(len(parts), -1, -1):
        candidates.append("::".join(parts[:i] + [tname]))
    for c in candidates:
        c = c.lstrip(":")
        if c in structs:
            return ("struct", c)
        if c in enums:
            return ("enum", c)
    raise IdlError(f"{where}: unknown type '{tname}'")


def cname(scoped):
    return scoped.replace("::", "_")


def cpp_literal(v):
    if v == float("inf"):
        return "std::numeric_limits<double>::infinity()"
    return repr(float(v))


def c_escape(s):
    return s.replace("\\", "\\\\").replace('"', '\\"')


def fnv1a64(text):
    h = 0xcbf29ce484222325
    for b in text.encode("utf-8"):
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def idl_number(v):
    """An IDL literal as the files write it: 16, not 16.0; 1e+12 as 1000000000000."""
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e18 else repr(float(v))


def closure(sname, structs, enums):
    """The IDL of struct `sname` alone: it, and the structs and enums it uses (dependencies
    first), each inside its modules, every type name fully scoped; annotations kept (@final,
    @key, @range), comments dropped. Returns (text, layout) where `layout` is what the sample's
    bytes depend on (names, types, bounds, enumerators; not @range), the layout hash's input."""
    seen, defs = set(), []

    def visit(kind, scoped):
        if (kind, scoped) in seen:
            return
        seen.add((kind, scoped))
        if kind == "enum":
            defs.append(("enum", scoped))
            return
        s = structs[scoped]
        scope = "::".join(scoped.split("::")[:-1])
        for f in s.fields:
            k, target = resolve(f.type, scope, structs, enums, f.where)
            if k in ("enum", "struct"):
                visit(k, target)
        defs.append(("struct", scoped))

    visit("struct", sname)
    text, layout = [], []
    for kind, scoped in defs:
        parts = scoped.split("::")
        mods, name = parts[:-1], parts[-1]
        head = "".join(f"module {m} {{ " for m in mods)
        tail = " };" * len(mods)
        if kind == "enum":
            vals = ", ".join(enums[scoped].values)
            text.append(f"{head}enum {name} {{ {vals} }};{tail}")
            layout.append(f"enum {scoped}{{{vals}}}")
            continue
        s = structs[scoped]
        scope = "::".join(mods)
        body, lay = [], []
        for f in s.fields:
            k, target = resolve(f.type, scope, structs, enums, f.where)
            t = target if k in ("enum", "struct") else f.type
            if f.str_bound is not None:
                t = f"string<{f.str_bound}>"
            if f.seq_bound is not None:
                t = f"sequence<{t}, {f.seq_bound}>"
            arr = f"[{f.array}]" if f.array else ""
            ann = ("@key " if f.key else "") + (
                f"@range(min = {idl_number(f.range[0])}, max = {idl_number(f.range[1])}) " if f.range else "")
            body.append(f"    {ann}{t} {f.name}{arr};")
            lay.append(f"{'key ' if f.key else ''}{t} {f.name}{arr}")
        text.append(f"{head.rstrip()}\n  @final struct {name} {{\n" + "\n".join(body) + f"\n  }};\n{tail.strip()}")
        layout.append(f"struct {scoped}{{" + ";".join(lay) + "}")
    return "\n".join(text) + "\n", "|".join(layout)


def gen_reflect(structs, enums, order, idl_files):
    o = []
    o.append("// Generated by idl/gen/marc_idlgen.py from idl/*.idl. Do not edit.")
    o.append("#pragma once")
    o.append("#include <array>\n#include <cstdint>\n#include <limits>\n#include <string_view>")
    for f in idl_files:
        o.append(f'#include "fastdds/{os.path.splitext(os.path.basename(f))[0]}.h"')
    o.append('#include "marc/types/reflect_base.hpp"')
    o.append("namespace marc::types {")
    for e in enums.values():
        vals = ", ".join(f'"{v}"' for v in e.values)
        o.append(f"template <> struct EnumInfo<{e.scoped}> {{")
        o.append(f"  static constexpr std::array<std::string_view, {len(e.values)}> kNames{{{vals}}};")
        o.append(f'  static constexpr std::string_view kTypeName = "{e.scoped}";')
        o.append("};")
    for sname in order:
        s = structs[sname]
        scope = "::".join(sname.split("::")[:-1])
        keyed = any(f.key for f in s.fields)
        o.append(f"template <> struct Reflect<{sname}> {{")
        o.append(f'  static constexpr std::string_view kTypeName = "{sname}";')
        o.append(f"  static constexpr bool kKeyed = {'true' if keyed else 'false'};")
        o.append(f"  static constexpr std::size_t kFieldCount = {len(s.fields)};")
        idl, layout = closure(sname, structs, enums)
        o.append(f'  static constexpr std::string_view kSchemaIdl = R"marcidl({idl})marcidl";')
        o.append(f"  static constexpr std::uint64_t kLayoutHash = 0x{fnv1a64(layout):016x}ull;")
        o.append("  template <class S, class V> static void visit(S& s, V&& v) {")
        for f in s.fields:
            resolve(f.type, scope, structs, enums, f.where)
            lo, hi = (f.range if f.range else (0.0, 0.0))
            bound = f.seq_bound or f.str_bound or f.array or 0
            o.append(f'    {{ static constexpr FieldInfo fi{{"{f.name}", {str(f.key).lower()}, '
                     f'{str(f.range is not None).lower()}, {cpp_literal(lo)}, {cpp_literal(hi)}, '
                     f'{bound}u, "{c_escape(f.doc)}"}}; v(fi, s.{f.name}()); }}')
        o.append("  }")
        o.append("};")
    o.append("}  // namespace marc::types")
    o.append("// X-macro over every struct: X(CppType)")
    o.append("#define MARC_FOR_EACH_TYPE(X) \\")
    o.append(" \\\n".join(f"  X({s})" for s in order))
    o.append("")
    return "\n".join(o)


def gen_cyclone(structs, enums, order):
    """Converters fastddsgen C++ <-> idlc C, and a preallocation of every bounded sequence so
    that a writer's C sample is allocated once, not per write."""
    o = []
    o.append("// Generated by idl/gen/marc_idlgen.py from idl/*.idl. Do not edit.")
    o.append('#include "cyclone_convert.hpp"')
    o.append("namespace marc::bus::cyclone::gen {")
    # forward declarations so nested structs can refer to each other in any order
    for sname in order:
        c = cname(sname)
        o.append(f"void to_c(const {sname}& s, {c}& c);")
        o.append(f"void from_c(const {c}& c, {sname}& s);")
        o.append(f"void prealloc(const {sname}* tag, {c}& c);")
    for sname in order:
        s = structs[sname]
        scope = "::".join(sname.split("::")[:-1])
        c = cname(sname)
        to, frm, pre = [], [], []
        for f in s.fields:
            kind, what = resolve(f.type, scope, structs, enums, f.where)
            n = f.name
            if f.seq_bound:
                if kind == "struct":
                    to.append(f"  seq_to_c(s.{n}(), c.{n}, {f.seq_bound}u, "
                              f"[](const auto& a, auto& b) {{ to_c(a, b); }});")
                    frm.append(f"  seq_from_c(c.{n}, s.{n}(), "
                               f"[](const auto& a, auto& b) {{ from_c(a, b); }});")
                    pre.append(f"  seq_prealloc(c.{n}, {f.seq_bound}u, "
                               f"[](auto& e) {{ prealloc(static_cast<const {what}*>(nullptr), e); }});")
                elif kind == "enum":
                    raise IdlError(f"{f.where}: sequences of enums are not supported")
                else:
                    to.append(f"  seq_to_c(s.{n}(), c.{n}, {f.seq_bound}u, "
                              "[](const auto& a, auto& b) { b = a; });")
                    frm.append(f"  seq_from_c(c.{n}, s.{n}(), "
                               "[](const auto& a, auto& b) { b = a; });")
                    pre.append(f"  seq_prealloc(c.{n}, {f.seq_bound}u, [](auto&) {{}});")
            elif f.array:
                if kind == "struct":
                    to.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) to_c(s.{n}()[i], c.{n}[i]);")
                    frm.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) from_c(c.{n}[i], s.{n}()[i]);")
                    pre.append(f"  for (auto& e : c.{n}) prealloc(static_cast<const {what}*>(nullptr), e);")
                elif kind == "string":
                    raise IdlError(f"{f.where}: arrays of strings are not supported")
                elif kind == "enum":
                    to.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) "
                              f"c.{n}[i] = static_cast<{cname(what)}>(s.{n}()[i]);")
                    frm.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) "
                               f"s.{n}()[i] = static_cast<{what}>(c.{n}[i]);")
                else:
                    to.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) c.{n}[i] = s.{n}()[i];")
                    frm.append(f"  for (std::size_t i = 0; i < {f.array}; ++i) s.{n}()[i] = c.{n}[i];")
            elif kind == "string":
                to.append(f"  string_to_c(s.{n}(), c.{n});")
                frm.append(f"  string_from_c(c.{n}, s.{n}());")
            elif kind == "struct":
                to.append(f"  to_c(s.{n}(), c.{n});")
                frm.append(f"  from_c(c.{n}, s.{n}());")
                pre.append(f"  prealloc(static_cast<const {what}*>(nullptr), c.{n});")
            elif kind == "enum":
                to.append(f"  c.{n} = static_cast<{cname(what)}>(s.{n}());")
                frm.append(f"  s.{n}(static_cast<{what}>(c.{n}));")
            else:
                to.append(f"  c.{n} = s.{n}();")
                frm.append(f"  s.{n}(c.{n});")
        o.append(f"void to_c(const {sname}& s, {c}& c) {{")
        o.extend(to)
        o.append("}")
        o.append(f"void from_c(const {c}& c, {sname}& s) {{")
        o.extend(frm)
        o.append("}")
        o.append(f"void prealloc(const {sname}*, [[maybe_unused]] {c}& c) {{")
        o.extend(pre)
        o.append("}")
    o.append("}  // namespace marc::bus::cyclone::gen")
    o.append("namespace marc::bus::cyclone {")
    o.append("const std::vector<CTypeSupport>& type_table() {")
    o.append("  static const std::vector<CTypeSupport> table{")
    for sname in order:
        c = cname(sname)
        o.append(f'      CTypeSupport{{"{sname}", &{c}_desc, sizeof({c}),')
        o.append(f"          [](const void* s, void* c) {{ gen::to_c(*static_cast<const {sname}*>(s), "
                 f"*static_cast<{c}*>(c)); }},")
        o.append(f"          [](const void* c, void* s) {{ gen::from_c(*static_cast<const {c}*>(c), "
                 f"*static_cast<{sname}*>(s)); }},")
        o.append(f"          [](void* c) {{ gen::prealloc(static_cast<const {sname}*>(nullptr), "
                 f"*static_cast<{c}*>(c)); }}}},")
    o.append("  };")
    o.append("  return table;")
    o.append("}")
    o.append("}  // namespace marc::bus::cyclone")
    o.append("")
    return "\n".join(o)


def gen_fastdds(order, idl_files):
    o = []
    o.append("// Generated by idl/gen/marc_idlgen.py from idl/*.idl. Do not edit.")
    o.append('#include "fastdds_types.hpp"')
    for f in idl_files:
        o.append(f'#include "{os.path.splitext(os.path.basename(f))[0]}PubSubTypes.h"')
    o.append("namespace marc::bus::fastdds {")
    o.append("const std::vector<FastTypeSupport>& type_table() {")
    o.append("  static const std::vector<FastTypeSupport> table{")
    for sname in order:
        o.append(f'      {{"{sname}", [] {{ return static_cast<eprosima::fastdds::dds::TopicDataType*>('
                 f"new {sname}PubSubType()); }}}},")
    o.append("  };")
    o.append("  return table;")
    o.append("}")
    o.append("}  // namespace marc::bus::fastdds")
    o.append("")
    return "\n".join(o)


def write_if_changed(path, text):
    if os.path.exists(path) and open(path, encoding="utf-8").read() == text:
        return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("idl", nargs="+")
    args = ap.parse_args()
    structs, enums = {}, {}
    try:
        for f in args.idl:
            parse(f, structs, enums)
        order = list(structs.keys())  # dependency order == file order (includes come first)
        reflect = gen_reflect(structs, enums, order, args.idl)
        cyc = gen_cyclone(structs, enums, order)
        fast = gen_fastdds(order, args.idl)
    except IdlError as e:
        print(f"marc_idlgen: error: {e}", file=sys.stderr)
        return 1
    write_if_changed(os.path.join(args.out, "marc/types/reflect_gen.hpp"), reflect)
    write_if_changed(os.path.join(args.out, "cyclone/cyclone_types_gen.cpp"), cyc)
    write_if_changed(os.path.join(args.out, "fastdds/fastdds_types_gen.cpp"), fast)
    # The IDL text of every type, for recordings (MCAP schema encoding omgidl).
    idl_text = "".join(open(f, encoding="utf-8").read() for f in args.idl)
    write_if_changed(os.path.join(args.out, "marc/types/idl_text.inc"),
                     "R\"marcidl(" + idl_text + ")marcidl\"\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
