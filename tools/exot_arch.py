"""The EXOT-ST architecture as a list of state_dict entries, derived from a config.

Shared by the converter (to check a checkpoint and to infer its config) and by the seeded
checkpoint generator. The C++ side has the same rules in tracker/param_spec.cpp.
"""

# Upstream EXOT-ST50 (experiments/exot_merge/baseline_mix_lowdim.yaml) values; the keys are
# those of weights_format/FORMAT.md.
DEFAULT_CONFIG = {
    "model": "exot-st",
    "backbone": "resnet50",
    "backbone_layers": [3, 4, 6],
    "backbone_width": 64,
    "hidden_dim": 256,
    "num_heads": 8,
    "ffn_dim": 2048,
    "enc_layers": 6,
    "dec_layers": 6,
    "num_queries": 1,
    "corner_channels": [256, 128, 64, 32],
    "cls_head_layers": 3,
    "ood_head": 1,
    "ood_classes": 53,
    "ood_reduce_dim": 512,
    "ood_mlp_dims": [256, 256],
    "ood_head_input": "backbone",
    "ood_head_type": "ori",
    "template_size": 128,
    "template_factor": 2.0,
    "search_size": 320,
    "search_factor": 5.0,
    "feature_stride": 16,
    "norm_mean": [0.485, 0.456, 0.406],
    "norm_std": [0.229, 0.224, 0.225],
    "update_interval": 10,
    "update_threshold": 0.5,
    "odin_epsilon": 0.0025,
    "odin_version": "ori",
    "exit_threshold": 0.55,
    "exit_window": 20,
}

F32, I64 = "float32", "int64"


def _bn(prefix, c, tracked):
    rows = [(prefix + ".weight", (c,), F32), (prefix + ".bias", (c,), F32),
            (prefix + ".running_mean", (c,), F32), (prefix + ".running_var", (c,), F32)]
    if tracked:  # nn.BatchNorm has num_batches_tracked; the backbone's FrozenBatchNorm2d does not
        rows.append((prefix + ".num_batches_tracked", (), I64))
    return rows


def backbone_params(cfg):
    rows = []
    w = cfg["backbone_width"]
    b = "backbone.0.body."
    rows.append((b + "conv1.weight", (w, 3, 7, 7), F32))
    rows += _bn(b + "bn1", w, False)
    inplanes = w
    for li, nblocks in enumerate(cfg["backbone_layers"]):
        planes = w * (2 ** li)
        for bi in range(nblocks):
            p = "%slayer%d.%d." % (b, li + 1, bi)
            rows.append((p + "conv1.weight", (planes, inplanes, 1, 1), F32))
            rows += _bn(p + "bn1", planes, False)
            rows.append((p + "conv2.weight", (planes, planes, 3, 3), F32))
            rows += _bn(p + "bn2", planes, False)
            rows.append((p + "conv3.weight", (planes * 4, planes, 1, 1), F32))
            rows += _bn(p + "bn3", planes * 4, False)
            if bi == 0:
                rows.append((p + "downsample.0.weight", (planes * 4, inplanes, 1, 1), F32))
                rows += _bn(p + "downsample.1", planes * 4, False)
            inplanes = planes * 4
    return rows


def backbone_out_channels(cfg):
    return cfg["backbone_width"] * (2 ** (len(cfg["backbone_layers"]) - 1)) * 4


def _attn(prefix, d):
    return [(prefix + ".in_proj_weight", (3 * d, d), F32), (prefix + ".in_proj_bias", (3 * d,), F32),
            (prefix + ".out_proj.weight", (d, d), F32), (prefix + ".out_proj.bias", (d,), F32)]


def _linear(prefix, out, inp):
    return [(prefix + ".weight", (out, inp), F32), (prefix + ".bias", (out,), F32)]


def _ln(prefix, d):
    return [(prefix + ".weight", (d,), F32), (prefix + ".bias", (d,), F32)]


