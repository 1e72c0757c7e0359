#!/usr/bin/env python3
"""Every edit of one kind to VTK files, for the differential check against VTK
(session 22): where the fuzzers reach an edit by chance and `vtk_mutants.py`
makes a few at random, a probe makes all of them.

    python3 fuzz/vtk_edits.py attributes OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py attribute-presence OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py base64-space OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py elements OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py element-order OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py appended OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py legacy-words OUT_DIR FILE.vtk...
    python3 fuzz/vtk_edits.py legacy-lines OUT_DIR FILE.vtk...
    python3 fuzz/vtk_edits.py ascii-values OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py gt-in-tags OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py unicode-space OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py references OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py unknown-attributes OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py base64-padding OUT_DIR FILE.vtu...
    python3 fuzz/vtk_edits.py information OUT_DIR FILE.vtk...
    python3 fuzz/vtk_edits.py legacy-names OUT_DIR FILE.vtk...
    python3 fuzz/vtk_edits.py legacy-version OUT_DIR FILE.vtk...
    python3 fuzz/vtk_edits.py component-names OUT_DIR FILE.vtk...
    python3 fuzz/vtk_edits.py binary-block-end OUT_DIR FILE.vtk...
    python3 fuzz/vtk_edits.py string-arrays OUT_DIR FILE.vtk...
    python3 fuzz/vtk_edits.py legacy-types OUT_DIR FILE.vtk...
    python3 fuzz/vtk_differential.py [--legacy] --refused --timeout 5 \\
        --dump target/release/examples/mesh_json OUT_DIR

- `attributes`: every attribute value but `RangeMin` and `RangeMax` given,
  one at a time, each of 20 other values (white space before or after it, a
  character reference for a space, `+`, a leading 0, `.0`, text after it, a
  second number, a sign, lower and upper case, empty, a space, doubled,
  `&#101;` for `e`, `1e1`, `0x` before it) and for a number 9 more (±1,
  twice, 2³², 2⁶⁴, −1, `e0`, plus 2³² and plus 2⁶⁴). Finding 86 and the
  counts VTK reads with white space around them came from it.
- `attribute-presence`: every attribute deleted, and written twice, one
  at a time.
- `base64-space`: in the base64 text of every inline binary array vtkio
  skips (field data, `String` and `Bit` data arrays, `Array` elements), a
  space and a line break put at each place (every n-th of a text longer
  than 48, so about 24 places an array). Finding 85 came from it.
- `elements`: every element but the root deleted, duplicated, renamed in
  lower case and given a namespace prefix (`x:`), and one with content
  made empty (`<DataArray …/>`), emptied, and given a comment or an empty
  CDATA section before its content. Findings 87 and 88 came from it.
- `legacy-words`: in a legacy file's first four lines and its section
  lines (`POINTS 8 float`, `SCALARS density float 1`, a `FIELD` array's
  line, …), every word given, one at a time, each of 13 other values
  (lower, upper and capitalized case, text after or before it, `+`, a
  leading 0, `.0`, empty, doubled, a tab before or after it, a carriage
  return after it) and for a number 6 more (±1, twice, −1, 2³², `e0`).

Session 23's, from reading where VTK's XML parser scans bytes:

- `element-order`: every two sibling elements swapped, every element made
  the first of its siblings, every array moved into every other container.
- `appended`: the appended data moved before and into every other
  element, `>` in an attribute of its start tag, text, markup and elements
  after it, its end tags left out; and at every element boundary before
  it a comment, a processing instruction or an element holding the bytes
  `<AppendedData`. Finding 89 came from it.
- `gt-in-tags`: `x=">"` last and `x="a>b"` first in every start tag.
  Finding 90 came from it.
- `unicode-space`: six kinds of white space that is not ASCII around and
  between every array's values and around the appended data. Finding 91
  came from it.
- `ascii-values`: every ASCII array's first, middle and last value given
  25 others (`nan`, `inf`, `1e400`, `-0`, `0x10`, `1.5`, a sign, a point,
  a comma, `1d0`, empty, doubled, a tab, a CR, 2³², 40 nines, `ve`, `vx`).
- `legacy-lines`: the same values in each legacy data section's first,
  middle and last value, and its first and last line left out, doubled,
  given a blank or comment line after it, tabs, a CR, spaces around.

Session 25's, from reading `vtkDataReader::ReadInformation`:

- `information`: the first and last `INFORMATION` block of a legacy file
  given one key of each type VTK reads (and one it does not read, one it
  does not find, and one an earlier walk typed that VTK 9.7.2 has not), each
  with 20 `DATA` lines (a number, a word, vectors short and long, a count
  and lines, an empty line among them, nothing), in 5 places (alone, with
  an empty line before it, before another key, a line after it, and with
  an `INFORMATION` count one more than it holds).
- `legacy-names`: every array name of a legacy file (SCALARS, FIELD
  arrays) given 17 `%` forms VTK's `DecodeString` reads its own way
  (`%zz`, a `%` at the end, `%00`, `%%`, …), one at a time, after the
  name and after its first letter. Finding 97 came from its hand-written
  first version.
- `legacy-version`: the version line's number given 39 other forms (a
  sign, white space, overflow, one number, `5.`, `5 .1`, …).
- `component-names`: a `COMPONENT_NAMES` list of 0 to 4 names (empty ones
  among them, a `%` form, one of 300 bytes) put first in every `METADATA`
  block, followed by the block's end or by an `INFORMATION 0` line.

Session 26's, from modelling VTK's stream (`cpp_istream.rs`):

- `information-stream`: as `information`, with 44 `DATA` forms that a
  line-by-line reading gets wrong and C++'s `>>` reads its own way: values
  on the lines after `DATA`, after empty lines, from a word's first bytes
  (`1.5x`, `1e+x`, `0x10`), a `DATAX` word, a word that is not `DATA`,
  lines of 300 bytes, NUL bytes, `\r`, `\v` and `\f`, `DATA 0` and what
  follows it, string vectors of lines empty and long, and numbers at their
  types' limits, in 6 places (the five, and with its block's empty line
  dropped).

Session 27's:

- `binary-block-end`: every `METADATA` block of a binary file ended by
  its empty line, without it, or by a line empty to one reader only (a
  NUL, `\r`, a space), and in the binary values after it line ends and
  such lines at the values' first four bytes, middle and end; and the
  values before each block ended in white space or a NUL.
- `string-arrays`: a string array, in 12 lists of strings (empty, 63, 64
  and 300 bytes long, holding a line break, `METADATA` or a section's
  line), 7 binary length forms (longer than needed, too long, 7e16), 4
  type words, with `METADATA` blocks after it, and of the scalar's name,
  put first into every `FIELD` and as a new `FIELD` (alone, before and
  after a numeric array) after `DATASET`, `POINT_DATA` and `CELL_DATA`.

Session 28's:

- `legacy-types`: every array's type word (`POINTS`, `SCALARS`,
  `VECTORS`, `NORMALS`, `TENSORS`, `TEXTURE_COORDINATES`, `GLOBAL_IDS`,
  `PEDIGREE_IDS`, `OFFSETS`, `CONNECTIVITY` and a `FIELD`'s arrays)
  replaced, one at a time, by each of the 18 words VTK's `ReadArray`
  knows, so that ASCII values are read as another type's text (a
  fraction as an integer, 300 as a char, 1 as a bit) and binary ones
  with another size.

Files are named after their source, the edit and a hash of their bytes, so
two edits that give the same file give one.
"""

