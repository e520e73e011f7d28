#!/usr/bin/python3
"""Write an EXOT-ST checkpoint with seeded random weights, in the official layout.

    /usr/bin/python3 tools/make_seeded_checkpoint.py --seed 7 -o seeded.pth.tar [--set key=value ...]

The result is torch.save({'net': state_dict}) with the upstream tensor names and shapes, so
it goes through tools/convert_weights.py like a published checkpoint. Seeded weights exercise
the whole pipeline and measure speed; they do not track anything. `--set` changes the
architecture (e.g. --set backbone_layers=1,1,1 --set hidden_dim=64) for smaller test models.

Initialisation keeps activations of order one through the network: He-normal weights for
layers followed by a ReLU, variance-preserving ones otherwise, a small last batch norm in each
residual branch so the residual stream grows slowly, and near-identity normalisation layers.
"""
import argparse
import math
import os
import sys
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import exot_arch  # noqa: E402


def parse_set(items, cfg):
    for item in items:
        if "=" not in item:
            raise SystemExit("make_seeded_checkpoint: --set expects key=value, got %r" % item)
        k, v = item.split("=", 1)
        if k not in cfg:
            raise SystemExit("make_seeded_checkpoint: unknown config key %r" % k)
        old = cfg[k]
        if isinstance(old, list):
            cfg[k] = [type(old[0])(x) for x in v.split(",")]
        else:
            cfg[k] = type(old)(v)
    return cfg


def make_tensor(torch, name, shape, dtype, seed):
    g = torch.Generator()
    g.manual_seed((seed * 7919 + zlib.crc32(name.encode())) & 0x7FFFFFFFFFFF)
    if dtype == "int64":
        return torch.zeros(shape, dtype=torch.int64)
    leaf = name.rsplit(".", 1)[1]
    if leaf == "running_mean":
        return torch.randn(shape, generator=g) * 0.05
    if leaf == "running_var":
        return torch.rand(shape, generator=g) * 0.5 + 0.75
    is_norm = (".bn" in name or "downsample.1" in name or ".norm" in name or "reduceNet.2" in name
               or "reduceNet.5" in name or "g.1." in name or (name.startswith("box_head") and ".1." in name))
    if is_norm and leaf == "weight":
        lo, hi = (0.1, 0.3) if name.endswith("bn3.weight") else (0.9, 1.1)
        return torch.rand(shape, generator=g) * (hi - lo) + lo
    if len(shape) == 1:
        return torch.randn(shape, generator=g) * 0.02
    fan_in = 1
    for s in shape[1:]:
        fan_in *= s
    relu_after = not (name.startswith("odin_cls.h") or name.startswith("odin_cls.g") or "conv5" in name
                      or "linear2" in name or "out_proj" in name or "in_proj" in name or name == "bottleneck.weight"
                      or name.startswith("cls_head.layers.%d" % 2) or name == "query_embed.weight")
    std = (math.sqrt(2.0) if relu_after else 1.0) / math.sqrt(fan_in)
    if name == "query_embed.weight":
        std = 1.0
    return torch.randn(shape, generator=g) * std


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="change an architecture key")
    args = ap.parse_args()
    try:
        import torch
    except ImportError:
        raise SystemExit("make_seeded_checkpoint: needs PyTorch (apt-get install python3-torch; run /usr/bin/python3)")
    cfg = parse_set(args.set, dict(exot_arch.DEFAULT_CONFIG))
    sd = {}
    for name, shape, dtype in exot_arch.expected_params(cfg):
        sd[name] = make_tensor(torch, name, shape, dtype, args.seed).contiguous()
    torch.save({"net": sd}, args.output)
    print("wrote %s: %d tensors, %d values, seed %d" % (args.output, len(sd), sum(t.numel() for t in sd.values()),
                                                        args.seed), file=sys.stderr)


if __name__ == "__main__":
    main()
