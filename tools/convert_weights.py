#!/usr/bin/python3
"""Convert an official STARK-ST / EXOT checkpoint (.pth.tar) to the engine's .exot format.

    /usr/bin/python3 tools/convert_weights.py CHECKPOINT.pth.tar -o OUT.exot [options]

The checkpoint is what the upstream repositories publish: torch.save({'net': state_dict}).
The model config is inferred from the tensors where possible (widths, layer and block
counts, number of OOD classes); the rest (heads, crop sizes and factors, normalisation, the
tracker's defaults) comes from the options, whose defaults are the upstream EXOT-ST50
values. Every tensor is checked against the architecture that config implies; a missing
tensor, an unexpected one or a wrong shape is listed and nothing is written. A STARK-ST
checkpoint (no OOD head) converts with ood_head = 0: the tracker then runs without
exit-awareness and says so.

The OOD head variant (the paper's Table II) is not in the tensors: ori, cos and euc heads share
every name and shape, and so do the backbone, enc_feat and sim_feat inputs (upstream loads with
strict=False, so a mismatch is silent there). Give it with --head-abs / --odin-type or read it
from the upstream experiment file with --config EXPERIMENT.yaml (MODEL.HEAD_ABS,
MODEL.ODIN_TYPE); the default is backbone / ori. What the tensors do tell is checked: obj_cls.*
is the cls head, and an odin_cls head without reduceNet whose first layer reads hidden_dim values
is an hs head (upstream's ODIN_large_MLP layout); an hs head that still has reduceNet (upstream's
ODIN_MLP for hs, which cannot run) is refused, as are heads that cannot run on hs (cos, euc, cls).
"""
import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import exot_arch  # noqa: E402
import exot_format  # noqa: E402


def fail(msg):
    print("convert_weights: error: " + msg, file=sys.stderr)
    sys.exit(2)


def load_state_dict(path):
    try:
        import torch
    except ImportError:
        fail("PyTorch is needed to read .pth.tar files: apt-get install python3-torch, run with /usr/bin/python3")
    if not os.path.isfile(path):
        fail("%s: no such file" % path)
    try:
        ckpt = torch.load(path, map_location="cpu")
    except Exception as e:  # torch raises many kinds for a corrupt file
        fail("%s: cannot read checkpoint: %s" % (path, str(e).splitlines()[0] if str(e) else type(e).__name__))
    sd = ckpt.get("net", ckpt) if isinstance(ckpt, dict) else None
    if not isinstance(sd, dict) or not sd:
        fail("%s: expected {'net': state_dict} or a state_dict" % path)
    out = {}
    for k, v in sd.items():
        if not hasattr(v, "shape"):
            fail("%s: entry %s is not a tensor" % (path, k))
        out[k[7:] if k.startswith("module.") else k] = v  # DataParallel prefix
    return out


def read_yaml_model_keys(path):
    """MODEL.HEAD_ABS and MODEL.ODIN_TYPE of an upstream experiment yaml (absent keys: None).

    A minimal reader of block-style YAML (upstream's experiment files): keys directly under the
    top-level MODEL mapping, plain or quoted scalars, '#' comments."""
    if not os.path.isfile(path):
        fail("%s: no such file" % path)
    found = {}
    in_model = False
    model_indent = None
    with open(path, encoding="utf-8") as f:
        for raw in f:
            line = raw.split("#", 1)[0].rstrip()
            if not line.strip():
                continue
            indent = len(line) - len(line.lstrip(" "))
            text = line.strip()
            if indent == 0:
                in_model = text.startswith("MODEL:")
                model_indent = None
                continue
            if not in_model or ":" not in text:
                continue
            if model_indent is None:
                model_indent = indent
            if indent != model_indent:
                continue
            key, value = text.split(":", 1)
            value = value.strip().strip("'\"")
            if key.strip() in ("HEAD_ABS", "ODIN_TYPE") and value:
                found[key.strip()] = value
    return found.get("HEAD_ABS"), found.get("ODIN_TYPE")


