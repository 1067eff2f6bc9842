#!/usr/bin/env python3
"""Writes the crafted bad-file corpus of the spectrum loaders (docs/FORMAT.md).

Each file breaks exactly one rule (README.md lists them; tests/implicit/test_spectrum_file.cpp
checks that each is rejected with the right message). The binary files are built by an
independent writer of the .coab layout below, starting from valid spectra that the test suite
also decodes (good_*.coab), so the corpus cross-checks the C++ encoder's layout.

Run from anywhere: python3 tests/data/bad/coab/make_corpus.py
"""
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
FACES = {0: 6, 1: 5, 2: 3, 3: 3}          # box, triangular prism, cylinder, truncated cone
IDENTITY = ((1, 0, 0), (0, 1, 0), (0, 0, 1))


def f32(*values):
    return b"".join(struct.pack("<f", v) for v in values)


def coefficient_count(lateral, degree):
    return degree + 1 if lateral else (degree + 1) * (degree + 2) // 2


def basic_faces(ptype):
    faces = []
    for f in range(FACES.get(ptype, 6)):
        lateral = ptype in (2, 3) and f == 0
        faces.append((1, [0.0] * coefficient_count(lateral, 1)))
    return faces


def element(ptype, params, sign=0, flags=0, blend=0.0, origin=(0, 0, 0), axes=IDENTITY,
            faces=None, mirror=None, face_count=None, face_reserved=0):
    out = struct.pack("<BBBB", ptype, sign, flags, FACES.get(ptype, 6) if face_count is None
                      else face_count)
    out += f32(blend) + f32(*origin)
    for axis in axes:
        out += f32(*axis)
    out += f32(*params)
    if flags & 1:
        normal, offset = mirror
        out += f32(*normal) + f32(offset)
    for degree, coefficients in (faces if faces is not None else basic_faces(ptype)):
        out += struct.pack("<BBBB", degree, face_reserved, 0, 0) + f32(*coefficients)
    return out


def spectrum(levels, source=b"", scale=1.0, offset=(0, 0, 0), bmin=(-0.5, -0.5, -0.5),
             bmax=(0.5, 0.5, 0.5), magic=b"COAB", version=1, kind=1, reserved=0,
             level_count=None, element_count=None, source_len=None, padding=None,
             size_delta=0, table=None, trailing=b"", cut=0):
    """levels: a list of lists of encoded elements."""
    n_levels = len(levels) if level_count is None else level_count
    n_elements = sum(len(l) for l in levels) if element_count is None else element_count
    src_len = len(source) if source_len is None else source_len
    pad = padding if padding is not None else b"\0" * ((4 - len(source) % 4) % 4)
    body = f32(scale) + f32(*offset) + f32(*bmin) + f32(*bmax) + source + pad
    counts = table if table is not None else [len(l) for l in levels]
    body += b"".join(struct.pack("<I", c) for c in counts)
    body += b"".join(e for l in levels for e in l) + trailing
    if cut:
        body = body[:-cut]
    size = 32 + len(body) + size_delta
    head = magic + struct.pack("<HHQIIII", version, kind, size, n_levels, n_elements, src_len,
                               reserved)
    return head + body


BOX = element(0, (0.5, 0.5, 0.5))
HOLE = element(2, (0.2, 0.6), sign=1)
GOOD = [[BOX], [HOLE]]

