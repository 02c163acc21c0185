"""Reads an 8-bit RGB or RGBA PNG into rows of (r, g, b) tuples with the standard library
only, so the shell tests can check pictures without a third-party module."""
import struct
import zlib


def rows(path, alpha=False):
    """With alpha, each pixel is (r, g, b, a), a 255 in an RGB PNG."""
    data, pos, idat = open(path, 'rb').read(), 8, b''
    while pos < len(data):
        n, kind = struct.unpack('>I4s', data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b'IHDR':
            w, h, depth, colour = struct.unpack('>IIBB', body[:10])
            assert depth == 8 and colour in (2, 6), f"{path}: not an 8-bit RGB(A) PNG"
            bpp = 3 if colour == 2 else 4
        if kind == b'IDAT':
            idat += body
        pos += 12 + n
    raw, out, prev = zlib.decompress(idat), [], bytearray(bpp * w)
    for y in range(h):
        start = y * (bpp * w + 1)
        f, line = raw[start], bytearray(raw[start + 1:start + 1 + bpp * w])
        for i in range(len(line)):  # undo the scanline filter (PNG spec, section 9)
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            paeth = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            line[i] = (line[i] + [0, a, b, (a + b) // 2, paeth][f]) & 255
        if alpha:
            out.append([tuple(line[x * bpp:x * bpp + 4]) if bpp == 4 else tuple(line[x * 3:x * 3 + 3]) + (255,)
                        for x in range(w)])
        else:
            out.append([tuple(line[x * bpp:x * bpp + 3]) for x in range(w)])
        prev = line
    return out