def resolve_variant(sd, args, hidden_dim, log):
    """(head input, head type) from the flags, the yaml and what the tensors show; fails with the
    reason for a combination that cannot run."""
    head_abs, odin_type = args.head_abs, args.odin_type
    if args.config:
        y_abs, y_type = read_yaml_model_keys(args.config)
        for name, value, allowed in (("MODEL.HEAD_ABS", y_abs, exot_arch.OOD_HEAD_INPUTS),
                                     ("MODEL.ODIN_TYPE", y_type, exot_arch.OOD_HEAD_TYPES)):
            if value is not None and value not in allowed:
                fail("%s: %s is '%s'; this engine knows %s" % (args.config, name, value, ", ".join(allowed)))
        if head_abs is not None and y_abs is not None and head_abs != y_abs:
            fail("--head-abs %s contradicts %s (MODEL.HEAD_ABS: %s)" % (head_abs, args.config, y_abs))
        if odin_type is not None and y_type is not None and odin_type != y_type:
            fail("--odin-type %s contradicts %s (MODEL.ODIN_TYPE: %s)" % (odin_type, args.config, y_type))
        head_abs = head_abs or y_abs
        odin_type = odin_type or y_type
    has_cls = any(k.startswith("obj_cls.") for k in sd)
    has_odin = any(k.startswith("odin_cls.") for k in sd)
    if has_cls and has_odin:
        fail("the checkpoint holds both obj_cls.* (a cls head) and odin_cls.* (an ODIN head)")
    if has_cls:
        if odin_type not in (None, "cls"):
            fail("the checkpoint's OOD head is obj_cls.* (upstream's CLS_MLP, ODIN_TYPE cls), not an ODIN head "
                 "of type %s" % odin_type)
        odin_type = "cls"
    elif odin_type == "cls":
        fail("--odin-type cls needs the obj_cls.* tensors of upstream's CLS_MLP; the checkpoint has none")
    if has_odin:
        reduce = "odin_cls.reduceNet.1.weight" in sd
        fc0 = sd.get("odin_cls.layers.0.weight")
        hs_layout = not reduce and fc0 is not None and int(fc0.shape[1]) == hidden_dim
        if hs_layout and head_abs not in (None, "hs"):
            fail("the checkpoint's OOD head has no reduceNet and its first layer reads %d values: it is an hs head "
                 "(ODIN_large_MLP layout), it cannot read %s" % (hidden_dim, head_abs))
        if hs_layout and head_abs is None:
            head_abs = "hs"
            log("note: OOD head without reduceNet detected: head input hs (upstream's ODIN_large_MLP layout)")
        if head_abs == "hs" and reduce:
            fail("head input hs, but the checkpoint's OOD head has odin_cls.reduceNet.*: that is upstream's ODIN_MLP "
                 "built for hs, whose reduce convolutions need a 20x20 map and whose first layer takes %d values, "
                 "so it cannot run on the %d-value decoder output (upstream fails on frame 1 too). Only an hs head "
                 "without reduceNet (ODIN_large_MLP, first layer %dx%d) runs"
                 % (int(fc0.shape[1]) if fc0 is not None else 0, hidden_dim, hidden_dim, hidden_dim))
    head_abs = head_abs or exot_arch.DEFAULT_CONFIG["ood_head_input"]
    odin_type = odin_type or exot_arch.DEFAULT_CONFIG["ood_head_type"]
    why = exot_arch.ood_variant_problem(head_abs, odin_type)
    if why:
        fail("head input %s with head type %s cannot run: %s" % (head_abs, odin_type, why))
    if odin_type == "cls" and args.odin_version == "g":
        fail("--odin-version g needs a g, which the cls head does not have (its score is the maximum logit)")
    return head_abs, odin_type


def count_indices(sd, prefix):
    """Number of consecutive integer children prefix.0, prefix.1, ..."""
    n = 0
    while any(k.startswith("%s.%d." % (prefix, n)) for k in sd):
        n += 1
    return n