import hashlib
import os
import re
import sys


def write(out, tag, edit, data, ext=".vtu"):
    h = hashlib.sha1(data).hexdigest()[:8]
    with open(os.path.join(out, f"{tag}-{edit}-{h}{ext}"), "wb") as f:
        f.write(data)


def values_for(v):
    vs = [" " + v, v + " ", "\t" + v, v + "\n", "+" + v, "0" + v, v + ".0", v + "x",
          v + " 1", "-" + v, v.lower(), v.upper(), "", " ", v + v, "&#32;" + v,
          v + "&#32;", v.replace("e", "&#101;"), "1e1", "0x" + v]
    if v.isdigit():
        i = int(v)
        vs += [str(i + 1), str(max(i - 1, 0)), str(i * 2), "4294967296",
               "18446744073709551616", "-1", v + "e0", str(i + 2**32), str(i + 2**64)]
    return vs


def attributes(out, path, data, tag):
    for m in re.finditer(rb'\s([A-Za-z_]+)="([^"<>]*)"', data):
        key, v = m.group(1).decode(), m.group(2).decode("latin1")
        if key in ("RangeMin", "RangeMax"):
            continue
        for k, nv in enumerate(values_for(v)):
            edited = data[: m.start(2)] + nv.encode("latin1") + data[m.end(2):]
            write(out, tag, f"{key}-{k}", edited)


def attribute_presence(out, path, data, tag):
    for m in re.finditer(rb'\s([A-Za-z_]+)="([^"<>]*)"', data):
        key = m.group(1).decode()
        write(out, tag, f"{key}-0", data[: m.start()] + data[m.end():])
        twice = data[: m.end()] + b" " + m.group(0).strip() + data[m.end():]
        write(out, tag, f"{key}-1", twice)


