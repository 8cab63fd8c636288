#!/usr/bin/env python3
"""Writes the fixed fuzz corpus replayed by tests/fuzz/replay_test.cpp.

    python3 tests/fuzz/make_corpus.py

The output (tests/fuzz/corpus/) is kept in the repository: the corpus is
fixed and the same on every run. This script only records how it was made;
run it again after changing it and commit what it writes. Everything is
derived from the bases below and a seeded generator (no shearlab needed).

corpus/configs/<module>/*.json  --config for piv, strain, synth
corpus/scenes/*.json            dem check / dem run scenes
corpus/fields/*.csv             strain inputs
corpus/images/*                 piv A A (one image twice)
corpus/sequences/<name>/        piv on a folder of frames
"""
import copy
import json
import os
import random
import shutil
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "corpus")
rng = random.Random(15)

# Small valid bases (a subset of each module's keys, as users write them).
BASES = {
    "piv": {"windows_px": [32, 16], "overlap": 0.5, "final_iterations": 1,
            "validation": {"median_threshold": 2.0, "min_correlation": 0.25},
            "preprocess": {"clahe": False}},
    "strain": {"gradient": {"method": "plane_fit", "fit_radius_nodes": 2},
               "calibration": {"mm_per_px": 0.1, "bead_diameter_mm": 2.0},
               "shear_zone": {"levels": [0.3, 0.5]}},
    "synth": {"n_frames": 2, "image": {"width_px": 64, "height_px": 64, "bit_depth": 8, "seed": 3},
              "field": {"kind": "uniform", "u0_px": 0.5}},
}
SCENES = {
    "bounce": {"particles": {"positions_m": [[0, 0, 0.005]], "radius_m": [0.001]},
               "walls": [{"type": "plane", "point_m": [0, 0, 0], "normal": [0, 0, 1]}],
               "threads": 1, "time": {"steps": 100}, "output": {"series_every": 10}},
    "direct_shear": {"scene": "direct_shear", "box": {"length_m": 0.016, "width_m": 0.016, "depth_m": 0.012},
                     "sample": {"beads_per_chain": 4}, "shear": {"normal_stress_Pa": 30000, "target_strain": 0.1}},
}


def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def leaves(j, prefix=()):
    """Paths of the leaf values (numbers, strings, bools, whole arrays)."""
    if isinstance(j, dict):
        for k, v in j.items():
            yield from leaves(v, prefix + (k,))
    else:
        yield prefix


def put(j, path, value):
    j = copy.deepcopy(j)
    node = j
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return j