def infer_config(sd, args):
    cfg = dict(exot_arch.DEFAULT_CONFIG)
    need = ["backbone.0.body.conv1.weight", "bottleneck.weight", "query_embed.weight"]
    for k in need:
        if k not in sd:
            fail("not an EXOT/STARK-ST checkpoint: tensor %s is missing" % k)
    cfg["backbone_width"] = int(sd["backbone.0.body.conv1.weight"].shape[0])
    layers = []
    for li in range(1, 5):
        n = count_indices(sd, "backbone.0.body.layer%d" % li)
        if n == 0:
            break
        layers.append(n)
    cfg["backbone_layers"] = layers
    cfg["hidden_dim"] = int(sd["bottleneck.weight"].shape[0])
    cfg["num_queries"] = int(sd["query_embed.weight"].shape[0])
    cfg["enc_layers"] = count_indices(sd, "transformer.encoder.layers")
    cfg["dec_layers"] = count_indices(sd, "transformer.decoder.layers")
    if "transformer.encoder.layers.0.linear1.weight" in sd:
        cfg["ffn_dim"] = int(sd["transformer.encoder.layers.0.linear1.weight"].shape[0])
    elif "transformer.decoder.layers.0.linear1.weight" in sd:
        cfg["ffn_dim"] = int(sd["transformer.decoder.layers.0.linear1.weight"].shape[0])
    cfg["corner_channels"] = [int(sd["box_head.conv%d_tl.0.weight" % i].shape[0])
                              for i in range(1, 5) if "box_head.conv%d_tl.0.weight" % i in sd]
    cfg["cls_head_layers"] = count_indices(sd, "cls_head.layers")
    cfg["ood_head"] = 1 if any(k.startswith("odin_cls.") or k.startswith("obj_cls.") for k in sd) else 0
    if cfg["ood_head"]:
        cfg["ood_head_input"], cfg["ood_head_type"] = resolve_variant(sd, args, cfg["hidden_dim"], args.log)
        p = exot_arch.ood_prefix(cfg)
        classes = p + ("layers.2.weight" if cfg["ood_head_type"] == "cls" else "h.weight")
        if classes in sd:
            cfg["ood_classes"] = int(sd[classes].shape[0])
        if p + "reduceNet.1.weight" in sd:
            cfg["ood_reduce_dim"] = int(sd[p + "reduceNet.1.weight"].shape[0])
        if p + "layers.0.weight" in sd and p + "layers.1.weight" in sd:
            cfg["ood_mlp_dims"] = [int(sd[p + "layers.0.weight"].shape[0]), int(sd[p + "layers.1.weight"].shape[0])]
    else:
        for flag in ("head_abs", "odin_type"):
            if getattr(args, flag):
                fail("--%s given, but the checkpoint has no OOD head" % flag.replace("_", "-"))
    # Not in the tensors: from the options.
    for key in ("num_heads", "template_size", "template_factor", "search_size", "search_factor",
                "update_interval", "update_threshold", "odin_epsilon", "odin_version",
                "exit_threshold", "exit_window"):
        cfg[key] = getattr(args, key)
    if args.exit_hold:  # written only when set, so files converted without it are unchanged
        cfg["exit_hold"] = 1
    cfg["norm_mean"] = args.norm_mean
    cfg["norm_std"] = args.norm_std
    if cfg["hidden_dim"] % cfg["num_heads"]:
        fail("hidden_dim %d is not divisible by --num-heads %d" % (cfg["hidden_dim"], cfg["num_heads"]))
    if len(cfg["corner_channels"]) != 4 or len(cfg["backbone_layers"]) != 3 or cfg["cls_head_layers"] < 1:
        fail("checkpoint structure not recognised: backbone layers %s, corner head layers %d, cls head layers %d"
             % (cfg["backbone_layers"], len(cfg["corner_channels"]), cfg["cls_head_layers"]))
    for key in ("template_size", "search_size"):
        if cfg[key] % cfg["feature_stride"]:
            fail("--%s %d is not a multiple of the backbone stride %d" % (key.replace("_", "-"), cfg[key],
                                                                          cfg["feature_stride"]))
    if len(cfg["norm_mean"]) != 3 or len(cfg["norm_std"]) != 3 or min(cfg["norm_std"]) <= 0:
        fail("--norm-mean and --norm-std need 3 values each, std > 0")
    return cfg


def check_tensors(sd, cfg):
    expected = exot_arch.expected_params(cfg)
    exp = {name: (shape, dtype) for name, shape, dtype in expected}
    problems = []
    for name, (shape, dtype) in exp.items():
        if name not in sd:
            problems.append("missing tensor %s %s" % (name, list(shape)))
        else:
            t = sd[name]
            if tuple(t.shape) != tuple(shape):
                problems.append("tensor %s has shape %s, expected %s" % (name, list(t.shape), list(shape)))
            elif str(t.dtype) != "torch." + dtype:
                problems.append("tensor %s has dtype %s, expected %s" % (name, t.dtype, dtype))
    for name in sd:
        if name not in exp:
            problems.append("unexpected tensor %s %s" % (name, list(sd[name].shape)))
    return problems


