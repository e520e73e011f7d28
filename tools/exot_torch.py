"""EXOT-ST as a trainable PyTorch module, built from a config with the keys of
weights_format/FORMAT.md (tools/exot_arch.py), whose state_dict has the official checkpoint's
names, so a trained model goes through tools/convert_weights.py like a published one.

The forward pass is the engine's (tracker/*.cpp) written in batched PyTorch: ResNet
bottleneck stages to stride 16, 1x1 bottleneck, sine position encoding (with upstream's
dim_t == 1), post-norm encoder over [template, template, search] tokens, decoder with one
learned query, corner head with soft-argmax, confidence MLP, and the Generalized-ODIN head
on the search tokens before the transformer. `tools/check_torch_model.py` checks it against
the fixtures' reference tensors.

Training differences, none of which reach the exported weights' meaning: the backbone's batch
norms learn (the engine folds them like upstream's FrozenBatchNorm2d; their
`num_batches_tracked` is dropped on export), and no dropout.
"""
import math

import torch
import torch.nn as nn
import torch.nn.functional as F


class Bottleneck(nn.Module):
    def __init__(self, inplanes, planes, stride, with_downsample):
        super().__init__()
        self.conv1 = nn.Conv2d(inplanes, planes, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(planes)
        self.conv2 = nn.Conv2d(planes, planes, 3, stride=stride, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(planes)
        self.conv3 = nn.Conv2d(planes, planes * 4, 1, bias=False)
        self.bn3 = nn.BatchNorm2d(planes * 4)
        self.downsample = None
        if with_downsample:
            self.downsample = nn.Sequential(nn.Conv2d(inplanes, planes * 4, 1, stride=stride, bias=False),
                                            nn.BatchNorm2d(planes * 4))

    def forward(self, x):
        identity = self.downsample(x) if self.downsample is not None else x
        y = F.relu(self.bn1(self.conv1(x)))
        y = F.relu(self.bn2(self.conv2(y)))
        return F.relu(self.bn3(self.conv3(y)) + identity)


class ResNetBody(nn.Module):
    """conv1 .. layer{n}, torchvision layout (stride in the 3x3 conv)."""

    def __init__(self, layers, width):
        super().__init__()
        self.conv1 = nn.Conv2d(3, width, 7, stride=2, padding=3, bias=False)
        self.bn1 = nn.BatchNorm2d(width)
        inplanes = width
        for li, nblocks in enumerate(layers):
            planes = width * (2 ** li)
            blocks = []
            for bi in range(nblocks):
                stride = 2 if (li > 0 and bi == 0) else 1
                blocks.append(Bottleneck(inplanes, planes, stride, bi == 0))
                inplanes = planes * 4
            setattr(self, "layer%d" % (li + 1), nn.Sequential(*blocks))
        self.num_layers = len(layers)
        self.out_channels = inplanes

    def forward(self, x):
        x = F.relu(self.bn1(self.conv1(x)))
        x = F.max_pool2d(x, 3, 2, 1)
        for li in range(self.num_layers):
            x = getattr(self, "layer%d" % (li + 1))(x)
        return x


class BackboneSlot(nn.Module):
    """Holds `body` so the names read backbone.0.body.* as upstream's Joiner does."""

    def __init__(self, body):
        super().__init__()
        self.body = body


class EncoderLayer(nn.Module):
    def __init__(self, d, heads, ff):
        super().__init__()
        self.self_attn = nn.MultiheadAttention(d, heads)
        self.linear1 = nn.Linear(d, ff)
        self.linear2 = nn.Linear(ff, d)
        self.norm1 = nn.LayerNorm(d)
        self.norm2 = nn.LayerNorm(d)

    def forward(self, src, pos, mask):
        q = src + pos
        src = self.norm1(src + self.self_attn(q, q, src, key_padding_mask=mask, need_weights=False)[0])
        return self.norm2(src + self.linear2(F.relu(self.linear1(src))))


class DecoderLayer(nn.Module):
    def __init__(self, d, heads, ff):
        super().__init__()
        self.self_attn = nn.MultiheadAttention(d, heads)
        self.multihead_attn = nn.MultiheadAttention(d, heads)
        self.linear1 = nn.Linear(d, ff)
        self.linear2 = nn.Linear(ff, d)
        self.norm1 = nn.LayerNorm(d)
        self.norm2 = nn.LayerNorm(d)
        self.norm3 = nn.LayerNorm(d)

    def forward(self, tgt, query_pos, memory, pos, mask):
        q = tgt + query_pos
        tgt = self.norm1(tgt + self.self_attn(q, q, tgt, need_weights=False)[0])
        tgt = self.norm2(tgt + self.multihead_attn(tgt + query_pos, memory + pos, memory, key_padding_mask=mask,
                                                   need_weights=False)[0])
        return self.norm3(tgt + self.linear2(F.relu(self.linear1(tgt))))


class Encoder(nn.Module):
    def __init__(self, n, d, heads, ff):
        super().__init__()
        self.layers = nn.ModuleList([EncoderLayer(d, heads, ff) for _ in range(n)])


class Decoder(nn.Module):
    def __init__(self, n, d, heads, ff):
        super().__init__()
        self.layers = nn.ModuleList([DecoderLayer(d, heads, ff) for _ in range(n)])
        self.norm = nn.LayerNorm(d)


class Transformer(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        d, h, ff = cfg["hidden_dim"], cfg["num_heads"], cfg["ffn_dim"]
        self.encoder = Encoder(cfg["enc_layers"], d, h, ff)
        self.decoder = Decoder(cfg["dec_layers"], d, h, ff)

    def forward(self, src, pos, mask, query_embed):
        for layer in self.encoder.layers:
            src = layer(src, pos, mask)
        memory = src
        nq, b = query_embed.shape[0], src.shape[1]
        query_pos = query_embed.unsqueeze(1).expand(nq, b, query_embed.shape[1])
        tgt = torch.zeros_like(query_pos)
        for layer in self.decoder.layers:
            tgt = layer(tgt, query_pos, memory, pos, mask)
        return memory, self.decoder.norm(tgt)


def conv_bn_relu(cin, cout):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, padding=1), nn.BatchNorm2d(cout), nn.ReLU())


class CornerHead(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        ch = [cfg["hidden_dim"]] + list(cfg["corner_channels"])
        for br in ("tl", "br"):
            for i in range(4):
                setattr(self, "conv%d_%s" % (i + 1, br), conv_bn_relu(ch[i], ch[i + 1]))
            setattr(self, "conv5_%s" % br, nn.Conv2d(ch[4], 1, 1))
        self.feat = cfg["search_size"] // cfg["feature_stride"]
        self.stride = cfg["feature_stride"]
        self.size = cfg["search_size"]

    def tower(self, x, br):
        for i in range(4):
            x = getattr(self, "conv%d_%s" % (i + 1, br))(x)
        return getattr(self, "conv5_%s" % br)(x)

    def forward(self, opt_feat):
        """opt_feat (B, d, fs, fs) -> normalised (cx, cy, w, h) and the two corner scores."""
        fs = self.feat
        coord = torch.arange(fs, dtype=opt_feat.dtype, device=opt_feat.device) * self.stride
        out = []
        scores = []
        for br in ("tl", "br"):
            s = self.tower(opt_feat, br).flatten(1)  # (B, fs*fs), token = row*fs + col
            scores.append(s)
            p = torch.softmax(s, dim=1).view(-1, fs, fs)
            out.append((p.sum(1) * coord).sum(1))  # x: over columns
            out.append((p.sum(2) * coord).sum(1))  # y: over rows
        x0, y0, x1, y1 = [v / self.size for v in out]
        return torch.stack([(x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0], dim=1), scores


class OodHead(nn.Module):
    """Generalized-ODIN head: f = h / sigmoid(bn(g)); names odin_cls.*"""

    def __init__(self, cfg):
        super().__init__()
        c, r = cfg["hidden_dim"], cfg["ood_reduce_dim"]
        m1, m2 = cfg["ood_mlp_dims"]
        self.reduceNet = nn.Sequential(nn.Identity(), nn.Conv2d(c, r, 3, stride=2, padding=1, bias=False),
                                       nn.BatchNorm2d(r), nn.ReLU(), nn.Conv2d(r, r, 3, padding=1, bias=False),
                                       nn.BatchNorm2d(r))
        self.layers = nn.ModuleList([nn.Linear(r, m1), nn.Linear(m1, m2)])
        self.h = nn.Linear(m2, cfg["ood_classes"])
        self.g = nn.Sequential(nn.Linear(m2, 1), nn.BatchNorm1d(1))

    def forward(self, feat):
        """feat (B, d, fs, fs) -> f, h, g"""
        x = self.reduceNet(feat).mean(dim=(2, 3))
        for layer in self.layers:
            x = F.relu(layer(x))
        h = self.h(x)
        g = torch.sigmoid(self.g(x))
        return h / g, h, g


def sine_position(mask, channels):
    """mask (B, h, w) bool, True = padding -> (h*w, B, channels), upstream's encoding."""
    not_mask = (~mask).float()
    y = not_mask.cumsum(1)
    x = not_mask.cumsum(2)
    eps, scale = 1e-6, 2 * math.pi
    y = y / (y[:, -1:, :] + eps) * scale
    x = x / (x[:, :, -1:] + eps) * scale
    n = channels // 2
    even = (torch.arange(n, device=mask.device) % 2 == 0).view(1, 1, 1, n)
    py = torch.where(even, torch.sin(y)[..., None], torch.cos(y)[..., None])
    px = torch.where(even, torch.sin(x)[..., None], torch.cos(x)[..., None])
    pos = torch.cat([py, px], dim=3)  # (B, h, w, C)
    return pos.flatten(1, 2).permute(1, 0, 2)


class ExotST(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        self.cfg = dict(cfg)
        d = cfg["hidden_dim"]
        body = ResNetBody(cfg["backbone_layers"], cfg["backbone_width"])
        self.backbone = nn.ModuleList([BackboneSlot(body)])
        self.transformer = Transformer(cfg)
        self.box_head = CornerHead(cfg)
        self.query_embed = nn.Embedding(cfg["num_queries"], d)
        self.bottleneck = nn.Conv2d(body.out_channels, d, 1)
        dims = [d] * (cfg["cls_head_layers"] - 1) + [1]
        cls_layers, prev = [], d
        for out in dims:
            cls_layers.append(nn.Linear(prev, out))
            prev = out
        self.cls_head = nn.Module()
        self.cls_head.layers = nn.ModuleList(cls_layers)
        self.odin_cls = OodHead(cfg) if cfg["ood_head"] else None
        self.stride = cfg["feature_stride"]

    def features(self, img, mask):
        """img (B, 3, H, W) normalised, mask (B, H, W) bool -> feature map (B, d, h, w),
        tokens (hw, B, d), pos (hw, B, d), token mask (B, hw)."""
        fmap = self.bottleneck(self.backbone[0].body(img))
        m = mask[:, ::self.stride, ::self.stride]  # nearest downsampling = mask[16i, 16j]
        return fmap, fmap.flatten(2).permute(2, 0, 1), sine_position(m, fmap.shape[1]), m.flatten(1)

    def confidence(self, hs):
        x = hs
        for i, layer in enumerate(self.cls_head.layers):
            x = layer(x)
            if i + 1 < len(self.cls_head.layers):
                x = F.relu(x)
        return x

    def forward(self, templates, search, search_mask):
        """templates: two (tokens, pos, mask) triples from features(); search image and mask.
        Returns a dict of boxes (B, 4), cls logit (B,), OOD f/h/g and the search feature map."""
        fmap, tok, pos, m = self.features(search, search_mask)
        seq = torch.cat([templates[0][0], templates[1][0], tok], 0)
        seq_pos = torch.cat([templates[0][1], templates[1][1], pos], 0)
        seq_mask = torch.cat([templates[0][2], templates[1][2], m], 1)
        memory, hs = self.transformer(seq, seq_pos, seq_mask, self.query_embed.weight)
        n = tok.shape[0]
        enc = memory[-n:].permute(1, 0, 2)  # (B, n, d)
        q = hs[0]  # (B, d), the single query
        opt = enc * (enc @ q.unsqueeze(2))  # each search token scaled by its similarity to the query
        fs = fmap.shape[2]
        opt = opt.permute(0, 2, 1).reshape(-1, fmap.shape[1], fs, fs)
        boxes, scores = self.box_head(opt)
        out = {"boxes": boxes, "corner_scores": scores, "cls_logit": self.confidence(q).squeeze(1),
               "search_feat": fmap, "memory": memory, "hs": hs}
        if self.odin_cls is not None:
            out["ood_f"], out["ood_h"], out["ood_g"] = self.odin_cls(fmap)
        return out

    def export_state_dict(self):
        """The official checkpoint's entries: backbone BN without num_batches_tracked."""
        sd = {}
        for k, v in self.state_dict().items():
            if k.startswith("backbone.") and k.endswith("num_batches_tracked"):
                continue
            sd[k] = v.detach().clone().contiguous()
        return sd