def base64_places(data, m, first):
    # Every n-th place from `first` in the base64 text of an array matched
    # by `m` (group 3; about 24 places of a text longer than 48): the place
    # in the text and its byte in `data`.
    text = m.group(3)
    lead = len(text) - len(text.lstrip())
    chars = text.strip()
    for pos in range(first, len(chars), max(1, len(chars) // 24)):
        yield pos, m.start(3) + lead + pos


def base64_space(out, path, data, tag):
    for m in re.finditer(rb"<(Array|DataArray)\b([^>]*)>([^<]*)<", data):
        attrs = m.group(2)
        if b'format="binary"' not in attrs:
            continue
        in_field = data.rfind(b"<FieldData", 0, m.start()) > data.rfind(b"</FieldData", 0, m.start())
        skipped = (m.group(1) == b"Array" or b'type="String"' in attrs
                   or b'type="Bit"' in attrs or in_field)
        if not skipped:
            continue
        for pos, at in base64_places(data, m, 1):
            for space in (b" ", b"\n"):
                write(out, tag, f"a{m.start()}-p{pos}-{space[0]}", data[:at] + space + data[at:])


def elements(out, path, data, tag):
    # (name, start, end of start tag, start of end tag, end), in the order
    # the elements end.
    found, stack = [], []
    for m in re.finditer(rb"<(/?)([A-Za-z_][\w:.-]*)([^>]*?)(/?)>", data):
        if m.group(1):
            if stack and stack[-1][0] == m.group(2):
                name, start, tag_end = stack.pop()
                found.append((name, start, tag_end, m.start(), m.end()))
        elif m.group(4):
            found.append((m.group(2), m.start(), m.end(), m.start(), m.end()))
        else:
            stack.append((m.group(2), m.start(), m.end()))
    for i, (name, start, tag_end, end_tag, end) in enumerate(found):
        if name == b"VTKFile":
            continue
        element = data[start:end]
        before, after = data[:start], data[end:]
        renamed = lambda new: (element.replace(b"<" + name, b"<" + new, 1)
                               .replace(b"</" + name + b">", b"</" + new + b">"))
        write(out, tag, f"e{i}-del", before + after)
        write(out, tag, f"e{i}-dup", before + element + element + after)
        write(out, tag, f"e{i}-lower", before + renamed(name.lower()) + after)
        write(out, tag, f"e{i}-ns", before + renamed(b"x:" + name) + after)
        if tag_end != end:
            write(out, tag, f"e{i}-empty", data[:tag_end - 1] + b"/>" + after)
            write(out, tag, f"e{i}-nocontent", data[:tag_end] + data[end_tag:])
            write(out, tag, f"e{i}-comment", data[:tag_end] + b"<!-- c -->" + data[tag_end:])
            write(out, tag, f"e{i}-cdata", data[:tag_end] + b"<![CDATA[]]>" + data[tag_end:])


def tree(data):
    """Every element as [name, start, end, parent index], in document
    order (a parent before its children)."""
    nodes, stack = [], []
    for m in re.finditer(rb"<(/?)([A-Za-z_][\w:.-]*)([^>]*?)(/?)>", data):
        if m.group(1):
            if stack and nodes[stack[-1]][0] == m.group(2):
                nodes[stack.pop()][2] = m.end()
        else:
            nodes.append([m.group(2), m.start(), m.end(), stack[-1] if stack else None])
            if not m.group(4):
                stack.append(len(nodes) - 1)
    return nodes


CONTAINERS = (b"PointData", b"CellData", b"FieldData", b"Points", b"Cells", b"Piece",
              b"UnstructuredGrid")


def element_order(out, path, data, tag):
    nodes = tree(data)
    children = {}
    for i, (_, _, _, parent) in enumerate(nodes):
        children.setdefault(parent, []).append(i)
    for parent, kids in children.items():
        for k in range(len(kids) - 1):
            a, b = nodes[kids[k]], nodes[kids[k + 1]]
            # Two siblings swapped, the text between them kept.
            write(out, tag, f"e{kids[k]}-swap", data[: a[1]] + data[b[1] : b[2]]
                  + data[a[2] : b[1]] + data[a[1] : a[2]] + data[b[2] :])
        for k in kids[1:]:
            first, n = nodes[kids[0]], nodes[k]
            write(out, tag, f"e{k}-first", data[: first[1]] + data[n[1] : n[2]]
                  + data[first[1] : n[1]] + data[n[2] :])
    # Every array moved into every other container, as its last child.
    for i, n in enumerate(nodes):
        if n[0] not in (b"DataArray", b"Array"):
            continue
        element = data[n[1] : n[2]]
        rest = data[: n[1]] + data[n[2] :]
        for j, c in enumerate(nodes):
            if c[0] not in CONTAINERS or j == n[3] or data[c[2] - 2 : c[2]] == b"/>":
                continue
            close = c[2] - len(b"</" + c[0] + b">")
            at = close - (len(element) if close > n[1] else 0)
            write(out, tag, f"e{i}-into{j}", rest[:at] + element + rest[at:])


def appended(out, path, data, tag):
    at = data.find(b"<AppendedData")
    nodes = tree(data)
    if at >= 0:
        n = next(n for n in nodes if n[1] == at)
        element, rest = data[n[1] : n[2]], data[: n[1]] + data[n[2] :]
        # Moved before, into and after each other element.
        for j, c in enumerate(nodes):
            if c[1] >= at or c[0] == b"VTKFile":
                continue
            write(out, tag, f"before{j}", rest[: c[1]] + element + rest[c[1] :])
            if data[c[2] - 2 : c[2]] != b"/>":
                close = c[2] - len(b"</" + c[0] + b">")
                write(out, tag, f"into{j}", rest[:close] + element + rest[close:])
        tag_end = data.index(b">", at)
        write(out, tag, "gt-in-value",
              data[:tag_end] + b' x=">"' + data[tag_end:])
        write(out, tag, "gt-in-value-first",
              data[: at + 13] + b' x=">"' + data[at + 13 :])
        end = data.rfind(b"</AppendedData>") + len(b"</AppendedData>")
        for k, extra in enumerate([b"<FieldData/>", b"junk", b"<!-- open", b"</VTKFile>",
                                   b"<UnstructuredGrid/>", b"<AppendedData/>", b"&nbsp;",
                                   b"<a></b>"]):
            write(out, tag, f"after{k}", data[:end] + extra + data[end:])
        write(out, tag, "no-end", data[:end])
        write(out, tag, "no-end-tags", data[: end - len(b"</AppendedData>")])
    # Text that holds "<AppendedData" before the data set element, and
    # between each two elements before the appended data.
    marks = [b"<!-- <AppendedData -->", b"<!--<AppendedData encoding=\"base64\">-->",
             b"<?x <AppendedData?>", b"<AppendedDataX/>", b"<!-- <AppendedData/> -->"]
    places = sorted({n[2] for n in nodes if at < 0 or n[2] <= at})
    for p in places:
        for k, m in enumerate(marks):
            write(out, tag, f"mark{k}-at{p}", data[:p] + m + data[p:])


LEGACY_KEYWORDS = (b"DATASET", b"POINTS", b"CELLS", b"OFFSETS", b"CONNECTIVITY", b"CELL_TYPES",
                   b"POINT_DATA", b"CELL_DATA", b"SCALARS", b"LOOKUP_TABLE", b"FIELD", b"VECTORS",
                   b"NORMALS", b"COLOR_SCALARS", b"ASCII", b"BINARY", b"METADATA",
                   b"INFORMATION", b"NAME", b"DATA")


def legacy_values_for(v):
    vs = [v.lower(), v.upper(), v.capitalize(), v + "x", "x" + v, "+" + v, "0" + v, v + ".0",
          "", v + " " + v, "\t" + v, v + "\t", v + "\r"]
    if v.isdigit():
        i = int(v)
        vs += [str(i + 1), str(max(i - 1, 0)), str(i * 2), "-1", "4294967296", v + "e0"]
    return vs


def split_lines(data):
    """The file's lines and where each starts."""
    lines = data.split(b"\n")
    starts, at = [], 0
    for line in lines:
        starts.append(at)
        at += len(line) + 1
    return lines, starts


def legacy_words(out, path, data, tag):
    lines, starts = split_lines(data)
    for li, line in enumerate(lines):
        field_array = re.match(rb"^[A-Za-z_]\w* \d+ \d+ \w+$", line)
        if not (li < 4 or line.split(b" ")[0] in LEGACY_KEYWORDS or field_array):
            continue
        for m in re.finditer(rb"\S+", line):
            s, e = starts[li] + m.start(), starts[li] + m.end()
            for k, nv in enumerate(legacy_values_for(m.group().decode("latin1"))):
                edited = data[:s] + nv.encode("latin1") + data[e:]
                write(out, tag, f"l{li}w{m.start()}-{k}", edited, ".vtk")


NUMBER = re.compile(rb"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def legacy_values(v):
    return ["nan", "NaN", "inf", "-inf", "1e400", "-1e400", "1e-400", "-0", "0x10", "1.5",
            "1e1", "+" + v, v + ".", "." + v, v + ",", "1d0", "", v + " " + v, "\t" + v,
            v + "\r", "4294967296", "-2147483649", "9" * 40, v + "e", v + "x"]


def legacy_lines(out, path, data, tag):
    lines, starts = split_lines(data)
    # The data lines: after a section line, up to the next; the first,
    # middle and last number of each section's lines.
    sections, current = [], None
    for li, line in enumerate(lines):
        words = line.split()
        if words and NUMBER.match(words[0]) and current is not None:
            current.append(li)
        else:
            current = []
            sections.append((li, current))
    for head, body in sections:
        if not body:
            continue
        tokens = [(li, m) for li in body for m in re.finditer(rb"\S+", lines[li])]
        picks = {0, len(tokens) // 2, len(tokens) - 1}
        for k in sorted(picks):
            li, m = tokens[k]
            s, e = starts[li] + m.start(), starts[li] + m.end()
            for j, nv in enumerate(legacy_values(m.group().decode("latin1"))):
                write(out, tag, f"l{head}t{k}-{j}", data[:s] + nv.encode("latin1") + data[e:],
                      ".vtk")
        first, last = body[0], body[-1]
        for j, edit in enumerate([
                lambda li: b"",  # the line left out
                lambda li: lines[li] + b"\n",  # a blank line after it
                lambda li: lines[li] + b"\n# note",  # a comment line after it
                lambda li: lines[li] + b"\n" + lines[li],  # given twice
                lambda li: lines[li].replace(b" ", b"\t"),
                lambda li: lines[li] + b"\r",
                lambda li: b"  " + lines[li] + b"  "]):
            for li in sorted({first, last}):
                edited_lines = lines[:li] + [edit(li)] + lines[li + 1:]
                if j == 0:
                    edited_lines = lines[:li] + lines[li + 1:]
                write(out, tag, f"l{head}L{li}-{j}", b"\n".join(edited_lines), ".vtk")
        if len(body) > 1:
            joined = lines[:first] + [lines[first] + b" " + lines[first + 1]] + lines[first + 2:]
            write(out, tag, f"l{head}-join", b"\n".join(joined), ".vtk")


def ascii_values(out, path, data, tag):
    # Every ASCII array: its first, middle and last value given each of
    # the legacy probe's values.
    for m in re.finditer(rb'<DataArray([^>]*format="ascii"[^>]*)>([^<]*)</DataArray>', data):
        name = re.search(rb'Name="([^"]*)"', m.group(1))
        name = re.sub(r"[^A-Za-z0-9_.-]", "_", name.group(1).decode("latin1")) if name else "unnamed"
        tokens = list(re.finditer(rb"\S+", m.group(2)))
        if not tokens:
            continue
        for k in sorted({0, len(tokens) // 2, len(tokens) - 1}):
            t = tokens[k]
            s, e = m.start(2) + t.start(), m.start(2) + t.end()
            for j, nv in enumerate(legacy_values(t.group().decode("latin1"))):
                write(out, tag, f"{name}-t{k}-{j}", data[:s] + nv.encode("latin1") + data[e:])


def gt_in_tags(out, path, data, tag):
    # `>` in an attribute value of each start tag (XML allows it there):
    # VTK finds an array's inline data, and the appended data, from the
    # first `>` after the tag's start.
    for i, m in enumerate(re.finditer(rb"<([A-Za-z_][\w.-]*)([^<>]*?)(/?)>", data)):
        if m.group(1) in (b"xml",):
            continue
        end = m.end(2)
        write(out, tag, f"t{i}-gt", data[:end] + b' x=">"' + data[end:])
        write(out, tag, f"t{i}-gt-first",
              data[: m.end(1)] + b' x="a>b"' + data[m.end(1) :])


UNICODE_SPACES = {"nbsp": "\u00a0", "nel": "\u0085", "ls": "\u2028", "ideo": "\u3000",
                  "en": "\u2002", "ogham": "\u1680"}


def unicode_space(out, path, data, tag):
    # White space that is not ASCII (Rust's `trim` removes it, C's
    # `isspace` does not) in each array's text: after its first value,
    # before it, after its last, and for a separating space; and before
    # and after the appended data. Finding 91 came from it.
    arrays = rb"(<(?:DataArray|Array)[^>]*>)([^<]*)(</(?:DataArray|Array)>)"
    for k, m in enumerate(re.finditer(arrays, data)):
        body = m.group(2)
        tokens = list(re.finditer(rb"\S+", body))
        if not tokens:
            continue
        first, last = tokens[0], tokens[-1]
        for name, space in UNICODE_SPACES.items():
            b = space.encode()
            variants = [body[: first.end()] + b + body[first.end() :],
                        body[: first.start()] + b + body[first.start() :],
                        body[: last.end()] + b + body[last.end() :]]
            if len(tokens) > 1:
                variants.append(body[: first.end()] + b + body[first.end() + 1 :])
            for j, v in enumerate(variants):
                write(out, tag, f"a{k}-{name}-{j}", data[: m.start(2)] + v + data[m.end(2) :])
    if b"<AppendedData" in data:
        at = data.index(b"<AppendedData")
        underscore = data.index(b"_", data.index(b">", at))
        end = data.index(b"</AppendedData>")
        for name, space in UNICODE_SPACES.items():
            b = space.encode()
            write(out, tag, f"app-{name}", data[:underscore] + b + data[underscore:])
            write(out, tag, f"append-{name}", data[:end] + b + data[end:])


def references(out, path, data, tag):
    # Every attribute value (but `RangeMin` and `RangeMax`) written as
    # character references: each character (`&#56;` for `8`), and the
    # first one only, in hexadecimal (`&#x38;8`). XML readers, VTK's
    # expat among them, read the value the references stand for.
    for m in re.finditer(rb'\s([A-Za-z_]+)="([^"<>&]*)"', data):
        key, v = m.group(1).decode(), m.group(2).decode("latin1")
        if key in ("RangeMin", "RangeMax") or not v:
            continue
        variants = ["".join(f"&#{ord(c)};" for c in v), f"&#x{ord(v[0]):x};" + v[1:]]
        for k, nv in enumerate(variants):
            edited = data[: m.start(2)] + nv.encode("latin1") + data[m.end(2):]
            write(out, tag, f"{key}-ref{k}", edited)


def unknown_attributes(out, path, data, tag):
    # An attribute VTK does not read added to each start tag (`x="1"`),
    # and one it reads on other elements (`Name="x"`); VTK ignores both.
    for i, m in enumerate(re.finditer(rb"<([A-Za-z_][\w.-]*)([^<>]*?)(/?)>", data)):
        end = m.end(2)
        for k, a in enumerate([b' x="1"', b' Name="x"']):
            if a[1:6] in m.group(2):
                continue
            write(out, tag, f"t{i}-{m.group(1).decode()}-u{k}", data[:end] + a + data[end:])


def base64_padding(out, path, data, tag):
    # In the base64 text of every inline binary array, a character made
    # `=` at each place (every n-th of a text longer than 48), and `==`
    # put between two quartets: VTK's decoder reads `=` as a zero in a
    # quartet's first two places and as the stream's end in its last two
    # (`vtkBase64Utilities::DecodeTriplet`).
    for m in re.finditer(rb"<(Array|DataArray)\b([^>]*)>([^<]*)<", data):
        if b'format="binary"' not in m.group(2):
            continue
        for pos, at in base64_places(data, m, 0):
            write(out, tag, f"a{m.start()}-p{pos}-eq", data[:at] + b"=" + data[at + 1:])
            if pos % 4 == 0 and pos:
                write(out, tag, f"a{m.start()}-p{pos}-pad", data[:at] + b"==" + data[at:])

# One key of each type `ReadInformation` reads, one it does not read, one it
# does not find, and `MAX_DISCRETE_VALUES` (an enum, not a key, in VTK 9.7.2).
INFORMATION_KEYS = [
    "DATA_TIME_STEP LOCATION vtkDataObject", "L2_NORM_RANGE LOCATION vtkDataArray",
    "NUMBER_OF_BLANKED_POINTS LOCATION vtkOverlappingAMR", "GUI_HIDE LOCATION vtkAbstractArray",
    "WHOLE_EXTENT LOCATION vtkStreamingDemandDrivenPipeline",
    "UNITS_LABEL LOCATION vtkDataArray", "INPUT_REQUIRED_DATA_TYPE LOCATION vtkAlgorithm",
    "REQUEST_DATA LOCATION vtkDemandDrivenPipeline", "X LOCATION Y",
    "MAX_DISCRETE_VALUES LOCATION vtkAbstractArray"]
INFORMATION_DATA = [
    "DATA 1", "DATA 1.5", "DATA -1", "DATA 2147483648", "DATA x", "DATA", "DATA 0",
    "DATA 2 0 1", "DATA 2 0", "DATA 2 0 1 junk", "DATA 2\nfoo\nbar", "DATA 2\n\nbar",
    "DATA 0 junk", "DATAX 1", "DATA\t1", "DATA 1.5x", "DATA 3 a b c", "DATA 2\n0 1", "",
    "DATA 1 2"]


L2_KEY = b"NAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA 2 0 1\n"


def information_blocks(data):
    """The first and last `INFORMATION` block of `data`: each one's offset,
    the file before its keys and the file after them."""
    blocks = list(re.finditer(rb"\nMETADATA\nINFORMATION (\d+)\n", data))
    for m in {blocks[0].start(): blocks[0], blocks[-1].start(): blocks[-1]}.values() if blocks else []:
        # The block's keys run to its empty line.
        end = data.index(b"\n\n", m.end() - 1)
        yield m.start(), data[:m.start()] + b"\nMETADATA\n", data[end + 1:]


def information(out, path, data, tag):
    for at, head, tail in information_blocks(data):
        for i, name in enumerate(INFORMATION_KEYS):
            for j, d in enumerate(INFORMATION_DATA):
                key = f"NAME {name}\n{d}\n".encode() if d else f"NAME {name}\n".encode()
                for k, body in enumerate([
                        b"INFORMATION 1\n" + key,
                        b"INFORMATION 1\n\n" + key,
                        b"INFORMATION 2\n" + key + L2_KEY,
                        b"INFORMATION 1\n" + key + b"COMPONENT_X\n",
                        b"INFORMATION 2\n" + key]):
                    write(out, tag, f"i{at}-k{i}-d{j}-p{k}", head + body + tail, ".vtk")

INFORMATION_STREAM_DATA = [
    "DATA\n1", "DATA\n\n1", "DATA\n\n\n2 0\n1", "DATA 2\n0\n\n1", "DATA 2 0\n1x",
    "DATA 1e", "DATA 1e+x", "DATA 1e5.5", "DATA 0x10", "DATA .5", "DATA +.5e-3", "DATA 1,5",
    "DATA -", "DATA 1e999", "DATA 1e-320", "DATAX\n1", "DATA1", "WORD 1", "WORD\n1",
    "DATA 9223372036854775807", "DATA -9223372036854775809", "DATA 18446744073709551615",
    "DATA -1x", "DATA 2 0 1" + " " * 300, "DATA " + "1" * 300, "DATA " + "x" * 300,
    "DATA 1\r", "DATA\r\n1\r", "DATA\x0b1", "DATA\x0c2\x0c0\x0c1", "DATA\x001",
    "DATA 1\x00x", "DATA 0\n", "DATA 0 x", "DATA 0\n\nx", "DATA 2\nline\n\n",
    "DATA 2\n\nline", "DATA 2\n" + "l" * 300 + "\nx", "DATA -1\nx", "DATA 1x\nv",
    "DATA 3\na\nb", "DATA 2 0 1\n\n\nNAME GUI_HIDE LOCATION vtkAbstractArray\nDATA 1",
    "DATA 2 0 1 NAME", "DATA " + "2" * 40]


def information_stream(out, path, data, tag):
    for at, head, tail in information_blocks(data):
        for i, name in enumerate(INFORMATION_KEYS):
            for j, d in enumerate(INFORMATION_STREAM_DATA):
                key = f"NAME {name}\n{d}\n".encode("latin-1")
                for k, (body, rest) in enumerate([
                        (b"INFORMATION 1\n" + key, tail),
                        (b"INFORMATION 1\n\n" + key, tail),
                        (b"INFORMATION 2\n" + key + L2_KEY, tail),
                        (b"INFORMATION 1\n" + key + b"COMPONENT_X\n", tail),
                        (b"INFORMATION 2\n" + key, tail),
                        (b"INFORMATION 1\n" + key, tail[1:])]):
                    write(out, tag, f"s{at}-k{i}-d{j}-p{k}", head + body + rest, ".vtk")


LEGACY_NAME_EDITS = ["%zz", "%", "%4", "%g1", "%1g", "%00", "%2", "%%", "%%41", "%0A", "%7",
                     "%-1", "%+1", "%4g", "%20", "%e9", "%zzx"]
LEGACY_VERSIONS = [
    "+5.1", "\t5.1", " 5.1", "\x0b5.1", "\x0c5.1", "5.1x", "5", "5.", "05.1", "-5.1", "5 .1",
    "5. 1", "5.+1", "5.-1", "+-5.1", "99999999999.1", "4294967301.1", "2147483653.1",
    "2147483647.1", "2147483648.1", "-2147483648.1", "-2147483649.1", "x5.1", ".5", "6.0",
    "5.99999999999", "5.2147483648", "0x5.1", "5e0.1", "5.1.2", "5,1", "4.2", "3.0", "\r5.1",
    "5.\t1", "0005.0001", "5..1", "+ 5.1", "1.0"]


def legacy_names(out, path, data, tag):
    lines, starts = split_lines(data)
    for li, line in enumerate(lines):
        m = (re.match(rb"^(SCALARS) (\S+) ", line)
             or re.match(rb"^()([A-Za-z_][^ ]*) \d+ \d+ \w+$", line))
        if not m or line.startswith(b"FIELD "):
            continue
        s, e = starts[li] + m.start(2), starts[li] + m.end(2)
        name = m.group(2)
        for k, edit in enumerate(LEGACY_NAME_EDITS):
            for place, renamed in enumerate([name + edit.encode(), name[:1] + edit.encode()
                                             + name[1:]]):
                write(out, tag, f"n{li}-{k}-{place}", data[:s] + renamed + data[e:], ".vtk")


def legacy_version(out, path, data, tag):
    first = data.split(b"\n", 1)[0]
    if not first.startswith(b"# vtk DataFile Version "):
        return
    for k, version in enumerate(LEGACY_VERSIONS):
        line = b"# vtk DataFile Version " + version.encode("latin1")
        write(out, tag, f"v{k}", line + data[len(first):], ".vtk")

COMPONENT_NAME_LISTS = [[], ["x"], ["x", ""], ["", "x"], ["x", "y", "z"], ["x", "", "z"],
                        ["", "", ""], ["x", "y", ""], ["x", "y", "z", "w"], ["%zz"],
                        ["a" * 300], ["x", "y", "z", ""]]


def component_names(out, path, data, tag):
    for m in re.finditer(rb"\nMETADATA\n", data):
        at = m.end()
        for i, names in enumerate(COMPONENT_NAME_LISTS):
            listed = b"COMPONENT_NAMES\n" + b"".join(n.encode() + b"\n" for n in names)
            for j, after in enumerate([b"", b"INFORMATION 0\n"]):
                write(out, tag, f"c{m.start()}-{i}-{j}", data[:at] + listed + after + data[at:],
                      ".vtk")


# A binary file's `METADATA` block ended by its empty line, without it, or
# by a line that is empty to one reader only (VTK's `strlen` of a line from
# `getline`, so a NUL or a dropped last `\r`; vtkio's `\n` or `\r\n`).
BLOCK_ENDS = [b"\n", b"", b"\0\n", b"\r\n", b" \n", b"\0", b"\r\r\n", b"\0x\n"]
# Bytes put into binary values: line ends, and lines empty to one reader.
VALUE_BYTES = [b"\n", b"\n\n", b"\n\0", b"\n\r\n", b"\0\n", b"\r\n\r\n", b"\n \n",
               b"\n\x0c\n"]
# Bytes that end the values before a block, which VTK's search for the
# block pops or does not.
VALUE_ENDS = [b"\n", b"\r", b"\n\n", b" ", b"\r\n", b"\0"]


def binary_values(data):
    """The first binary values of `data`: from the first line holding a
    byte that is not printable ASCII to the next line that looks like a
    section's (a word of three letters or more)."""
    for m in re.finditer(rb"[^\n]*\n", data):
        if re.search(rb"[^\x20-\x7e\n]", m.group()):
            end = re.compile(rb"\n[A-Za-z_]{3,}[ \n]").search(data, m.start() + 1)
            return m.start(), end.start() if end else len(data)
    return None


def binary_block_end(out, path, data, tag):
    if data.split(b"\n", 3)[2:3] != [b"BINARY"]:
        return
    for m in re.finditer(rb"\nMETADATA\n", data):
        # The block's keys run to its empty line.
        end = data.find(b"\n\n", m.end() - 1)
        if end < 0:
            continue
        head, tail = data[:end + 1], data[end + 2:]
        values = binary_values(tail)
        for i, ending in enumerate(BLOCK_ENDS):
            write(out, tag, f"e{m.start()}-{i}", head + ending + tail, ".vtk")
            if values is None:
                continue
            at, stop = values
            n = stop - at
            for k in sorted({0, 1, 2, 3, n // 2, n - 2, n - 1}):
                for j, put in enumerate(VALUE_BYTES):
                    if 0 <= k and k + len(put) <= n:
                        v = tail[:at + k] + put + tail[at + k + len(put):]
                        write(out, tag, f"e{m.start()}-{i}-v{k}-{j}", head + ending + v, ".vtk")
        # The values before the block ending in white space or a NUL.
        for k in range(1, 4):
            for j, put in enumerate(VALUE_ENDS):
                at = m.start() - (k - 1) - len(put)
                if at > 0:
                    write(out, tag, f"b{m.start()}-{k}-{j}",
                          data[:at] + put + data[at + len(put):], ".vtk")


# String arrays as VTK's writer writes them (`vtkDataWriter::WriteArray`):
# in binary files each string's length in 1, 2, 4 or 8 big-endian bytes,
# the top two bits of the first saying which, then its bytes; in ASCII
# files one line each, white space and other bytes %-encoded.
def string_length(n):
    if n < 1 << 6:
        return bytes([0xC0 | n])
    if n < 1 << 14:
        return (0x8000 | n).to_bytes(2, "big")
    if n < 1 << 30:
        return (0x4000_0000 | n).to_bytes(4, "big")
    return n.to_bytes(8, "big")


STRING_LISTS = [["a"], ["", ""], ["a b", "c"], ["x" * 63], ["x" * 64], ["x" * 300],
                ["line\nbreak"], ["METADATA"], ["%zz"], ["", "", ""], ["\r", "\0"],
                ["POINT_DATA 8"]]
# Lengths VTK reads its own way: not the shortest form, too long, huge.
STRING_BYTES = [b"\x80\x03abc", b"\x40\x00\x00\x03abc", b"\x00" * 7 + b"\x03abc",
                b"\xc5ab", b"\x00\xff" + b"\x00" * 6 + b"ab", b"\x3fab", b"\xffab"]
STRING_AFTER = [b"", b"METADATA\nINFORMATION 0\n\n",
                b"METADATA\nCOMPONENT_NAMES\nname\n\n"]


def string_array(binary, name, ty, strings, raw=None, after=b""):
    values = raw if raw is not None else (
        b"".join(string_length(len(x.encode("latin-1"))) + x.encode("latin-1") for x in strings)
        if binary else b"".join(x.encode("latin-1") + b"\n" for x in strings))
    count = len(strings) if raw is None else 1
    head = b"%s 1 %d %s\n" % (name, count, ty)
    return head + values + (b"\n" if binary else b"") + after


def string_arrays(out, path, data, tag):
    binary = data.split(b"\n", 3)[2:3] == [b"BINARY"]
    dummy = b"dummy 1 1 float\n" + (b"?\x00\x00\x00\n" if binary else b"0.5\n")
    arrays = []
    for i, strings in enumerate(STRING_LISTS):
        arrays.append((f"l{i}", string_array(binary, b"names", b"string", strings)))
    if binary:
        for i, raw in enumerate(STRING_BYTES):
            arrays.append((f"b{i}", string_array(binary, b"names", b"string", [], raw)))
    for i, ty in enumerate([b"utf8_string", b"String", b"STRING", b"stringX"]):
        arrays.append((f"t{i}", string_array(binary, b"names", ty, ["a", "b"])))
    for i, after in enumerate(STRING_AFTER[1:]):
        arrays.append((f"m{i}", string_array(binary, b"names", b"string", ["a"], after=after)))
    arrays.append(("s", string_array(binary, b"density", b"string", ["a"])))
    places = []
    for m in re.finditer(rb"\n(DATASET UNSTRUCTURED_GRID|POINT_DATA \d+|CELL_DATA \d+)\n", data):
        places.append((m.end(), None))
    for m in re.finditer(rb"\nFIELD (\S+) (\d+)\n", data):
        places.append((m.end(), m))
    for k, (at, field) in enumerate(places):
        for a, array in arrays:
            if field is None:
                for j, body in enumerate([array, array + dummy, dummy + array]):
                    new = b"FIELD extra %d\n" % (1 + (j > 0)) + body
                    write(out, tag, f"f{k}-{a}-{j}", data[:at] + new + data[at:], ".vtk")
            else:
                n = int(field.group(2)) + 1
                head = data[:field.start()] + b"\nFIELD %s %d\n" % (field.group(1), n)
                write(out, tag, f"f{k}-{a}", head + array + data[at:], ".vtk")


# The type words `vtkDataReader::ReadArray` compares a header's type with.
VTK_TYPES = [b"bit", b"char", b"signed_char", b"unsigned_char", b"short", b"unsigned_short",
             b"vtkIdType", b"int", b"unsigned_int", b"long", b"unsigned_long", b"vtktypeint64",
             b"vtktypeuint64", b"float", b"double", b"string", b"utf8_string", b"variant"]
TYPED_LINES = [rb"POINTS \S+ (\S+)", rb"SCALARS \S+ (\S+)( \S+)?",
               rb"(?:VECTORS|NORMALS|TENSORS|GLOBAL_IDS|PEDIGREE_IDS) \S+ (\S+)",
               rb"TEXTURE_COORDINATES \S+ \S+ (\S+)", rb"(?:OFFSETS|CONNECTIVITY) (\S+)",
               rb"[A-Za-z_]\w* \d+ \d+ ([a-z_A-Z]\w*)"]


def legacy_types(out, path, data, tag):
    lines, starts = split_lines(data)
    for li, line in enumerate(lines):
        for pattern in TYPED_LINES:
            m = re.fullmatch(pattern, line.rstrip())
            if m:
                break
        else:
            continue
        s, e = starts[li] + m.start(1), starts[li] + m.end(1)
        for ty in VTK_TYPES:
            if ty != m.group(1):
                write(out, tag, f"l{li}-{ty.decode()}", data[:s] + ty + data[e:], ".vtk")


def main():
    probes = {"attributes": attributes, "attribute-presence": attribute_presence,
              "base64-space": base64_space,
              "elements": elements, "element-order": element_order,
              "appended": appended, "legacy-words": legacy_words,
              "legacy-lines": legacy_lines, "ascii-values": ascii_values,
              "gt-in-tags": gt_in_tags, "unicode-space": unicode_space,
              "references": references, "unknown-attributes": unknown_attributes,
              "base64-padding": base64_padding,
              "information": information, "legacy-names": legacy_names,
              "information-stream": information_stream,
              "legacy-version": legacy_version, "component-names": component_names,
              "binary-block-end": binary_block_end, "string-arrays": string_arrays,
              "legacy-types": legacy_types}
    if len(sys.argv) < 4 or sys.argv[1] not in probes:
        sys.exit(__doc__)
    kind, out, paths = sys.argv[1], sys.argv[2], sys.argv[3:]
    os.makedirs(out, exist_ok=True)
    probe = probes[kind]
    for path in paths:
        with open(path, "rb") as f:
            data = f.read()
        probe(out, path, data, os.path.basename(path).rsplit(".", 1)[0])
    print(len(os.listdir(out)), "files in", out)


if __name__ == "__main__":
    main()