def transformer_params(cfg):
    d, ff = cfg["hidden_dim"], cfg["ffn_dim"]
    rows = []
    for i in range(cfg["enc_layers"]):
        p = "transformer.encoder.layers.%d." % i
        rows += _attn(p + "self_attn", d)
        rows += _linear(p + "linear1", ff, d) + _linear(p + "linear2", d, ff)
        rows += _ln(p + "norm1", d) + _ln(p + "norm2", d)
    for i in range(cfg["dec_layers"]):
        p = "transformer.decoder.layers.%d." % i
        rows += _attn(p + "self_attn", d) + _attn(p + "multihead_attn", d)
        rows += _linear(p + "linear1", ff, d) + _linear(p + "linear2", d, ff)
        rows += _ln(p + "norm1", d) + _ln(p + "norm2", d) + _ln(p + "norm3", d)
    rows += _ln("transformer.decoder.norm", d)
    return rows


def corner_params(cfg):
    rows = []
    chans = [cfg["hidden_dim"]] + list(cfg["corner_channels"])
    for br in ("tl", "br"):
        for i in range(4):
            p = "box_head.conv%d_%s." % (i + 1, br)
            rows.append((p + "0.weight", (chans[i + 1], chans[i], 3, 3), F32))
            rows.append((p + "0.bias", (chans[i + 1],), F32))
            rows += _bn(p + "1", chans[i + 1], True)
        rows += [("box_head.conv5_%s.weight" % br, (1, chans[4], 1, 1), F32),
                 ("box_head.conv5_%s.bias" % br, (1,), F32)]
    return rows


# Head inputs (upstream MODEL.HEAD_ABS) and head types (MODEL.ODIN_TYPE).
OOD_HEAD_INPUTS = ("backbone", "enc_feat", "sim_feat", "hs")
OOD_HEAD_TYPES = ("ori", "cos", "euc", "cls")


def ood_variant_problem(head_input, head_type):
    """None when the head can run on the input, else why not (as tracker/model/model_config.cpp)."""
    if head_input == "hs" and head_type != "ori":
        return ("the %s head starts with reduce convolutions over the 20x20 search map, which the decoder "
                "output vector (hs, 256 values) cannot feed; upstream fails on it too" % head_type)
    return None


def ood_prefix(cfg):
    """The cls head is upstream's CLS_MLP under obj_cls.; every other head is odin_cls."""
    return "obj_cls." if cfg.get("ood_head_type", "ori") == "cls" else "odin_cls."


def ood_params(cfg):
    r, c_in = cfg["ood_reduce_dim"], cfg["hidden_dim"]
    m1, m2 = cfg["ood_mlp_dims"]
    p = ood_prefix(cfg)
    reduce = cfg.get("ood_head_input", "backbone") != "hs"   # hs: ODIN_large_MLP, no reduceNet
    rows = []
    if reduce:
        rows += [(p + "reduceNet.1.weight", (r, c_in, 3, 3), F32)]
        rows += _bn(p + "reduceNet.2", r, True)
        rows += [(p + "reduceNet.4.weight", (r, r, 3, 3), F32)]
        rows += _bn(p + "reduceNet.5", r, True)
    rows += _linear(p + "layers.0", m1, r if reduce else c_in) + _linear(p + "layers.1", m2, m1)
    if cfg.get("ood_head_type", "ori") == "cls":
        rows += _linear(p + "layers.2", cfg["ood_classes"], m2)
    else:
        rows += _linear(p + "h", cfg["ood_classes"], m2)   # cos / euc keep h.bias, unused
        rows += _linear(p + "g.0", 1, m2)
        rows += _bn(p + "g.1", 1, True)
    return rows


def expected_params(cfg):
    """All state_dict entries (name, shape, dtype) in the upstream order."""
    d = cfg["hidden_dim"]
    rows = backbone_params(cfg) + transformer_params(cfg) + corner_params(cfg)
    rows.append(("query_embed.weight", (cfg["num_queries"], d), F32))
    rows += [("bottleneck.weight", (d, backbone_out_channels(cfg), 1, 1), F32), ("bottleneck.bias", (d,), F32)]
    dims = [d] * (cfg["cls_head_layers"] - 1) + [1]
    prev = d
    for i, out in enumerate(dims):
        rows += _linear("cls_head.layers.%d" % i, out, prev)
        prev = out
    if cfg["ood_head"]:
        rows += ood_params(cfg)
    return rows


def format_value(v):
    if isinstance(v, (list, tuple)):
        return ",".join(format_value(x) for x in v)
    if isinstance(v, float):
        return repr(v)
    return str(v)
