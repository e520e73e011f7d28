"""Writer and reader of the .exot weights format (weights_format/FORMAT.md), standard library only."""
import struct
import zlib

MAGIC = b"EXOTWTS\0"
VERSION = 1
HEADER_SIZE = 128
ENTRY_SIZE = 128
NAME_BYTES = 80
ALIGN = 64
DTYPES = {"float32": (0, 4), "int64": (1, 8), "bfloat16": (2, 2)}
DTYPE_NAMES = {code: name for name, (code, _) in DTYPES.items()}


def _pad(n):
    return (ALIGN - n % ALIGN) % ALIGN


def config_text(items):
    lines = ["# EXOT model config (weights_format/FORMAT.md)"]
    for k, v in items:
        lines.append("%s = %s" % (k, v))
    return ("\n".join(lines) + "\n").encode("utf-8")


def write_exot(path, config_items, tensors, progress=None):
    """tensors: list of (name, dtype_name, shape tuple, raw bytes) in file order."""
    cfg = config_text(config_items)
    n = len(tensors)
    cfg_off = HEADER_SIZE
    tab_off = cfg_off + len(cfg) + _pad(cfg_off + len(cfg))
    data_off = tab_off + n * ENTRY_SIZE
    data_off += _pad(data_off)
    table = bytearray()
    offsets = []
    pos = 0
    for name, dtype, shape, raw in tensors:
        code, size = DTYPES[dtype]
        nb = 1
        for d in shape:
            nb *= d
        nb *= size
        if nb != len(raw):
            raise ValueError("%s: %d bytes for shape %s" % (name, len(raw), shape))
        enc = name.encode("utf-8")
        if not 0 < len(enc) < NAME_BYTES:
            raise ValueError("tensor name too long for the format: %s" % name)
        if len(shape) > 4:
            raise ValueError("%s: rank %d > 4" % (name, len(shape)))
        dims = list(shape) + [0] * (4 - len(shape))
        table += enc + b"\0" * (NAME_BYTES - len(enc))
        table += struct.pack("<II4IQQII", code, len(shape), *dims, pos, nb, zlib.crc32(raw), 0)
        offsets.append(pos)
        pos += nb + _pad(nb)
    data_size = pos
    file_size = data_off + data_size
    header = MAGIC + struct.pack("<IIQQQQQQQII", VERSION, HEADER_SIZE, file_size, cfg_off, len(cfg),
                                 tab_off, n, data_off, data_size, zlib.crc32(cfg), zlib.crc32(bytes(table)))
    header += b"\0" * (HEADER_SIZE - len(header))
    with open(path, "wb") as f:
        f.write(header)
        f.write(cfg)
        f.write(b"\0" * (tab_off - cfg_off - len(cfg)))
        f.write(table)
        f.write(b"\0" * (data_off - tab_off - len(table)))
        for i, (_, _, _, raw) in enumerate(tensors):
            f.write(raw)
            f.write(b"\0" * _pad(len(raw)))
            if progress:
                progress(i + 1, n)
    return file_size


def read_exot(path):
    """Returns (config dict of strings, list of (name, dtype_name, shape, raw bytes)); light checks only."""
    with open(path, "rb") as f:
        blob = f.read()
    if blob[:8] != MAGIC:
        raise ValueError("%s: bad magic" % path)
    (version, hsize, fsize, cfg_off, cfg_size, tab_off, n, data_off, data_size, _, _) = \
        struct.unpack_from("<IIQQQQQQQII", blob, 8)
    if version != VERSION or fsize != len(blob):
        raise ValueError("%s: bad version or size" % path)
    cfg = {}
    for line in blob[cfg_off:cfg_off + cfg_size].decode("utf-8").splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            k, v = line.split("=", 1)
            cfg[k.strip()] = v.strip()
    tensors = []
    for i in range(n):
        e = tab_off + i * ENTRY_SIZE
        name = blob[e:e + NAME_BYTES].split(b"\0", 1)[0].decode("utf-8")
        code, ndim, d0, d1, d2, d3, off, nb, crc, _ = struct.unpack_from("<II4IQQII", blob, e + NAME_BYTES)
        shape = tuple([d0, d1, d2, d3][:ndim])
        raw = blob[data_off + off:data_off + off + nb]
        if zlib.crc32(raw) != crc:
            raise ValueError("%s: checksum mismatch in %s" % (path, name))
        tensors.append((name, DTYPE_NAMES[code], shape, raw))
    return cfg, tensors