def text_mutations(base, deep=False):
    """Damaged JSON text: each a (name, text); deep adds two deeply nested ones."""
    t = json.dumps(base, indent=2)
    nested = [("deep_nesting", "[" * 20000 + "]" * 20000), ("deep_nesting_unclosed", '{"a":' * 5000)]
    return (nested if deep else []) + [
        ("truncated_half", t[: len(t) // 2]),
        ("truncated_one_char", t[:1]),
        ("empty_file", ""),
        ("trailing_comma", t[:-2] + ",\n}"),
        ("single_quotes", t.replace('"', "'")),
        ("unbalanced_braces", t + "}"),
        ("top_level_array", "[" + t + "]"),
        ("top_level_number", "42"),
        ("top_level_null", "null"),
        ("utf8_bom", "\ufeff" + t),
        ("invalid_utf8", b'{"\xff\xfe": 1, ' + t[1:].encode()),
        ("nan_literal", t.replace("{", '{"x": NaN,', 1)),
    ]


def get(j, path):
    for k in path:
        j = j[k]
    return j


def beyond_double(base):
    """1e999 (no double holds it; JSON allows it) at the first numeric leaf."""
    path = next(p for p in leaves(base) if type(get(base, p)) in (int, float))
    text = json.dumps(put(base, path, 424242.5)).replace("424242.5", "1e999")
    return ("beyond_double__" + "_".join(path), text)


def value_mutations(base, count):
    """Wrong values at leaves chosen by the seeded generator."""
    paths = list(leaves(base))
    kinds = [
        ("string_for_value", "abc"),
        ("null", None),
        ("bool", True),
        ("object", {"k": 1}),
        ("array", [1, 2, 3]),
        ("empty_array", []),
        ("huge", 1e300),
        ("huge_negative", -1e300),
        ("int64_max", 9223372036854775807),
        ("beyond_int64", 18446744073709551616),
        ("nan_string", "nan"),
        ("inf_string", "inf"),
        ("negative", -7),
        ("zero", 0),
        ("fraction", 0.37),
        ("long_string", "x" * 10000),
    ]
    out = []
    for n in range(count):
        path = paths[n % len(paths)]
        kind, value = kinds[rng.randrange(len(kinds))]
        out.append(("%s__%s" % (kind, "_".join(path)), json.dumps(put(base, path, value), indent=1)))
    out.append(beyond_double(base))
    out.append(("unknown_top_level_key", json.dumps(dict(base, no_such_key=1))))
    first = next(k for k, v in base.items() if isinstance(v, dict)) if any(isinstance(v, dict) for v in base.values()) else None
    if first:
        nested = copy.deepcopy(base)
        nested[first]["no_such_nested_key"] = [1]
        out.append(("unknown_nested_key", json.dumps(nested)))
    return out


def configs():
    for module, base in BASES.items():
        for name, text in text_mutations(base, deep=module == "piv") + value_mutations(base, 10):
            write(os.path.join(OUT, "configs", module, name + ".json"), text)


def scenes():
    for scene, base in SCENES.items():
        muts = text_mutations(base)[:6] + value_mutations(base, 10)
        for name, text in muts:
            write(os.path.join(OUT, "scenes", scene + "__" + name + ".json"), text)
    # Beads and walls that cannot be: a bead in a wall, a bead with no
    # radius, links to beads that do not exist.
    b = SCENES["bounce"]
    write(os.path.join(OUT, "scenes", "bounce__bead_inside_the_wall.json"),
          json.dumps(put(b, ("particles", "positions_m"), [[0, 0, -0.0005]])))
    write(os.path.join(OUT, "scenes", "bounce__more_positions_than_radii.json"),
          json.dumps(put(b, ("particles", "positions_m"), [[0, 0, 0.005], [0, 0, 0.01]])))
    write(os.path.join(OUT, "scenes", "bounce__position_of_two_coordinates.json"),
          json.dumps(put(b, ("particles", "positions_m"), [[0, 0.005]])))
    write(os.path.join(OUT, "scenes", "bounce__wall_of_unknown_type.json"),
          json.dumps(put(b, ("walls",), [{"type": "sphere", "point_m": [0, 0, 0], "normal": [0, 0, 1]}])))
    write(os.path.join(OUT, "scenes", "bounce__zero_normal.json"),
          json.dumps(put(b, ("walls",), [{"type": "plane", "point_m": [0, 0, 0], "normal": [0, 0, 0]}])))
    # More beads than any machine holds: refused with the estimate, at once.
    write(os.path.join(OUT, "scenes", "direct_shear__chains_beyond_memory.json"),
          json.dumps(put(SCENES["direct_shear"], ("sample", "chains"), 100000000)))
    write(os.path.join(OUT, "scenes", "bounce__chain_of_missing_beads.json"),
          json.dumps(put(b, ("chains",), {"lists": [[0, 5, 9]]})))


def fields():
    rows = ["x,y,u,v,valid"]
    for y in range(0, 80, 16):
        for x in range(0, 80, 16):
            rows.append("%d,%d,%.3f,%.3f,1" % (x, y, 0.01 * y, 0.0))
    good = "\n".join(rows) + "\n"
    cases = {
        "good": good,  # also the input of the strain configs
        "truncated_half": good[: len(good) // 2],
        "header_only": rows[0] + "\n",
        "empty_file": "",
        "missing_column_v": "\n".join(r.rsplit(",", 2)[0] for r in rows) + "\n",
        "not_a_number": good.replace("0.160", "abc", 1),
        "nan_everywhere": "\n".join([rows[0]] + [",".join(r.split(",")[:2] + ["nan", "nan", "0"])
                                                  for r in rows[1:]]) + "\n",
        "inf_coordinate": good.replace("64,64", "inf,64", 1),
        "duplicate_node": good + rows[1] + "\n",
        "irregular_grid": good.replace("\n16,0,", "\n17,0,", 1),
        "one_node": rows[0] + "\n" + rows[1] + "\n",
        "extra_cells": good.replace("0,0,0.000,0.000,1", "0,0,0.000,0.000,1,7", 1),
        "huge_values": good.replace("0.160", "1e300"),
        "binary_garbage": bytes(rng.randrange(256) for _ in range(300)).decode("latin-1"),
        "crlf_line_ends": good.replace("\n", "\r\n"),
    }
    for name, text in cases.items():
        write(os.path.join(OUT, "fields", name + ".csv"), text.encode("latin-1"))


# ---- images, written byte by byte (no imaging library needed) ----

def png(width, height, pixels, bit_depth=8, colour=0, declared=None):
    """A PNG; pixels is a flat list of samples (width * height * channels)."""
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[colour]
    w, h = declared or (width, height)
    raw = bytearray()
    step = width * channels
    for r in range(height):
        raw.append(0)
        row = pixels[r * step:(r + 1) * step]
        if bit_depth == 16:
            for s in row:
                raw += struct.pack(">H", s)
        else:
            raw += bytes(row)

    def chunk(kind, data):
        c = struct.pack(">I", len(data)) + kind + data
        return c + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, bit_depth, colour, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(bytes(raw))) + chunk(b"IEND", b""))


def tiff(width, height, samples, bits=8, fmt=1):
    """A little-endian, uncompressed, one-strip grey TIFF. fmt: 1 uint, 3 float."""
    if fmt == 3:
        data = b"".join(struct.pack("<f", s) for s in samples)
    elif bits == 16:
        data = b"".join(struct.pack("<H", s) for s in samples)
    else:
        data = bytes(samples)
    entries = [(256, 3, 1, width), (257, 3, 1, height), (258, 3, 1, bits), (259, 3, 1, 1), (262, 3, 1, 1),
               (273, 4, 1, 0), (277, 3, 1, 1), (278, 3, 1, height), (279, 4, 1, len(data)), (339, 3, 1, fmt)]
    ifd_offset = 8
    data_offset = ifd_offset + 2 + 12 * len(entries) + 4
    ifd = struct.pack("<H", len(entries))
    for tag, typ, count, value in entries:
        if tag == 273:
            value = data_offset
        ifd += struct.pack("<HHI", tag, typ, count) + (struct.pack("<HH", value, 0) if typ == 3 else
                                                        struct.pack("<I", value))
    return b"II*\x00" + struct.pack("<I", ifd_offset) + ifd + struct.pack("<I", 0) + data


def noise(n, top=255):
    return [rng.randrange(top + 1) for _ in range(n)]


def images():
    d = os.path.join(OUT, "images")
    good = png(64, 64, noise(64 * 64))
    good16 = png(64, 64, noise(64 * 64, 65535), 16)
    good_tif = tiff(64, 64, noise(64 * 64))
    cases = {
        "good_64x64.png": good,
        "good_64x64_16bit.png": good16,
        "good_64x64.tif": good_tif,
        "truncated_half.png": good[: len(good) // 2],
        "truncated_after_header.png": good[:33],
        "signature_only.png": good[:8],
        "truncated_half.tif": good_tif[: len(good_tif) // 2],
        "truncated_header.tif": good_tif[:6],
        "zero_bytes.png": b"",
        "zero_bytes.tif": b"",
        "random_bytes.png": bytes(rng.randrange(256) for _ in range(2000)),
        "text_named_png.png": b"this is not an image\n",
        "png_named_tif.tif": good,
        "zero_width.png": png(0, 0, [], declared=(0, 64)),
        "one_by_one.png": png(1, 1, [128]),
        "one_by_one.tif": tiff(1, 1, [128]),
        "smaller_than_a_window_8x8.png": png(8, 8, noise(64)),
        "huge_declared_size.png": png(4, 4, noise(16), declared=(100000, 100000)),
        "grey_alpha.png": png(64, 64, noise(64 * 64 * 2), colour=4),
        "rgba.png": png(64, 64, noise(64 * 64 * 4), colour=6),
        "float_zero_to_one.tif": tiff(64, 64, [s / 255.0 for s in noise(64 * 64)], 32, 3),
        "float_above_one.tif": tiff(64, 64, [s * 1.0 for s in noise(64 * 64)], 32, 3),
        "float_with_nan.tif": tiff(64, 64, [float("nan")] + [s / 255.0 for s in noise(64 * 64 - 1)], 32, 3),
        "float_negative.tif": tiff(64, 64, [-0.5] + [s / 255.0 for s in noise(64 * 64 - 1)], 32, 3),
        "constant_black.png": png(64, 64, [0] * (64 * 64)),
        "constant_white_16bit.png": png(64, 64, [65535] * (64 * 64), 16),
    }
    for name, data in cases.items():
        write(os.path.join(d, name), data)

    s = os.path.join(OUT, "sequences")
    for k in range(3):
        write(os.path.join(s, "mixed_bit_depth", "frame_%03d.png" % k),
              png(64, 64, noise(64 * 64, 65535), 16) if k == 2 else png(64, 64, noise(64 * 64)))
        write(os.path.join(s, "mixed_size", "frame_%03d.png" % k),
              png(48 if k == 1 else 64, 64, noise((48 if k == 1 else 64) * 64)))
        write(os.path.join(s, "mixed_grey_and_rgb", "frame_%03d.png" % k),
              png(64, 64, noise(64 * 64 * 3), colour=2) if k == 1 else png(64, 64, noise(64 * 64)))
        write(os.path.join(s, "mixed_png_and_float_tiff", "frame_%03d.%s" % (k, "tif" if k == 1 else "png")),
              tiff(64, 64, [v / 255.0 for v in noise(64 * 64)], 32, 3) if k == 1 else png(64, 64, noise(64 * 64)))
        write(os.path.join(s, "truncated_last_frame", "frame_%03d.png" % k), good[:100] if k == 2 else good)
    write(os.path.join(s, "one_frame", "frame_000.png"), good)
    write(os.path.join(s, "no_images", "notes.txt"), "frames go here\n")


def main():
    if os.path.isdir(OUT):
        shutil.rmtree(OUT)
    configs()
    scenes()
    fields()
    images()
    n = sum(len(files) for _, _, files in os.walk(OUT))
    print("wrote %d files under %s" % (n, OUT))


if __name__ == "__main__":
    main()