def main():
    d = exot_arch.DEFAULT_CONFIG
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint", help="official checkpoint (.pth.tar)")
    ap.add_argument("-o", "--output", required=True, help="output .exot file")
    ap.add_argument("--num-heads", dest="num_heads", type=int, default=d["num_heads"])
    ap.add_argument("--template-size", dest="template_size", type=int, default=d["template_size"])
    ap.add_argument("--template-factor", dest="template_factor", type=float, default=d["template_factor"])
    ap.add_argument("--search-size", dest="search_size", type=int, default=d["search_size"])
    ap.add_argument("--search-factor", dest="search_factor", type=float, default=d["search_factor"])
    ap.add_argument("--norm-mean", dest="norm_mean", type=float, nargs=3, default=d["norm_mean"])
    ap.add_argument("--norm-std", dest="norm_std", type=float, nargs=3, default=d["norm_std"])
    ap.add_argument("--update-interval", dest="update_interval", type=int, default=d["update_interval"])
    ap.add_argument("--update-threshold", dest="update_threshold", type=float, default=d["update_threshold"])
    ap.add_argument("--epsilon", dest="odin_epsilon", type=float, default=d["odin_epsilon"])
    ap.add_argument("--odin-version", dest="odin_version", choices=["ori", "h", "g"], default=d["odin_version"])
    ap.add_argument("--exit-threshold", dest="exit_threshold", type=float, default=d["exit_threshold"])
    ap.add_argument("--exit-window", dest="exit_window", type=int, default=d["exit_window"])
    ap.add_argument("--exit-hold", dest="exit_hold", type=int, choices=[0, 1], default=0,
                    help="1: the tracker holds its search state on frames scored below the exit threshold")
    ap.add_argument("--head-abs", dest="head_abs", choices=exot_arch.OOD_HEAD_INPUTS, default=None,
                    help="what the OOD head reads (upstream MODEL.HEAD_ABS; default backbone, or hs when the "
                         "checkpoint's head has no reduceNet)")
    ap.add_argument("--odin-type", dest="odin_type", choices=exot_arch.OOD_HEAD_TYPES, default=None,
                    help="the OOD head (upstream MODEL.ODIN_TYPE; default ori, cls when the checkpoint has obj_cls.*)")
    ap.add_argument("--config", dest="config", default=None, metavar="EXPERIMENT.yaml",
                    help="upstream experiment file: MODEL.HEAD_ABS and MODEL.ODIN_TYPE are read from it")
    ap.add_argument("--quiet", action="store_true", help="print only errors")
    args = ap.parse_args()
    log = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=sys.stderr))
    args.log = log

    t0 = time.time()
    log("reading %s" % args.checkpoint)
    sd = load_state_dict(args.checkpoint)
    cfg = infer_config(sd, args)
    problems = check_tensors(sd, cfg)
    if problems:
        shown = problems[:40]
        more = "" if len(problems) <= 40 else "\n  ... and %d more" % (len(problems) - 40)
        fail("%s does not match the EXOT-ST architecture (%d problems):\n  %s%s"
             % (args.checkpoint, len(problems), "\n  ".join(shown), more))
    if cfg["ood_head"]:
        log("OOD head: input %s, type %s" % (cfg["ood_head_input"], cfg["ood_head_type"]))
    if not cfg["ood_head"]:
        log("note: no OOD head (a STARK-ST checkpoint): the tracker will run without exit-awareness")

    tensors = []
    nonfinite = []
    for name, t in sd.items():
        t = t.detach().contiguous()
        if t.is_floating_point() and not bool(t.isfinite().all()):
            nonfinite.append(name)
        tensors.append((name, str(t.dtype).replace("torch.", ""), tuple(t.shape), t.numpy().tobytes()))
    if nonfinite:
        fail("non-finite values (NaN/Inf) in: %s" % ", ".join(nonfinite))

    step = max(1, len(tensors) // 10)

    def progress(i, n):
        if i % step == 0 or i == n:
            log("  wrote %d/%d tensors" % (i, n))

    items = [(k, exot_arch.format_value(cfg[k])) for k in list(exot_arch.DEFAULT_CONFIG) + ["exit_hold"] if k in cfg]
    out_dir = os.path.dirname(os.path.abspath(args.output))
    if not os.path.isdir(out_dir):
        fail("output folder %s does not exist" % out_dir)
    size = exot_format.write_exot(args.output, items, tensors, progress)
    values = sum(t.numel() for t in sd.values())
    log("wrote %s: %d tensors, %d values, %.1f MB, %.1f s" % (args.output, len(tensors), values, size / 1e6,
                                                            time.time() - t0))
    log("config: " + ", ".join("%s=%s" % kv for kv in items))


if __name__ == "__main__":
    main()
