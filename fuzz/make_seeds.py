#!/usr/bin/env python3
"""Writes the seed inputs of every fuzz target into fuzz/seeds/NAME/ from tests/data and the
goldens, in the input layout each target's header comment gives. Run once per new target or
golden; the fuzzers grow fuzz/corpus/NAME/ from these (scripts/fuzz.sh)."""
import os
import random
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "tests", "data")
OUT = os.path.join(ROOT, "fuzz", "seeds")
BLOB_HEADER = 20

# The order of fuzz/fuzz_support.cpp's kGoldenFiles, per codec.
PGA_GOLDENS = ["pga_v8", "pga_v8_modelled", "pga_v8_raw_sections", "pga_v8_zstd_sections"]


def varint(data, pos):
    value, shift = 0, 0
    while True:
        b = data[pos]
        pos += 1
        value |= (b & 0x7F) << shift
        if not b & 0x80:
            return value, pos
        shift += 7


def unpack(name):
    """The pack layout of tests/codec/golden_test.cpp: header, blocks, models."""
    data = open(os.path.join(DATA, "golden", name + ".bin"), "rb").read()
    n, pos = varint(data, 0)
    header, pos = data[pos:pos + n], pos + n
    count, pos = varint(data, pos)
    blocks = []
    for _ in range(count):
        n, pos = varint(data, pos)
        pos += n  # stream name
        _, pos = varint(data, pos)
        _, pos = varint(data, pos)
        n, pos = varint(data, pos)
        blocks.append(data[pos:pos + n])
        pos += n
    models = []
    if pos < len(data):
        count, pos = varint(data, pos)
        for _ in range(count):
            n, pos = varint(data, pos)
            pos += n
            n, pos = varint(data, pos)
            models.append(data[pos:pos + n])
            pos += n
    return header, blocks, models


def write(target, name, data):
    os.makedirs(os.path.join(OUT, target), exist_ok=True)
    with open(os.path.join(OUT, target, name), "wb") as f:
        f.write(data)


def short_bvh(text, frames):
    """The hierarchy and the first `frames` frames."""
    head, _, motion = text.partition(b"MOTION")
    lines = motion.splitlines(keepends=True)
    body = [l for l in lines if l.strip()]
    out = [b"\n"]
    rows = [l for l in body if not (l.lstrip().startswith(b"Frames") or
                                    l.lstrip().startswith(b"Frame Time"))]
    time = [l for l in body if l.lstrip().startswith(b"Frame Time")]
    out.append(b"Frames: %d\n" % min(frames, len(rows)))
    out += time[:1]
    out += rows[:frames]
    return head + b"MOTION" + b"".join(out)


def main():
    for folder in (DATA, os.path.join(DATA, "fixtures")):
        for f in sorted(os.listdir(folder)):
            if f.endswith(".bvh"):
                text = open(os.path.join(folder, f), "rb").read()
                write("bvh_fuzz", f, short_bvh(text, 3))
    # A skeleton of two joints, so that whole files fit the runs' length limit.
    write("bvh_fuzz", "tiny.bvh", b"""HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT knee
  {
    OFFSET 0 -10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -10 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 90 0 0 0 0 10 -5 2.5
1 90.5 0 1 0 0 12 -4 2
""")
    asf = open(os.path.join(DATA, "fixtures", "hdm05_dg.asf"), "rb").read()
    write("asf_fuzz", "hdm05_dg.asf", asf)
    test = open(os.path.join(ROOT, "tests", "io", "asf_amc_reader_test.cpp"), "rb").read()
    small = re.search(rb'kSmallAsf = R"\((.*?)\)";', test, re.S)
    if small:
        write("asf_fuzz", "small.asf", small.group(1))
    amc = open(os.path.join(DATA, "fixtures", "hdm05_dg_06-03_03_120.amc"), "rb").read()
    frames = re.split(rb"\n(?=\d+\s*\n)", amc)
    write("amc_fuzz", "hdm05_3_frames.amc", b"\n".join(frames[:4]) + b"\n")

    for i, name in enumerate(PGA_GOLDENS):
        header, blocks, models = unpack(name)
        write("pga_header_fuzz", name, bytes([i]) + header[BLOB_HEADER:])
        for j, block in enumerate(blocks[:3]):
            write("pga_block_fuzz", "%s_%d" % (name, j), bytes([i, j]) + block[BLOB_HEADER:])
    with_models = [n for n in PGA_GOLDENS if unpack(n)[2]]
    for i, name in enumerate(with_models):
        for j, model in enumerate(unpack(name)[2]):
            write("pga_model_fuzz", "%s_%d" % (name, j), bytes([i, j]) + model[BLOB_HEADER:])
    header, blocks, _ = unpack("reference_v2")
    write("reference_fuzz", "header", bytes([0]) + header[BLOB_HEADER:])
    for j, block in enumerate(blocks):
        write("reference_fuzz", "block_%d" % j, bytes([1 + j]) + block[BLOB_HEADER:])

    header, blocks, models = unpack("pga_v8")
    write("blob_fuzz", "pga_v8_header", header)
    write("blob_fuzz", "pga_v8_block", blocks[0])
    write("blob_fuzz", "pga_v8_model", models[0])
    write("blob_fuzz", "reference_v2_header", unpack("reference_v2")[0])

    for name, target in (("frames", b"/clips/02_01/frames?from=0&to=24&format=json"),
                         ("escaped", b"/clips/cmu%2F02_01/frames?from=5&to=&values=positions&format=npy"),
                         ("repeated", b"/clips?name=cmu%2F*&limit=2&limit=3&x"),
                         ("reversed", b"/search?like=a+b&from=9&to=3#frag")):
        frames = {"frames": 0x64, "escaped": 0x10, "repeated": 0x01, "reversed": 0xFF}[name]
        write("request_params_fuzz", name, bytes([frames]) + target)

    # api_fuzz: method byte (0 GET, 1 HEAD, 2 PUT, 3 DELETE), target, If-None-Match, body.
    for name, method, target, etag, body in (
            ("health", 0, b"/health", b"", b""),
            ("metrics", 0, b"/metrics", b"", b""),
            ("clips", 0, b"/clips?sort=name&limit=5", b"", b""),
            ("clip", 0, b"/clips/1", b"", b""),
            ("frames_json", 0, b"/clips/02_01/frames?from=0&to=24&format=json", b"", b""),
            ("frames_streamed", 0, b"/clips/default%2F02_01/frames?from=100&to=344&format=csv",
             b"", b""),
            ("frames_head", 1, b"/clips/2/frames?format=bvh", b"", b""),
            ("positions", 0, b"/clips/1/frames?from=5&to=10&values=positions&format=npy", b"", b""),
            ("etag", 0, b"/clips/2/frames?from=0&to=8", b'W/"1-0-8"', b""),
            ("report", 0, b"/report", b"", b""),
            ("search", 0, b"/search?like=02_01&from=0&to=120&limit=3", b"", b""),
            ("model", 0, b"/models/1", b"", b""),
            ("page", 0, b"/ui/clips/1", b"", b""),
            ("put", 2, b"/clips/uploaded", b"", b"HIERARCHY\nROOT Hips\n"),
            ("delete", 3, b"/clips/1", b"", b"")):
        write("api_fuzz", name, bytes([method]) + target + b"\n" + etag + b"\n" + body)

    rng = random.Random(18)
    for n in (16, 64, 256, 1024):
        write("round_trip_fuzz", "random_%d" % n, bytes(rng.randrange(256) for _ in range(n)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
