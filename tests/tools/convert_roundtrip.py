#!/usr/bin/python3
"""Converter tests: bit-exact round trip of the seed-1 checkpoint, and refusals.

    convert_roundtrip.py SOURCE_DIR TESTDATA_DIR
"""
import os
import subprocess
import sys

src, testdata = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(src, "tools"))
import torch  # noqa: E402
import exot_format  # noqa: E402
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_tally import Tally, require_inputs  # noqa: E402

require_inputs([os.path.join(testdata, "seed1.pth.tar")], "shared fixtures not found, no seed-1 checkpoint")

tally = Tally()
check = tally.check


# 1. Every tensor of the converted file equals the checkpoint's, bit for bit, in order.
sd = torch.load(os.path.join(testdata, "seed1.pth.tar"), map_location="cpu")["net"]
cfg, tensors = exot_format.read_exot(os.path.join(testdata, "seed1.exot"))
check([t[0] for t in tensors] == list(sd.keys()), "tensor names and order")
bad = [name for (name, dtype, shape, raw) in tensors
       if tuple(sd[name].shape) != shape or sd[name].contiguous().numpy().tobytes() != raw
       or str(sd[name].dtype) != "torch." + dtype]
check(not bad, "bit-exact tensors (differ: %s)" % bad[:5])
check(cfg["hidden_dim"] == "256" and cfg["backbone_layers"] == "3,4,6" and cfg["ood_classes"] == "53",
      "inferred config %s" % cfg)

conv = [sys.executable, os.path.join(src, "tools", "convert_weights.py")]
tiny = torch.load(os.path.join(testdata, "tiny.pth.tar"), map_location="cpu")["net"]


def convert(sd_mod, name, *extra):
    path = os.path.join(testdata, name + ".pth.tar")
    torch.save({"net": sd_mod}, path)
    r = subprocess.run(conv + [path, "-o", os.path.join(testdata, name + ".exot"), "--num-heads", "4"] + list(extra),
                       capture_output=True, text=True)
    return r.returncode, r.stderr


# 2. Missing tensors and wrong shapes are listed, nothing is written.
m = dict(tiny)
del m["transformer.encoder.layers.0.linear1.bias"]
rc, err = convert(m, "missing")
check(rc != 0 and "missing tensor transformer.encoder.layers.0.linear1.bias" in err, "missing tensor refused: " + err)
check(not os.path.exists(os.path.join(testdata, "missing.exot")), "nothing written for a refused checkpoint")
m = dict(tiny)
m["cls_head.layers.1.weight"] = torch.zeros(7, 32)
rc, err = convert(m, "badshape")
check(rc != 0 and "cls_head.layers.1.weight has shape [7, 32], expected [32, 32]" in err, "bad shape refused: " + err)
m = dict(tiny)
m["extra.weight"] = torch.zeros(3)
rc, err = convert(m, "extra")
check(rc != 0 and "unexpected tensor extra.weight" in err, "unexpected tensor refused: " + err)
m = dict(tiny)
m["bottleneck.bias"] = m["bottleneck.bias"].clone()
m["bottleneck.bias"][0] = float("nan")
rc, err = convert(m, "nan")
check(rc != 0 and "non-finite" in err and "bottleneck.bias" in err, "NaN refused: " + err)

# 3. A STARK-ST checkpoint (no OOD head) converts, with ood_head = 0.
m = {k: v for k, v in tiny.items() if not k.startswith("odin_cls.")}
rc, err = convert(m, "stark")
check(rc == 0, "STARK-ST checkpoint converts: " + err)
if rc == 0:
    cfg, _ = exot_format.read_exot(os.path.join(testdata, "stark.exot"))
    check(cfg["ood_head"] == "0" and "without exit-awareness" in err, "STARK-ST: ood_head = 0 and a note")

# 4. Not a checkpoint at all.
junk = os.path.join(testdata, "junk.pth.tar")
with open(junk, "wb") as f:
    f.write(b"not a checkpoint")
r = subprocess.run(conv + [junk, "-o", os.path.join(testdata, "junk.exot")], capture_output=True, text=True)
check(r.returncode != 0 and "cannot read checkpoint" in r.stderr, "junk refused: " + r.stderr)

tally.finish()
