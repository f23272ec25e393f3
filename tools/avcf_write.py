#!/usr/bin/python3
"""Writes a .avcf camera-frame file (src/avc/rec/formats.hpp) from raw GRAY8 frames on stdin.

Used by tools/video_to_avcf.sh:  ffmpeg ... -f rawvideo -pix_fmt gray - | avcf_write.py ...
Each frame is width*height bytes, rows top to bottom; frame i gets t_ns = t0_ns + i * period.
Memory is one frame. A partial last frame on stdin is dropped (and reported).
"""
import argparse
import struct
import sys

MAGIC = b"AVCFRM\r\n"
VERSION = 1
HEADER_BYTES = 32
GRAY8 = 1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, required=True)
    ap.add_argument("--height", type=int, required=True)
    ap.add_argument("--period-ns", type=int, required=True, help="frame period (ns), e.g. 40000000 at 25 fps")
    ap.add_argument("--t0-ns", type=int, default=0, help="time of the first frame (ns)")
    ap.add_argument("--max-frames", type=int, default=0, help="stop after this many frames (0: all)")
    ap.add_argument("out", help="output .avcf file")
    a = ap.parse_args()
    if not (0 < a.width <= 65535 and 0 < a.height <= 65535):
        print(f"avcf_write: frame size {a.width}x{a.height} out of range (1..65535)", file=sys.stderr)
        return 2
    if a.period_ns <= 0:
        print(f"avcf_write: --period-ns must be > 0 (got {a.period_ns})", file=sys.stderr)
        return 2
    n = a.width * a.height
    period_us = min(round(a.period_ns / 1000), 0xFFFFFFFF)
    src = sys.stdin.buffer
    count = 0
    with open(a.out, "wb") as f:
        f.write(MAGIC + struct.pack("<HHHHIIQ", VERSION, HEADER_BYTES, a.width, a.height, GRAY8, period_us, 0))
        while a.max_frames <= 0 or count < a.max_frames:
            buf = src.read(n)
            if not buf:
                break
            if len(buf) < n:
                print(f"avcf_write: dropped a partial last frame ({len(buf)} of {n} bytes)", file=sys.stderr)
                break
            f.write(struct.pack("<QII", a.t0_ns + count * a.period_ns, count, n))
            f.write(buf)
            count += 1
    print(f"avcf_write: {a.out}: {count} frames {a.width}x{a.height}, period {a.period_ns} ns", file=sys.stderr)
    return 0 if count > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