BINARY = {
    # Valid references (decoded by the tests; the corpus is built from them).
    "good_box_with_hole.coab": spectrum(GOOD),
    "good_mirrored.coab": spectrum([[BOX], [element(2, (0.1, 0.2), flags=1, origin=(0.6, 0, 0),
                                                    axes=((0, 1, 0), (0, 0, 1), (1, 0, 0)),
                                                    mirror=((1, 0, 0), 0.0))]]),
    # Header.
    "empty.coab": b"",
    "truncated_header.coab": spectrum(GOOD)[:40],
    "bad_magic.coab": spectrum(GOOD, magic=b"COAX"),
    "version_zero.coab": spectrum(GOOD, version=0),
    "future_version.coab": spectrum(GOOD, version=2),
    "scene_kind.coab": spectrum(GOOD, kind=2),
    "size_field_mismatch.coab": spectrum(GOOD, size_delta=4),
    "zero_levels.coab": spectrum(GOOD, level_count=0),
    "too_many_levels.coab": spectrum(GOOD, level_count=5000),
    "counts_exceed_file.coab": spectrum(GOOD, level_count=4096, element_count=65536),
    "element_count_mismatch.coab": spectrum([[BOX, BOX], [HOLE]], element_count=2),
    "reserved_nonzero.coab": spectrum(GOOD, reserved=1),
    "source_too_long.coab": spectrum(GOOD, source_len=2000),
    "source_not_utf8.coab": spectrum(GOOD, source=b"\xff\xfechair"),
    "source_padding_nonzero.coab": spectrum(GOOD, source=b"ab", padding=b"\0x"),
    "nan_scale.coab": spectrum(GOOD, scale=math.nan),
    "negative_scale.coab": spectrum(GOOD, scale=-1.0),
    "bbox_inverted.coab": spectrum(GOOD, bmin=(0.5, -0.5, -0.5), bmax=(-0.5, 0.5, 0.5)),
    "level_without_elements.coab": spectrum(GOOD, table=[1, 0], element_count=1),
    "second_level_two_elements.coab": spectrum([[BOX], [HOLE, HOLE]]),
    "trailing_bytes.coab": spectrum(GOOD, trailing=b"\0\0\0\0"),
    "truncated_element.coab": spectrum(GOOD, cut=20),
    # Elements.
    "unknown_type.coab": spectrum([[element(7, (0.5, 0.5, 0.5))]]),
    "bad_sign.coab": spectrum([[element(0, (0.5, 0.5, 0.5), sign=2)]]),
    "unknown_flags.coab": spectrum([[element(0, (0.5, 0.5, 0.5), flags=2)]]),
    "wrong_face_count.coab": spectrum([[element(0, (0.5, 0.5, 0.5), face_count=5)]]),
    "degree_five.coab": spectrum([[element(0, (0.5, 0.5, 0.5),
                                           faces=[(5, [0.0] * 21)] + basic_faces(0)[1:])]]),
    "degree_zero.coab": spectrum([[element(0, (0.5, 0.5, 0.5),
                                           faces=[(0, [0.0])] + basic_faces(0)[1:])]]),
    "face_reserved_nonzero.coab": spectrum([[element(0, (0.5, 0.5, 0.5), face_reserved=9)]]),
    "inf_coefficient.coab": spectrum([[element(0, (0.5, 0.5, 0.5),
                                               faces=[(1, [0.0, math.inf, 0.0])] +
                                               basic_faces(0)[1:])]]),
    "huge_coefficient.coab": spectrum([[element(0, (0.5, 0.5, 0.5),
                                                faces=[(1, [1e7, 0.0, 0.0])] +
                                                basic_faces(0)[1:])]]),
    "nan_origin.coab": spectrum([[element(0, (0.5, 0.5, 0.5), origin=(0, math.nan, 0))]]),
    "not_orthonormal.coab": spectrum([[element(0, (0.5, 0.5, 0.5),
                                               axes=((1.01, 0, 0), (0, 1, 0), (0, 0, 1)))]]),
    "left_handed.coab": spectrum([[element(0, (0.5, 0.5, 0.5),
                                           axes=((1, 0, 0), (0, 1, 0), (0, 0, -1)))]]),
    "zero_extent.coab": spectrum([[element(0, (0.5, 0.0, 0.5))]]),
    "negative_radius.coab": spectrum([[BOX], [element(2, (-0.2, 0.6), sign=1)]]),
    "clockwise_triangle.coab": spectrum([[element(1, (0, 0, 0, 0.3, 0.3, 0, 0.2))]]),
    "cone_radii_zero.coab": spectrum([[element(3, (0.0, 0.0, 0.2))]]),
    "negative_first_element.coab": spectrum([[element(0, (0.5, 0.5, 0.5), sign=1)]]),
    "negative_blend.coab": spectrum([[BOX], [element(2, (0.2, 0.6), blend=-0.1)]]),
    "mirror_not_unit.coab": spectrum([[BOX], [element(2, (0.1, 0.2), flags=1,
                                                      mirror=((2, 0, 0), 0.0))]]),
}

JSON_HEAD = '"format": "coab-spectrum", "version": 1, "bbox": {"min": [-1, -1, -1], "max": [1, 1, 1]}'
JBOX = '{"type": "box", "sign": "positive", "origin": [0, 0, 0], "half_extents": [0.5, 0.5, 0.5]}'


def spec(levels_text, head=JSON_HEAD, extra=""):
    return "{" + head + ', "levels": ' + levels_text + extra + "}\n"


def one(element_text):
    return spec('[{"elements": [' + element_text + "]}]")


