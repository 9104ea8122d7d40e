#!/usr/bin/env bash
# Pixel statistics of a PNG, for the picture and replay tests (Python 3 standard library only: the
# PNG is decoded with zlib here). Usage:
#   render_pngstat.sh FILE.png [--region X0 Y0 X1 Y1] [TOLERANCE] '#rrggbb' ...
# prints "size W H", then for each colour "colour #rrggbb count N cx CX cy CY": how many pixels (in
# the region, default the whole image) are within TOLERANCE (default 4) of it in every channel, and
# their centroid (-1 -1 when none); last "dominant #rrggbb count N distinct D": the region's most
# frequent colour and how many different colours it has (a blank picture has one).
# Exit status 2 when the file is not a PNG this decoder reads (8-bit grey, RGB, RGBA or palette).
set -u
exec python3 - "$@" <<'PY'
import struct, sys, zlib

def read_png(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit("not a PNG: " + path)
    pos, idat, plte = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
        elif kind == b"PLTE":
            plte = [tuple(body[i:i + 3]) for i in range(0, len(body), 3)]
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
        pos += 12 + n
    if depth != 8 or interlace != 0 or ctype not in (0, 2, 3, 6):
        print("unsupported PNG (bit depth %d, colour type %d, interlace %d)" % (depth, ctype, interlace))
        sys.exit(2)
    bpp = {0: 1, 2: 3, 3: 1, 6: 4}[ctype]
    raw = zlib.decompress(idat)
    stride = w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if f == 1:
            for i in range(bpp, stride): line[i] = (line[i] + line[i - bpp]) & 255
        elif f == 2:
            for i in range(stride): line[i] = (line[i] + prev[i]) & 255
        elif f == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif f == 4:
            for i in range(stride):
                a = line[i - bpp] if i >= bpp else 0
                b = prev[i]
                c = prev[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pr = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pr) & 255
        rows.append(line)
        prev = line
    def pixels():
        for y, line in enumerate(rows):
            for x in range(w):
                if ctype == 3:
                    yield x, y, plte[line[x]]
                elif ctype == 0:
                    v = line[x]; yield x, y, (v, v, v)
                else:
                    o = x * bpp; yield x, y, (line[o], line[o + 1], line[o + 2])
    return w, h, pixels

args = sys.argv[1:]
path = args.pop(0)
tol = 4
region = None
if args and args[0] == "--region":
    region = [int(v) for v in args[1:5]]
    args = args[5:]
if args and not args[0].startswith("#"):
    tol = int(args.pop(0))
targets = [tuple(int(c[i:i + 2], 16) for i in (1, 3, 5)) for c in args]
w, h, pixels = read_png(path)
print("size %d %d" % (w, h))
stats = [[0, 0, 0] for _ in targets]
cache = {}
frequency = {}
for x, y, rgb in pixels():
    if region and not (region[0] <= x < region[2] and region[1] <= y < region[3]):
        continue
    frequency[rgb] = frequency.get(rgb, 0) + 1
    hit = cache.get(rgb)
    if hit is None:
        hit = [k for k, t in enumerate(targets) if all(abs(rgb[i] - t[i]) <= tol for i in range(3))]
        cache[rgb] = hit
    for k in hit:
        s = stats[k]; s[0] += 1; s[1] += x; s[2] += y
for c, s in zip(args, stats):
    if s[0]:
        print("colour %s count %d cx %.1f cy %.1f" % (c, s[0], s[1] / s[0], s[2] / s[0]))
    else:
        print("colour %s count 0 cx -1 cy -1" % c)
top = max(frequency, key=frequency.get) if frequency else (0, 0, 0)
print("dominant #%02x%02x%02x count %d distinct %d" % (top + (frequency.get(top, 0), len(frequency))))
PY
