#!/usr/bin/python3
"""Train EXOT-S, the small demo member of the EXOT-ST family, on generated belt sequences.

    /usr/bin/python3 tools/train_demo.py --out build/demo_train [--exot build/exot] [--seed 1] [--size s|m|l]
                     [--steps1 N] [--steps2 N] [--sequences N] [--from-stage1 PTH [--anneal N]]

`--size` picks the network (SIZES: s is EXOT-S, m and l wider and deeper, same crops and
classes); the files are OUT/exot-<size>.exot and OUT/exot-<size>.pth.tar.

CPU only, 2 threads, deterministic for a given seed and step counts. Stages, as EXOT trains:
  0. data: `--sequences` generated sequences (tools/demo_scenes.py, split 'train': its photos,
     generated floors and belt styles, every rendering choice drawn per sequence) are rendered
     once into memory at most TRAIN_RENDER_W wide and JPEG-compressed at the sequence's quality,
     plus frames without the target: the empty belt, another plate in its place, the plate
     covered; the search region the tracker holds while the plate is out of view is a negative too;
  1. boxes: backbone, bottleneck, transformer and corner head on (template, template, search)
     triples whose search crop is jittered around the target, loss 5 * L1 + 2 * GIoU (STARK's);
     OUT/stage1.pth is written every 500 steps and at the end;
  2. heads, with the trunk frozen: the confidence head with BCE on positives against crops
     without the target (STARK-ST's second stage), and the OOD head (Generalized ODIN) with
     cross-entropy over the plate classes on positives. The OOD head also gets terms that
     upstream's recipe does not have: softplus(max_i f_i) on crops without the target and
     softplus(-max_i f_i) on crops with it, which put its score below zero where the plate is
     absent and above where it is present (the engine's exit score is max f);
  3. export: checkpoint in the official layout (`{'net': state_dict}`), converted with
     tools/convert_weights.py with `exit_hold = 1` (weights_format/FORMAT.md); with `--exot`,
     `exot calibrate` on validation sequences (training styles, unseen seeds) picks the ODIN
     epsilon and the exit threshold for each exit window of EXIT_WINDOWS without the hold; the
     window whose average lets the fewest absent frames through at phi is kept, and a second
     pass with the hold (which compares with that threshold) sets the final phi.
`--from-stage1 PTH` skips stage 1 (loading its checkpoint); with `--anneal N` it first runs N
more box steps, the learning rate falling from where the --steps1 schedule left it, for a run
that was stopped before its end. The script prints how long each stage ran and the loss it
reached, and writes them to OUT/train_log.txt.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

# Under contention for the cores, OpenMP threads that spin while waiting for each other make a
# step several times slower; passive waiting costs little when the machine is quiet.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import cv2
import numpy as np
import torch
import torch.nn.functional as F

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import demo_scenes  # noqa: E402
import exot_arch  # noqa: E402
import exot_format  # noqa: E402
import exot_torch  # noqa: E402

def exot_config(layers, width, d, heads, ffn, enc, dec, ood_dim):
    """A demo model's config: the same block types as EXOT-ST50, fewer and narrower, on smaller
    crops. Only the network's shape differs between sizes; crops and classes are shared."""
    return {
        "backbone_layers": layers, "backbone_width": width, "hidden_dim": d, "num_heads": heads, "ffn_dim": ffn,
        "enc_layers": enc, "dec_layers": dec, "corner_channels": [d, d // 2, d // 4, d // 8], "cls_head_layers": 3,
        "ood_classes": len(demo_scenes.CLASSES), "ood_reduce_dim": ood_dim, "ood_mlp_dims": [ood_dim, ood_dim],
        "template_size": 64, "template_factor": 2.0, "search_size": 128, "search_factor": 4.0,
    }


# --size presets. EXOT-S is the bundled demo model (0.05 GMAC per exit-aware frame); M and L are
# wider and deeper in backbone and transformer, L staying below ~1 GMAC per exit-aware frame
# (real time on the robot's 2 cores). README "Generator and training now" has their trade-off.
SIZES = {
    "s": exot_config([1, 1, 1], 16, 64, 4, 256, 2, 1, 64),
    "m": exot_config([2, 2, 2], 24, 96, 4, 384, 3, 1, 96),
    "l": exot_config([2, 3, 3], 32, 128, 8, 512, 4, 2, 128),
}
CROPS = SIZES["s"]  # template and search crops, the same for every size
CENTER_JITTER, SCALE_JITTER = 2.5, 0.25  # search crop jitter (STARK's, scaled to factor 4)
SEQ_FRAMES = 60
# The exit decision's moving average is short, because a plate leaves the hand camera's view for
# 15-35 frames in these scenes (upstream's 20 would flag an exit only as it ends).
EXIT_WINDOWS = (4, 6, 8, 12)  # the exit decision's moving averages tried on the validation split


def log(msg, logf=None):
    print(msg, flush=True)
    if logf:
        logf.write(msg + "\n")
        logf.flush()


# ---------------------------------------------------------------------------------------------
# Crops with the engine's conventions (tracker/core/crop.cpp).

def sample_target(im, box, factor, out):
    x, y, w, h = box
    crop = int(math.ceil(math.sqrt(w * h) * factor))
    crop = max(crop, 1)
    x1 = round(x + 0.5 * w - crop * 0.5)
    y1 = round(y + 0.5 * h - crop * 0.5)
    x2, y2 = x1 + crop, y1 + crop
    H, W = im.shape[:2]
    x1p, y1p = max(0, -x1), max(0, -y1)
    x2p, y2p = max(x2 - W + 1, 0), max(y2 - H + 1, 0)
    patch = im[y1 + y1p:y2 - y2p, x1 + x1p:x2 - x2p]
    mask = np.ones((crop, crop), np.float64)
    if patch.size == 0:
        patch = np.zeros((crop, crop, 3), np.uint8)
    else:
        patch = cv2.copyMakeBorder(patch, y1p, y2p, x1p, x2p, cv2.BORDER_CONSTANT, value=(0, 0, 0))
        mask[y1p:crop - y2p, x1p:crop - x2p] = 0
    patch = cv2.resize(patch, (out, out))
    mask = cv2.resize(mask, (out, out)) != 0
    return patch, mask, (x1, y1, out / crop)


def jitter_box(rng, box):
    x, y, w, h = box
    s = np.exp(rng.normal(0, SCALE_JITTER, 2))
    jw, jh = w * s[0], h * s[1]
    off = math.sqrt(jw * jh) * CENTER_JITTER
    cx = x + w / 2 + off * (rng.uniform() - 0.5)
    cy = y + h / 2 + off * (rng.uniform() - 0.5)
    return (cx - jw / 2, cy - jh / 2, jw, jh)


def box_in_crop(box, origin, out):
    """Frame box (x, y, w, h) -> normalised (x0, y0, x1, y1) in the crop, clamped to [0, 1]."""
    x1, y1, f = origin
    x, y, w, h = box
    b = np.array([(x - x1) * f, (y - y1) * f, (x + w - x1) * f, (y + h - y1) * f]) / out
    return np.clip(b, 0.0, 1.0)


# ---------------------------------------------------------------------------------------------
# Data: sequences rendered once.

# Training frames are drawn at most this wide (tools/demo_scenes.py RENDER_MAX_W is for the
# written sets): the crops are 64/128 px, and 18000 frames must fit in memory.
TRAIN_RENDER_W = 400


def render_sequence(seed):
    """Frames (JPEG-compressed as the sequence's camera would), boxes in the rendered frames and
    frames without the target: empty belt, another plate in its place, the plate covered."""
    seq = demo_scenes.Sequence(seed, SEQ_FRAMES, "train", render_max_w=TRAIN_RENDER_W)
    q = seq.style["jpeg"]
    frames = np.stack([demo_scenes.jpeg_roundtrip(seq.render(t), q) for t in range(seq.n)])
    r = seq.r
    boxes = [None if b is None else tuple(v * r for v in b) for b in seq.boxes]
    rng = np.random.default_rng(seed + 77)
    visible = [t for t in range(seq.n) if boxes[t] is not None]
    negs = []
    for kind, count in (("empty", 4), ("substitute", 3), ("cover", 2)):
        for t in (rng.choice(visible, size=min(count, len(visible)), replace=False) if visible else []):
            im = seq.render(int(t), with_target=False, substitute=kind == "substitute", cover=kind == "cover")
            negs.append((demo_scenes.jpeg_roundtrip(im, q), boxes[int(t)]))
    # out of view: where the tracker holds its search (the last box seen before the exit)
    held, last = [], None
    for t in range(seq.n):
        if boxes[t] is not None:
            last = boxes[t]
        elif last is not None:
            held.append((t, last))
    vis = np.array([seq.visible_fraction(t) for t in range(seq.n)])
    return {"frames": frames, "boxes": boxes, "vis": vis, "cls": seq.cls, "negatives": negs, "held": held}


class Pool:
    def __init__(self, seqs):
        self.seqs = seqs

    def triple(self, rng, positive=True):
        """(z0, z1, search) crops, target box in the search crop, class, positive flag."""
        for _ in range(100):
            s = self.seqs[rng.integers(len(self.seqs))]
            good = np.nonzero(s["vis"] > 0.85)[0]
            if len(good) < 2:
                continue
            t0 = int(rng.choice(good))
            # the dynamic template: another well-visible frame of the sequence
            t1 = int(rng.choice(good))
            z0 = sample_target(s["frames"][t0], s["boxes"][t0], CROPS["template_factor"], CROPS["template_size"])
            z1 = sample_target(s["frames"][t1], s["boxes"][t1], CROPS["template_factor"], CROPS["template_size"])
            if positive:
                cand = np.nonzero(s["vis"] > 0.3)[0]
                t = int(rng.choice(cand))
                box = s["boxes"][t]
                im = s["frames"][t]
            else:
                kind = rng.uniform()
                if kind < 0.6 and s["negatives"]:
                    # empty belt, another plate where the target was, the target covered
                    im, box = s["negatives"][rng.integers(len(s["negatives"]))]
                elif kind < 0.8 and s["held"]:
                    # out of view: the search region where the tracker holds it
                    t, box = s["held"][rng.integers(len(s["held"]))]
                    im = s["frames"][t]
                else:
                    # the target elsewhere: a window well away from it (or it is out of view)
                    t = int(rng.integers(len(s["boxes"])))
                    im = s["frames"][t]
                    b = s["boxes"][t]
                    side = math.sqrt(s["boxes"][t0][2] * s["boxes"][t0][3])
                    w = h = side * rng.uniform(0.6, 1.4)
                    for _ in range(20):
                        x = rng.uniform(-w / 2, im.shape[1] - w / 2)
                        y = rng.uniform(-h / 2, im.shape[0] - h / 2)
                        if b is None or abs(x + w / 2 - b[0] - b[2] / 2) > 2.2 * max(w, b[2]) or \
                                abs(y + h / 2 - b[1] - b[3] / 2) > 2.2 * max(h, b[3]):
                            break
                    else:
                        continue
                    box = (x, y, w, h)
            crop_box = jitter_box(rng, box)
            x = sample_target(im, crop_box, CROPS["search_factor"], CROPS["search_size"])
            target = box_in_crop(box, x[2], CROPS["search_size"])
            return z0, z1, x, target, s["cls"], positive
        raise RuntimeError("train_demo: no usable sequence in the pool")


MEAN = np.array(exot_arch.DEFAULT_CONFIG["norm_mean"], np.float32)
STD = np.array(exot_arch.DEFAULT_CONFIG["norm_std"], np.float32)


def to_tensor(crops):
    img = np.stack([c[0] for c in crops]).astype(np.float32) / 255.0
    img = (img - MEAN) / STD
    return torch.from_numpy(img).permute(0, 3, 1, 2).contiguous(), torch.from_numpy(np.stack([c[1] for c in crops]))


def batch(pool, rng, n, neg_fraction=0.0):
    items = [pool.triple(rng, positive=rng.uniform() >= neg_fraction) for _ in range(n)]
    z0 = to_tensor([i[0] for i in items])
    z1 = to_tensor([i[1] for i in items])
    x = to_tensor([i[2] for i in items])
    target = torch.tensor(np.stack([i[3] for i in items]), dtype=torch.float32)
    cls = torch.tensor([i[4] for i in items])
    pos = torch.tensor([i[5] for i in items])
    return z0, z1, x, target, cls, pos


def run_model(model, b):
    z0, z1, x = b[0], b[1], b[2]
    f0 = model.features(*z0)
    f1 = model.features(*z1)
    return model([(f0[1], f0[2], f0[3]), (f1[1], f1[2], f1[3])], x[0], x[1])


def giou_loss(pred, tgt):
    """pred, tgt: (B, 4) x0, y0, x1, y1; pred corners may be unordered early in training."""
    p0 = torch.min(pred[:, :2], pred[:, 2:])
    p1 = torch.max(pred[:, :2], pred[:, 2:])
    t0, t1 = tgt[:, :2], tgt[:, 2:]
    inter = (torch.min(p1, t1) - torch.max(p0, t0)).clamp(min=0).prod(1)
    ap = (p1 - p0).prod(1)
    at = (t1 - t0).prod(1)
    union = ap + at - inter
    iou = inter / union.clamp(min=1e-7)
    hull = (torch.max(p1, t1) - torch.min(p0, t0)).prod(1)
    giou = iou - (hull - union) / hull.clamp(min=1e-7)
    return (1 - giou).mean(), iou.detach()


def cxcywh_to_xyxy(b):
    return torch.stack([b[:, 0] - b[:, 2] / 2, b[:, 1] - b[:, 3] / 2, b[:, 0] + b[:, 2] / 2, b[:, 1] + b[:, 3] / 2], 1)


def lr_at(step, total, base, warmup=40):
    if step < warmup:
        return base * (step + 1) / warmup
    return base * 0.5 * (1 + math.cos(math.pi * (step - warmup) / max(1, total - warmup))) + base * 0.02


def export(a, ckpt, logf):
    """Converts the checkpoint; with --exot, calibrates epsilon and phi and converts again."""
    exot_path = os.path.join(a.out, "exot-%s.exot" % a.size)
    cfg = SIZES[a.size]
    conv = [sys.executable, os.path.join(HERE, "convert_weights.py"), ckpt, "-o", exot_path, "--quiet",
            "--num-heads", str(cfg["num_heads"]), "--template-size", str(cfg["template_size"]),
            "--template-factor", str(cfg["template_factor"]), "--search-size", str(cfg["search_size"]),
            "--search-factor", str(cfg["search_factor"]), "--exit-hold", "1"]
    subprocess.run(conv, check=True)
    if not a.exot:
        return {}
    t = time.time()
    val = os.path.join(a.out, "validation")
    for i in range(a.val_sequences):
        # validation scenes: training styles and photos, seeds the training never drew
        seq = demo_scenes.Sequence(a.seed * 100000 + 90000 + i, 120, "train", exits=1 + i % 2)
        demo_scenes.write_sequence(seq, os.path.join(val, "val-%02d" % i))

    def calibrate(window, hold):
        opts = os.path.join(a.out, "calibration_w%d_hold%d.txt" % (window, hold))
        r = subprocess.run([a.exot, "calibrate", "--weights", exot_path, "--data", val, "--out", opts,
                            "--exit-window", str(window), "--exit-hold", str(hold), "--threads", str(a.threads)],
                           capture_output=True, text=True)
        log(r.stdout + r.stderr, logf)
        if r.returncode != 0:
            raise SystemExit("train_demo: exot calibrate failed")
        kv, fpr = {}, 1.0
        for line in open(opts):
            if "exit flag at phi" in line:   # "...; exit flag at phi, pooled over frames: TPR t, FPR f (target ...)"
                fpr = float(line.rsplit("FPR", 1)[1].split()[0])
            elif "=" in line and not line.lstrip().startswith("#"):
                k, v = [x.strip() for x in line.split("=", 1)]
                kv[k] = v
        return kv, fpr

    # The exit window: the one whose exit flag at phi (95% of visible frames kept, pooled) lets
    # the fewest absent frames through, i.e. flags absences soonest without false exits in view.
    # Then two passes: the hold compares with the threshold being chosen, so the first pass
    # tracks without it and the second with the first pass's threshold in the file.
    scores = {}
    for w in EXIT_WINDOWS:
        kv, fpr = calibrate(w, 0)
        scores[w] = (fpr, kv)
    best = min(EXIT_WINDOWS, key=lambda w: (scores[w][0], w))
    log("exit window: FPR at phi per window %s -> %d" % ({w: round(v[0], 4) for w, v in scores.items()}, best), logf)
    kv = scores[best][1]
    subprocess.run(conv + ["--epsilon", kv["odin_epsilon"], "--exit-threshold", kv["exit_threshold"],
                           "--exit-window", kv["exit_window"]], check=True)
    kv, fpr = calibrate(best, 1)
    subprocess.run(conv + ["--epsilon", kv["odin_epsilon"], "--exit-threshold", kv["exit_threshold"],
                           "--exit-window", kv["exit_window"]], check=True)
    log("calibrated on %d validation sequences in %.0f s: %s" % (a.val_sequences, time.time() - t, kv), logf)
    return {"calibration": kv}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="output folder (checkpoint, .exot, log)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--size", choices=sorted(SIZES), default="s", help="network size preset (SIZES): s is EXOT-S, "
                    "the bundled demo model; m and l are wider and deeper")
    ap.add_argument("--sequences", type=int, default=120)
    ap.add_argument("--steps1", type=int, default=1100, help="box-stage steps")
    ap.add_argument("--steps2", type=int, default=500, help="head-stage steps")
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--exot", help="the exot binary: calibrate epsilon and threshold on validation sequences")
    ap.add_argument("--val-sequences", type=int, default=6)
    ap.add_argument("--from-checkpoint", help="skip training: export (and calibrate) this checkpoint")
    ap.add_argument("--from-stage1", help="skip stage 1: load this OUT/stage1.pth (written at the end of "
                    "stage 1 and every 500 steps) and run stage 2 and the export")
    ap.add_argument("--init-exot", help="skip stage 1: start from this .exot file's weights (e.g. the committed "
                    "model) and train its heads (stage 2) on this run's data")
    ap.add_argument("--anneal", type=int, default=0, help="with --from-stage1: N more box-stage steps, the "
                    "learning rate falling linearly from where the --steps1 schedule left it (for a run stopped early)")
    a = ap.parse_args()
    if a.from_checkpoint:
        # the heads count is not in the tensors: the checkpoint must be of the --size given
        sd = torch.load(a.from_checkpoint)["net"]
        want = SIZES[a.size]
        got = (int(sd["backbone.0.body.conv1.weight"].shape[0]), int(sd["bottleneck.weight"].shape[0]))
        if got != (want["backbone_width"], want["hidden_dim"]):
            raise SystemExit("train_demo: %s has backbone width %d, hidden %d; --size %s is width %d, hidden %d"
                             % (a.from_checkpoint, *got, a.size, want["backbone_width"], want["hidden_dim"]))
        os.makedirs(a.out, exist_ok=True)
        with open(os.path.join(a.out, "export_log.txt"), "w") as logf:
            export(a, a.from_checkpoint, logf)
        return

    t_start = time.time()
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    rng = np.random.default_rng(a.seed)
    os.makedirs(a.out, exist_ok=True)
    logf = open(os.path.join(a.out, "train_log.txt"), "w")
    cfg = dict(exot_arch.DEFAULT_CONFIG)
    size_cfg = SIZES[a.size]
    cfg.update(size_cfg)
    name = "EXOT-" + a.size.upper()
    log(name + " config: " + json.dumps(size_cfg), logf)

    # --- stage 0: data
    t0 = time.time()
    seeds = [a.seed * 100000 + i for i in range(a.sequences)]
    with __import__("multiprocessing").get_context("fork").Pool(a.threads) as mp:
        seqs = mp.map(render_sequence, seeds, chunksize=4)
    pool = Pool(seqs)
    n_frames = sum(len(s["frames"]) for s in seqs)
    log("stage 0 (data): %d sequences, %d frames, %.0f s" % (len(seqs), n_frames, time.time() - t0), logf)

    model = exot_torch.ExotST(cfg)
    n_params = sum(p.numel() for p in model.parameters())
    log("parameters: %d" % n_params, logf)

    # --- stage 1: boxes
    t1 = time.time()
    head_names = ("cls_head.", "odin_cls.")
    trunk = [p for n, p in model.named_parameters() if not n.startswith(head_names)]
    opt = torch.optim.AdamW(trunk, lr=5e-4, weight_decay=1e-4)
    model.train()
    ema = None
    stage1_path = os.path.join(a.out, "stage1.pth")

    def save_stage1(step):
        torch.save({"model": model.state_dict(), "rng": rng.bit_generator.state, "step": step, "ema": ema},
                   stage1_path)

    steps1, lr_of = a.steps1, (lambda step: lr_at(step, a.steps1, 5e-4))
    if a.from_stage1:
        ck = torch.load(a.from_stage1)
        model.load_state_dict(ck["model"])
        rng.bit_generator.state = ck["rng"]
        ema = ck["ema"]
        steps1 = a.anneal
        # --anneal: from the checkpoint's place on the --steps1 schedule down to its floor, linearly
        lr0 = lr_at(ck["step"], a.steps1, 5e-4)
        lr_of = (lambda step: min(lr0 * (step + 1) / 20, lr0 + (5e-4 * 0.02 - lr0) * step / max(1, a.anneal)))
        log("stage 1 %s: loaded %s (after %d steps)" % ("annealed over %d steps from lr %.2e" % (a.anneal, lr0)
                                                        if a.anneal else "skipped", a.from_stage1, ck["step"]), logf)
    if a.init_exot:
        # a trained model's trunk and heads (its .exot file), for stage 2 on this run's data
        _, tensors = exot_format.read_exot(a.init_exot)
        sd = {n: torch.from_numpy(np.frombuffer(raw, np.dtype(dt)).reshape(shape).copy()) for n, dt, shape, raw in tensors}
        missing, unexpected = model.load_state_dict(sd, strict=False)
        if unexpected or [k for k in missing if not k.endswith("num_batches_tracked")]:
            raise SystemExit("train_demo: %s does not fit %s (missing %s, unexpected %s)" % (a.init_exot, name, missing, unexpected))
        steps1, ema = 0, np.full(4, float("nan"))
        log("stage 1 skipped: trunk and heads from %s" % a.init_exot, logf)
    for step in range(steps1):
        for g in opt.param_groups:
            g["lr"] = lr_of(step)
        b = batch(pool, rng, a.batch)
        out = run_model(model, b)
        pred = cxcywh_to_xyxy(out["boxes"])
        l_giou, iou = giou_loss(pred, b[3])
        l_l1 = F.l1_loss(pred, b[3])
        loss = 5 * l_l1 + 2 * l_giou
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(trunk, 1.0)
        opt.step()
        cur = np.array([loss.item(), l_l1.item(), l_giou.item(), iou.mean().item()])
        ema = cur if ema is None else 0.95 * ema + 0.05 * cur
        if step % 25 == 0 or step + 1 == steps1:
            log("stage 1 step %4d/%d  loss %.4f  L1 %.4f  GIoU %.4f  IoU %.3f  (%.0f s)" %
                (step, steps1, ema[0], ema[1], ema[2], ema[3], time.time() - t1), logf)
        if not a.from_stage1 and ((step + 1) % 500 == 0 or step + 1 == a.steps1):
            save_stage1(step + 1)
    stage1 = {"loss": float(ema[0]), "l1": float(ema[1]), "giou": float(ema[2]), "iou": float(ema[3]),
              "seconds": time.time() - t1}

    # --- stage 2: confidence and OOD heads on the frozen trunk
    t2 = time.time()
    for p in trunk:
        p.requires_grad_(False)
    heads = [p for n, p in model.named_parameters() if n.startswith(head_names)]
    opt = torch.optim.AdamW(heads, lr=1e-3, weight_decay=1e-4)
    model.eval()
    model.cls_head.train()
    model.odin_cls.train()
    ema = None
    for step in range(a.steps2):
        for g in opt.param_groups:
            g["lr"] = lr_at(step, a.steps2, 1e-3, warmup=20)
        b = batch(pool, rng, a.batch, neg_fraction=0.5)
        out = run_model(model, b)
        pos = b[5]
        l_cls = F.binary_cross_entropy_with_logits(out["cls_logit"], pos.float())
        f = out["ood_f"]
        l_ce = F.cross_entropy(f[pos], b[4][pos]) if pos.any() else f.sum() * 0
        # the exit score is max f: below zero without the target, above it with the target
        l_abs = F.softplus(f[~pos].max(1).values).mean() if (~pos).any() else f.sum() * 0
        l_pres = F.softplus(-f[pos].max(1).values).mean() if pos.any() else f.sum() * 0
        loss = l_cls + l_ce + l_abs + 0.5 * l_pres
        opt.zero_grad()
        loss.backward()
        opt.step()
        with torch.no_grad():
            acc_cls = ((out["cls_logit"] > 0) == pos).float().mean().item()
            acc_ood = (f[pos].argmax(1) == b[4][pos]).float().mean().item() if pos.any() else 0.0
        cur = np.array([loss.item(), l_cls.item(), l_ce.item(), l_abs.item(), l_pres.item(), acc_cls, acc_ood])
        ema = cur if ema is None else 0.95 * ema + 0.05 * cur
        if step % 25 == 0 or step + 1 == a.steps2:
            log("stage 2 step %4d/%d  loss %.4f  BCE %.4f  CE %.4f  absent %.4f  present %.4f  conf acc %.3f  "
                "class acc %.3f  (%.0f s)" % (step, a.steps2, *ema, time.time() - t2), logf)
    stage2 = {"loss": float(ema[0]), "bce": float(ema[1]), "ce": float(ema[2]), "absent": float(ema[3]),
              "present": float(ema[4]), "conf_acc": float(ema[5]), "class_acc": float(ema[6]),
              "seconds": time.time() - t2}

    # --- stage 3: export
    ckpt = os.path.join(a.out, "exot-%s.pth.tar" % a.size)
    torch.save({"net": model.export_state_dict(), "classes": demo_scenes.CLASSES}, ckpt)
    summary = {"config": size_cfg, "parameters": n_params, "stage1": stage1, "stage2": stage2,
               "data_seconds": t1 - t0}
    summary.update(export(a, ckpt, logf))
    total = time.time() - t_start
    summary["total_seconds"] = total
    with open(os.path.join(a.out, "train_summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    log("done in %.1f min: box loss %.4f (IoU %.3f), head loss %.4f (conf acc %.3f, class acc %.3f); wrote %s"
        % (total / 60, stage1["loss"], stage1["iou"], stage2["loss"], stage2["conf_acc"], stage2["class_acc"],
           os.path.join(a.out, "exot-%s.exot" % a.size)), logf)


if __name__ == "__main__":
    main()