JSON = {
    "good_minimal.json": one(JBOX),
    "syntax_error.json": '{"format": "coab-spectrum", "version": 1,\n',
    "not_an_object.json": "[1, 2, 3]\n",
    "wrong_format.json": spec('[{"elements": [' + JBOX + "]}]",
                              head=JSON_HEAD.replace("coab-spectrum", "coab-mesh")),
    "future_version.json": spec('[{"elements": [' + JBOX + "]}]",
                                head=JSON_HEAD.replace('"version": 1', '"version": 2')),
    "version_not_integer.json": spec('[{"elements": [' + JBOX + "]}]",
                                     head=JSON_HEAD.replace('"version": 1', '"version": 1.5')),
    "unknown_member.json": spec('[{"elements": [' + JBOX + "]}]", extra=', "colour": "red"'),
    "duplicate_member.json": spec('[{"elements": [' + JBOX + "]}]",
                                  extra=', "levels": []'),
    "missing_bbox.json": '{"format": "coab-spectrum", "version": 1, "levels": [{"elements": [' +
                         JBOX + "]}]}\n",
    "no_levels.json": spec("[]"),
    "unknown_type.json": one(JBOX.replace('"box"', '"sphere"')),
    "bad_sign.json": one(JBOX.replace('"positive"', '"plus"')),
    "degree_five.json": one(JBOX[:-1] + ', "faces": [' + ", ".join(
        ['{"degree": 5, "coefficients": []}'] +
        ['{"degree": 1, "coefficients": [0, 0, 0]}'] * 5) + "]}"),
    "coefficient_count.json": one(JBOX[:-1] + ', "faces": [' + ", ".join(
        ['{"degree": 2, "coefficients": [0, 0, 0]}'] +
        ['{"degree": 1, "coefficients": [0, 0, 0]}'] * 5) + "]}"),
    "coefficient_string.json": one(JBOX[:-1] + ', "faces": [' + ", ".join(
        ['{"degree": 1, "coefficients": [0, "0.1", 0]}'] +
        ['{"degree": 1, "coefficients": [0, 0, 0]}'] * 5) + "]}"),
    "faces_count.json": one(JBOX[:-1] + ', "faces": [' + ", ".join(
        ['{"degree": 1, "coefficients": [0, 0, 0]}'] * 5) + "]}"),
    "beyond_float.json": one(JBOX.replace("[0.5, 0.5, 0.5]", "[0.5, 1e39, 0.5]")),
    "not_orthonormal.json": one(JBOX[:-1] + ', "axes": [[1, 0, 0], [0.1, 1, 0], [0, 0, 1]]}'),
    "deep_nesting.json": one(JBOX[:-1] + ', "axes": ' + "[" * 100 + "]" * 100 + "}"),
    "negative_radius.json": spec('[{"elements": [' + JBOX + ']}, {"elements": [{"type": '
                                 '"cylinder", "sign": "negative", "origin": [0, 0, 0], '
                                 '"radius": -0.2, "half_height": 0.6}]}]'),
    "first_element_negative.json": one(JBOX.replace('"positive"', '"negative"')),
    "second_level_two_elements.json": spec('[{"elements": [' + JBOX + ']}, {"elements": [' +
                                           JBOX + ", " + JBOX + "]}]"),
    "mirror_missing_offset.json": spec('[{"elements": [' + JBOX + ']}, {"elements": [' +
                                       JBOX[:-1] + ', "mirror": {"normal": [1, 0, 0]}}]}]'),
    "nan_literal.json": one(JBOX.replace("[0.5, 0.5, 0.5]", "[0.5, NaN, 0.5]")),
    "source_not_string.json": spec('[{"elements": [' + JBOX + "]}]", extra=', "source": 42'),
    "clockwise_triangle.json": one('{"type": "triangular_prism", "sign": "positive", "origin": '
                                   '[0, 0, 0], "corners": [[0, 0], [0, 0.3], [0.3, 0]], '
                                   '"half_height": 0.2}'),
    "cone_radii_zero.json": one('{"type": "truncated_cone", "sign": "positive", "origin": '
                                '[0, 0, 0], "radius_bottom": 0, "radius_top": 0, '
                                '"half_height": 0.2}'),
    "box_with_cylinder_members.json": one(JBOX[:-1] + ', "radius": 0.3}'),
}

if __name__ == "__main__":
    for name, data in BINARY.items():
        with open(os.path.join(HERE, name), "wb") as f:
            f.write(data)
    for name, text in JSON.items():
        with open(os.path.join(HERE, name), "w") as f:
            f.write(text)
    print(f"wrote {len(BINARY)} binary and {len(JSON)} JSON files to {HERE}")
