#!/usr/bin/python3
"""Synthetic conveyor-belt sequences for the demo model (tools/train_demo.py) and its held-out
test sets (data/demo/, data/demo_unseen/).

A hand camera looks down at a moving belt carrying plates and dishes of several classes
(`CLASSES`), with photographs (or generated floors) around the belt. Over a sequence the camera
follows the target plate loosely, pans away so that it leaves the view at any side, and comes
back; the zoom drifts, the light changes, the camera shakes and blurs, a hand may pass over the
plate. Every rendering choice is drawn per sequence (`draw_style`): frame size (320x240 to
1280x720), plate scale, belt texture, opacity and rails, light gradient and vignette, shadow
direction and softness, plate rotation and food texture, keystone perspective, motion blur,
colour and saturation, JPEG quality, shake, distractor plates (some of the target's own class),
start near a border. Every frame is annotated with the TREK-150 convention: `x,y,w,h` of the
visible part of the target in pixels, `-1,-1,-1,-1` while it is out of view.

    /usr/bin/python3 tools/demo_scenes.py --out data/demo_unseen --count 4 --seed 7001 --split unseen

writes SEQ/img/000001.jpg ..., SEQ/groundtruth_rect.txt and SEQ/class.txt per sequence.
Photographs come from Debian packages (mate-backgrounds, python3-skimage's data). Splits: `train`
(its photos, generated floors, belt styles noise/slats/stripes/woven), `test` (three photos the
training never sees), `unseen` (four other unseen photos and belt styles checker/mesh the
training never draws, lower belt opacity). data/demo/ was written by the generator as it was
before the per-sequence styles (fixed 320x240 frames; git history of this file).
"""
import argparse
import glob
import math
import os

import cv2
import numpy as np
from PIL import Image

CLASSES = ["white_salmon", "black_tuna", "green_maki", "red_tamago", "wood_board", "dotted_ebi", "yellow_bowl",
           "stone_onigiri"]

PHOTO_GLOBS = ["/usr/share/backgrounds/mate/nature/*.jpg", "/usr/share/backgrounds/mate/abstract/Elephants.jpg",
               "/usr/lib/python3/dist-packages/skimage/data/*.png", "/usr/lib/python3/dist-packages/skimage/data/*.jpg"]
# skimage images that are photographs of scenes or surfaces (the others are test patterns)
SKIMAGE_PHOTOS = {"astronaut", "coffee", "chelsea", "rocket", "hubble_deep_field", "motorcycle_left", "brick",
                  "grass", "gravel", "camera", "coins", "moon", "page", "text"}
TEST_PHOTOS = {"Garden", "coffee", "grass"}  # reserved for the held-out set data/demo
UNSEEN_PHOTOS = {"Dune", "Storm", "brick", "rocket"}  # reserved for the unseen-style set


def photo_paths():
    out = []
    for g in PHOTO_GLOBS:
        for p in sorted(glob.glob(g)):
            stem = os.path.splitext(os.path.basename(p))[0]
            if "skimage" in p and stem not in SKIMAGE_PHOTOS:
                continue
            out.append(p)
    return out


_PHOTO_CACHE = {}


def load_photos(split):
    """RGB photos, longest side 900 px; split 'train', 'test' or 'unseen' (disjoint)."""
    if split in _PHOTO_CACHE:
        return _PHOTO_CACHE[split]
    photos = []
    for p in photo_paths():
        stem = os.path.splitext(os.path.basename(p))[0]
        if _photo_split(stem) != split:
            continue
        try:
            im = np.asarray(Image.open(p).convert("RGB"))
        except OSError:
            continue
        s = 900.0 / max(im.shape[:2])
        if s < 1:
            im = cv2.resize(im, (int(im.shape[1] * s), int(im.shape[0] * s)), interpolation=cv2.INTER_AREA)
        photos.append(im)
    if not photos:
        raise SystemExit("demo_scenes: no photographs found; install mate-backgrounds and python3-skimage")
    _PHOTO_CACHE[split] = photos
    return photos


def smooth_noise(rng, n, scale, amp):
    """A smooth random curve of n samples: cubic interpolation of knots every `scale` samples."""
    knots = rng.normal(0, amp, n // scale + 4)
    t = np.arange(n) / scale
    i = np.floor(t).astype(int)
    f = t - i
    f = f * f * (3 - 2 * f)
    return knots[i] * (1 - f) + knots[i + 1] * f


# ---------------------------------------------------------------------------------------------
# Plates: RGBA sprites drawn at world scale, one design per class, varied per instance.

def _jitter(rng, rgb, amount=18):
    return tuple(int(np.clip(c + rng.integers(-amount, amount + 1), 0, 255)) for c in rgb)


def _wood(rng, h, w):
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    rings = np.sin((x * 0.08 + 3 * np.sin(y * 0.05 + rng.uniform(0, 6))) + rng.uniform(0, 6)) * 0.5 + 0.5
    base = np.array(_jitter(rng, (150, 100, 60)), np.float32)
    img = base[None, None, :] * (0.75 + 0.35 * rings[..., None])
    return np.clip(img + rng.normal(0, 6, img.shape), 0, 255).astype(np.uint8)


def _nigiri(img, rng, cx, cy, L, angle, topping, aa=cv2.LINE_AA):
    axes = (int(L * 0.5), int(L * 0.22))
    cv2.ellipse(img, (int(cx), int(cy)), axes, angle, 0, 360, (245, 245, 235, 255), -1, aa)
    top_axes = (int(L * 0.52), int(L * 0.17))
    cv2.ellipse(img, (int(cx), int(cy - L * 0.05)), top_axes, angle, 0, 360, topping + (255,), -1, aa)
    # fat lines on the topping
    for k in (-1, 0, 1):
        a = math.radians(angle)
        dx, dy = math.cos(a) * L * 0.15 * k, math.sin(a) * L * 0.15 * k
        p0 = (int(cx + dx - math.sin(a) * L * 0.1), int(cy - L * 0.05 + dy + math.cos(a) * L * 0.1))
        p1 = (int(cx + dx + math.sin(a) * L * 0.1), int(cy - L * 0.05 + dy - math.cos(a) * L * 0.1))
        cv2.line(img, p0, p1, tuple(min(255, c + 40) for c in topping) + (255,), max(1, int(L * 0.03)), aa)


def _maki(img, cx, cy, r, filling, aa=cv2.LINE_AA):
    cv2.circle(img, (int(cx), int(cy)), int(r), (25, 35, 25, 255), -1, aa)
    cv2.circle(img, (int(cx), int(cy)), int(r * 0.8), (240, 240, 232, 255), -1, aa)
    cv2.circle(img, (int(cx), int(cy)), int(r * 0.35), filling + (255,), -1, aa)


def make_plate(rng, cls, diameter):
    """RGBA sprite of class `cls`, about `diameter` px wide, with a soft shadow."""
    aspect = rng.uniform(0.75, 1.0)  # the camera sees round plates slightly foreshortened
    w = int(diameter)
    h = max(8, int(diameter * aspect))
    pad = 6
    img = np.zeros((h + 2 * pad, w + 2 * pad, 4), np.uint8)
    cx, cy = img.shape[1] / 2, img.shape[0] / 2
    ax = (w // 2, h // 2)
    aa = cv2.LINE_AA
    L = diameter * 0.42
    ang = int(rng.integers(-30, 30))
    name = CLASSES[cls]
    if name == "white_salmon":
        cv2.ellipse(img, (int(cx), int(cy)), ax, 0, 0, 360, _jitter(rng, (40, 70, 170)) + (255,), -1, aa)
        cv2.ellipse(img, (int(cx), int(cy)), (int(ax[0] * 0.85), int(ax[1] * 0.85)), 0, 0, 360,
                    _jitter(rng, (240, 240, 240), 8) + (255,), -1, aa)
        for k in (-1, 1):
            _nigiri(img, rng, cx + k * L * 0.3, cy + k * L * 0.25, L, ang, _jitter(rng, (250, 130, 80)))
    elif name == "black_tuna":
        cv2.rectangle(img, (pad, pad + 2), (pad + w - 1, pad + h - 3), _jitter(rng, (25, 20, 22), 8) + (255,), -1, aa)
        cv2.rectangle(img, (pad + 3, pad + 5), (pad + w - 4, pad + h - 6), _jitter(rng, (120, 20, 25)) + (255,), 2, aa)
        for k in (-1, 1):
            _nigiri(img, rng, cx + k * L * 0.32, cy, L * 0.9, 90 + ang // 3, _jitter(rng, (170, 25, 45)))
    elif name == "green_maki":
        cv2.ellipse(img, (int(cx), int(cy)), ax, 0, 0, 360, _jitter(rng, (60, 150, 70)) + (255,), -1, aa)
        cv2.ellipse(img, (int(cx), int(cy)), (int(ax[0] * 0.8), int(ax[1] * 0.8)), 0, 0, 360,
                    _jitter(rng, (110, 190, 110)) + (255,), 2, aa)
        for k in range(3):
            a = 2 * math.pi * k / 3 + rng.uniform(0, 1)
            _maki(img, cx + math.cos(a) * L * 0.35, cy + math.sin(a) * L * 0.3, L * 0.24, _jitter(rng, (70, 180, 60)))
    elif name == "red_tamago":
        cv2.ellipse(img, (int(cx), int(cy)), ax, 0, 0, 360, _jitter(rng, (200, 160, 40)) + (255,), -1, aa)
        cv2.ellipse(img, (int(cx), int(cy)), (int(ax[0] * 0.9), int(ax[1] * 0.9)), 0, 0, 360,
                    _jitter(rng, (185, 30, 30)) + (255,), -1, aa)
        for k in (-1, 1):
            _nigiri(img, rng, cx + k * L * 0.28, cy - k * L * 0.2, L, ang, _jitter(rng, (245, 215, 70)))
            cv2.line(img, (int(cx + k * L * 0.28), int(cy - k * L * 0.2 - L * 0.2)),
                     (int(cx + k * L * 0.28), int(cy - k * L * 0.2 + L * 0.15)), (20, 30, 20, 255), max(2, int(L * 0.1)), aa)
    elif name == "wood_board":
        board = _wood(rng, h - 8, w)
        img[pad + 4:pad + h - 4, pad:pad + w, :3] = board
        img[pad + 4:pad + h - 4, pad:pad + w, 3] = 255
        tops = [(250, 130, 80), (170, 25, 45), (245, 215, 70)]
        for k in (-1, 0, 1):
            _nigiri(img, rng, cx + k * L * 0.45, cy, L * 0.7, 90 + ang // 4, _jitter(rng, tops[k + 1]))
    elif name == "dotted_ebi":
        cv2.ellipse(img, (int(cx), int(cy)), ax, 0, 0, 360, _jitter(rng, (235, 235, 245), 8) + (255,), -1, aa)
        dot = _jitter(rng, (40, 60, 200))
        for _ in range(40):
            a, r = rng.uniform(0, 2 * math.pi), math.sqrt(rng.uniform(0.55, 0.9))
            cv2.circle(img, (int(cx + math.cos(a) * r * ax[0]), int(cy + math.sin(a) * r * ax[1])),
                       max(1, int(diameter * 0.03)), dot + (255,), -1, aa)
        for k in (-1, 1):
            _nigiri(img, rng, cx + k * L * 0.25, cy + k * L * 0.1, L, ang + 20, _jitter(rng, (250, 160, 120)))
    elif name == "yellow_bowl":
        cv2.ellipse(img, (int(cx), int(cy)), ax, 0, 0, 360, _jitter(rng, (230, 190, 40)) + (255,), -1, aa)
        cv2.ellipse(img, (int(cx), int(cy)), (int(ax[0] * 0.75), int(ax[1] * 0.75)), 0, 0, 360,
                    _jitter(rng, (120, 70, 30)) + (255,), -1, aa)
        for _ in range(6):
            a, r = rng.uniform(0, 2 * math.pi), rng.uniform(0, 0.5)
            cv2.circle(img, (int(cx + math.cos(a) * r * ax[0]), int(cy + math.sin(a) * r * ax[1])),
                       max(2, int(diameter * 0.06)), _jitter(rng, (90, 170, 60)) + (255,), -1, aa)
    else:  # stone_onigiri
        stone = np.clip(rng.normal(120, 25, (h, w, 1)) + np.array(_jitter(rng, (10, 10, 10), 10)), 0, 255)
        stone = cv2.GaussianBlur(stone.astype(np.uint8), (5, 5), 0)
        mask = np.zeros((h, w), np.uint8)
        cv2.ellipse(mask, (w // 2, h // 2), (w // 2, h // 2), 0, 0, 360, 255, -1, aa)
        img[pad:pad + h, pad:pad + w, :3] = np.repeat(stone[..., None] if stone.ndim == 2 else stone, 1, axis=2)
        img[pad:pad + h, pad:pad + w, 3] = mask
        s = L * 0.55
        tri = np.array([[cx, cy - s], [cx - s, cy + s * 0.8], [cx + s, cy + s * 0.8]], np.int32)
        cv2.fillPoly(img, [tri], (248, 248, 240, 255), aa)
        cv2.rectangle(img, (int(cx - s * 0.35), int(cy + s * 0.1)), (int(cx + s * 0.35), int(cy + s * 0.8)),
                      (15, 25, 15, 255), -1, aa)
    # the sprite's box: where the plate itself is opaque (before the shadow is added)
    ys, xs = np.nonzero(img[..., 3] > 127)
    box = (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)
    return img, box


# ---------------------------------------------------------------------------------------------
# Rendering styles: every choice of the renderer is drawn per sequence, from ranges that depend
# on the split, so that a model learns the plates and not one way of drawing them.

# frame sizes (w, h) with their weights: small frames are the common case on the robot
FRAME_SIZES = [((320, 240), 4), ((480, 360), 2), ((640, 360), 2), ((640, 480), 2), ((800, 600), 1),
               ((960, 540), 1), ((1280, 720), 1)]
# Scenes are drawn at most this wide and resized to the frame size: the training crops are
# resized to 64/128 px anyway, so a larger canvas would only cost rendering time.
RENDER_MAX_W = 480
BELT_STYLES = {"train": ["noise", "slats", "stripes", "woven"], "test": ["noise", "slats"],
               "unseen": ["checker", "mesh"]}
RAIL_STYLES = ["dark", "bright", "none", "wide"]


def _photo_split(stem):
    if stem in TEST_PHOTOS:
        return "test"
    if stem in UNSEEN_PHOTOS:
        return "unseen"
    return "train"


def procedural_background(rng, h, w):
    """A floor or table of random colours: a gradient, tiles or planks, blobs, noise."""
    c0 = np.array([rng.uniform(20, 235) for _ in range(3)], np.float32)
    c1 = np.array([rng.uniform(20, 235) for _ in range(3)], np.float32)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    a = rng.uniform(0, 2 * math.pi)
    g = (np.cos(a) * xx / w + np.sin(a) * yy / h)
    g = (g - g.min()) / max(1e-6, g.max() - g.min())
    img = c0 * (1 - g[..., None]) + c1 * g[..., None]
    kind = rng.integers(3)
    if kind == 0:  # tiles
        s = int(rng.integers(30, 120))
        img[(np.mod(xx, s) < 3) | (np.mod(yy, s) < 3)] *= 0.6
    elif kind == 1:  # planks
        s = int(rng.integers(25, 80))
        img *= (0.85 + 0.15 * np.sin(yy[..., None] / s * 2 * math.pi + rng.uniform(0, 6) +
                                     0.3 * np.sin(xx[..., None] * 0.01)))
    for _ in range(int(rng.integers(5, 40))):
        cv2.circle(img, (int(rng.integers(0, w)), int(rng.integers(0, h))), int(rng.integers(5, 60)),
                   tuple(float(v) for v in rng.uniform(0, 255, 3)), -1)
    img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.5, 3))
    return np.clip(img + rng.normal(0, rng.uniform(2, 12), (h, w, 1)), 0, 255).astype(np.uint8)


def draw_style(rng, split):
    """Every rendering choice of one sequence."""
    unseen = split == "unseen"
    sizes, weights = zip(*FRAME_SIZES)
    w = np.array(weights, np.float64)
    size = sizes[rng.choice(len(sizes), p=w / w.sum())]
    return {
        "size": size,
        "scale": rng.uniform(0.7, 1.45),  # plate size relative to the frame (1 = 70-110 px at 240 rows)
        "belt_style": BELT_STYLES[split][rng.integers(len(BELT_STYLES[split]))],
        "belt_opacity": rng.uniform(0.6, 1.0) if not unseen else rng.uniform(0.5, 0.8),
        "rails": RAIL_STYLES[rng.integers(len(RAIL_STYLES))],
        "procedural_bg": split == "train" and rng.uniform() < 0.35,
        "light_grad": rng.uniform(0, 0.4), "light_dir": rng.uniform(0, 2 * math.pi),
        "vignette": rng.uniform(0, 0.3), "gain_amp": rng.uniform(0.05, 0.25),
        "tint": rng.uniform(0.8, 1.2, 3), "saturation": rng.uniform(0.6, 1.3),
        "shadow": (rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(0.1, 0.7), int(rng.integers(1, 8)) * 2 + 1),
        "plate_rot": rng.uniform(-35, 35), "food_noise": rng.uniform(0, 14),
        "keystone": (rng.uniform(-0.15, 0.15), rng.uniform(-0.12, 0.12)),
        "blur": rng.uniform(0.2, 1.2), "jpeg": int(rng.integers(35, 96)),
        "shake": rng.uniform(0.3, 4.0), "noise": rng.uniform(1.0, 6.0),
        "n_others": int(rng.choice([0, 1, 1, 2, 2, 3])), "same_class_other": rng.uniform() < 0.35,
        "start_near_border": rng.uniform() < 0.4,
    }


def make_belt(rng, length, height, style):
    col = np.array(_jitter(rng, [(60, 62, 66), (40, 70, 60), (50, 60, 90), (90, 90, 85), (120, 60, 50),
                                 (30, 30, 32), (150, 150, 140)][rng.integers(7)], 25), np.float32)
    tex = col[None, None, :] + rng.normal(0, rng.uniform(2, 10), (height, length, 1)).astype(np.float32)
    kind = style["belt_style"]
    yy, xx = np.mgrid[0:height, 0:length]
    if kind == "slats":
        slat = int(rng.integers(25, 80))
        tex[:, np.mod(np.arange(length), slat) < int(rng.integers(1, 4))] *= rng.uniform(0.5, 0.8)
    elif kind == "stripes":
        s = int(rng.integers(8, 40))
        tex[np.mod(yy, s) < s // 3] *= rng.uniform(0.7, 1.25)
    elif kind == "woven":
        p = rng.uniform(4, 12)
        tex *= (1 + 0.12 * np.sin(xx / p)[..., None] * np.sin(yy / p)[..., None])
    elif kind == "checker":
        s = int(rng.integers(15, 45))
        tex[((xx // s) + (yy // s)) % 2 == 0] *= rng.uniform(0.6, 0.8)
    elif kind == "mesh":
        s = int(rng.integers(8, 20))
        tex[(np.mod(xx, s) < s // 2) & (np.mod(yy, s) < s // 2)] *= rng.uniform(0.4, 0.7)
    for _ in range(int(length / rng.uniform(40, 160))):  # stains and crumbs move with the belt
        cv2.circle(tex, (int(rng.integers(0, length)), int(rng.integers(0, height))), int(rng.integers(2, 9)),
                   tuple(float(v) for v in col * rng.uniform(0.6, 1.4)), -1)
    rails = style["rails"]
    if rails != "none":
        rw = 3 if rails != "wide" else int(rng.integers(8, 18))
        f = 0.5 if rails != "bright" else 1.7
        tex[:rw] *= f
        tex[-rw:] *= f
    return np.clip(tex, 0, 255).astype(np.uint8)


def restyle_plate(rng, sprite, style):
    """Rotates a plate sprite and roughens its food texture; returns it with its opaque box."""
    h, w = sprite.shape[:2]
    ang = style["plate_rot"] + rng.uniform(-10, 10)
    d = int(math.ceil(math.hypot(h, w))) + 4
    M = cv2.getRotationMatrix2D((w / 2, h / 2), ang, 1.0)
    M[:, 2] += ((d - w) / 2, (d - h) / 2)
    out = cv2.warpAffine(sprite, M, (d, d), flags=cv2.INTER_LINEAR, borderValue=(0, 0, 0, 0))
    rgb = out[..., :3].astype(np.float32) * rng.uniform(0.85, 1.15, 3)
    rgb += rng.normal(0, style["food_noise"], rgb.shape[:2] + (1,))
    out[..., :3] = np.clip(rgb, 0, 255).astype(np.uint8)
    ys, xs = np.nonzero(out[..., 3] > 127)
    return out, (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)


def make_hand(rng, size):
    """An occluding hand/arm: a skin-coloured rounded blob with fingers, RGBA."""
    s = int(size)
    img = np.zeros((s * 2, s, 4), np.uint8)
    skin = _jitter(rng, (215, 170, 140), 25) + (255,)
    cv2.ellipse(img, (s // 2, s // 2 + s // 6), (s // 3, s // 3), 0, 0, 360, skin, -1, cv2.LINE_AA)
    for k in range(4):
        x = int(s * (0.25 + 0.17 * k))
        cv2.line(img, (x, s // 2), (x, int(s * 0.08)), skin, max(2, s // 10), cv2.LINE_AA)
    cv2.rectangle(img, (s // 4, s // 2), (3 * s // 4, 2 * s - 1), skin, -1, cv2.LINE_AA)
    return img


def paste(dst, sprite, x, y):
    """Alpha-blend sprite (RGBA) into dst (float32 RGB) with its top-left at integer (x, y)."""
    h, w = sprite.shape[:2]
    x, y = int(x), int(y)
    x0, y0 = max(x, 0), max(y, 0)
    x1, y1 = min(x + w, dst.shape[1]), min(y + h, dst.shape[0])
    if x1 <= x0 or y1 <= y0:
        return
    s = sprite[y0 - y:y1 - y, x0 - x:x1 - x]
    a = s[..., 3:4].astype(np.float32) / 255.0
    dst[y0:y1, x0:x1] = dst[y0:y1, x0:x1] * (1 - a) + s[..., :3].astype(np.float32) * a


def shadow_of(sprite, strength=0.45, blur=9):
    a = cv2.GaussianBlur(sprite[..., 3], (blur, blur), blur / 2.2)
    sh = np.zeros_like(sprite)
    sh[..., 3] = (a.astype(np.float32) * strength).astype(np.uint8)
    return sh


class Sequence:
    """One generated sequence; frame(t) renders frame t, boxes[t] is its annotation (frame pixels)."""

    def __init__(self, seed, n_frames=150, split="train", exits=None, size=None, render_max_w=RENDER_MAX_W):
        rng = np.random.default_rng(seed)
        self.rng_seed = seed
        self.n = n_frames
        st = draw_style(rng, split)
        if size is not None:
            st["size"] = tuple(size)
        self.style = st
        self.W, self.H = st["size"]
        # render scale: frames are drawn at (rw, rh) and resized to (W, H) when written
        self.r = min(1.0, render_max_w / self.W)
        self.rw, self.rh = int(round(self.W * self.r)), int(round(self.H * self.r))
        # world -> frame scale: plates are 70-110 world px, ~ a third of 240 rows at scale 1
        self.k = self.H / 240.0 * st["scale"]
        W, H = self.W, self.H
        self.world_h = 520
        self.world_w = 2600
        if st["procedural_bg"]:
            tiled = procedural_background(rng, self.world_h, self.world_w)
        else:
            photos = load_photos(split)
            photo = photos[rng.integers(len(photos))]
            scale = max(self.world_h / photo.shape[0], 1.0) * rng.uniform(1.0, 1.6)
            ph = cv2.resize(photo, (int(photo.shape[1] * scale) + 1, int(photo.shape[0] * scale) + 1))
            reps = int(math.ceil(self.world_w / ph.shape[1])) + 1
            tiled = np.concatenate([ph if k % 2 == 0 else ph[:, ::-1] for k in range(reps)], axis=1)
        oy = rng.integers(0, tiled.shape[0] - self.world_h + 1)
        self.world = tiled[oy:oy + self.world_h, :self.world_w].astype(np.float32)
        self.belt_h = int(rng.integers(230, 300))
        self.belt_y = (self.world_h - self.belt_h) // 2 + int(rng.integers(-20, 21))
        self.belt = make_belt(rng, 1200, self.belt_h, st)
        self.speed = rng.uniform(0.6, 2.5) * rng.choice([-1, 1])  # belt px per frame

        self.cls = int(rng.integers(len(CLASSES)))
        diam = rng.uniform(70, 110)
        dx_s, dy_s, s_str, s_blur = st["shadow"]
        self.shadow_off = (int(dx_s), int(dy_s))
        self.sprite, self.sprite_box = restyle_plate(rng, make_plate(rng, self.cls, diam)[0], st)
        self.shadow = shadow_of(self.sprite, s_str, s_blur)
        sh, sw = self.sprite.shape[:2]
        self.plate_y = self.belt_y + self.belt_h / 2 - sh / 2 + rng.uniform(-0.2, 0.2) * (self.belt_h - sh)
        self.plate_x0 = int(self.world_w // 2 - sw // 2)
        # other plates on the belt, at least 1.6 plate widths away; some of the target's class
        self.others = []
        sides = [-1, 1, -1, 1]
        for j in range(st["n_others"]):
            same = st["same_class_other"] and j == 0
            c = self.cls if same else int((self.cls + rng.integers(1, len(CLASSES))) % len(CLASSES))
            spr, _ = restyle_plate(rng, make_plate(rng, c, rng.uniform(70, 110))[0], st)
            dx = sides[j] * (rng.uniform(1.6, 2.6) + 2.2 * (j // 2)) * diam
            dy = rng.uniform(-0.25, 0.25) * self.belt_h
            self.others.append((spr, shadow_of(spr, s_str, s_blur), dx, dy))
        # a plate of another class for the "different plate where the target was" negatives
        c = int((self.cls + rng.integers(1, len(CLASSES))) % len(CLASSES))
        self.substitute, _ = restyle_plate(rng, make_plate(rng, c, diam)[0], st)

        # Where the target is in the frame over time: wandering, with exits at any side
        n = n_frames
        u = W / 2 + smooth_noise(rng, n, 25, W * 0.15)
        v = H / 2 + smooth_noise(rng, n, 30, H * 0.12)
        if st["start_near_border"]:
            # starts near a border and drifts to the middle over ~20 frames
            side = rng.integers(4)
            du = [-0.36 * W, 0.36 * W, 0, 0][side] + rng.uniform(-0.05, 0.05) * W
            dv = [0, 0, -0.33 * H, 0.33 * H][side] + rng.uniform(-0.05, 0.05) * H
            decay = np.exp(-np.arange(n) / rng.uniform(10, 30))
            u = u + du * decay
            v = v + dv * decay
        self.zoom = np.clip(1.0 + smooth_noise(rng, n, 40, 0.12), 0.75, 1.35) * self.k
        n_exits = exits if exits is not None else int(rng.choice([0, 1, 1, 2]))
        self.exit_spans = []
        for j in range(n_exits):
            start = int(n * (0.2 + 0.5 * j / max(n_exits, 1)) + rng.integers(0, n // 8))
            out_len = int(rng.integers(12, 35))
            ramp = int(rng.integers(4, 14))
            if start + 2 * ramp + out_len >= n - 5:
                continue
            a = rng.uniform(0, 2 * math.pi)  # any side, corners included
            ca, sa = math.cos(a), math.sin(a)
            far_u = (W / 2 + diam * self.k * 1.4) / max(abs(ca), 1e-3)
            far_v = (H / 2 + diam * self.k * 1.4) / max(abs(sa), 1e-3)
            far = min(far_u, far_v) * 1.1
            t = np.arange(n)
            up = np.clip((t - start) / ramp, 0, 1)
            down = np.clip((t - (start + ramp + out_len)) / ramp, 0, 1)
            prof = up * up * (3 - 2 * up) - down * down * (3 - 2 * down)
            u = u + prof * far * ca
            v = v + prof * far * sa
            self.exit_spans.append((start, start + 2 * ramp + out_len))
        self.u, self.v = u, v
        self.shake = np.stack([smooth_noise(rng, n, 2, st["shake"]), smooth_noise(rng, n, 2, st["shake"])], 1)
        self.gain = np.clip(1.0 + smooth_noise(rng, n, 35, st["gain_amp"]), 0.5, 1.5)
        kx, ky = st["keystone"]
        src = np.float32([[0, 0], [W, 0], [W, H], [0, H]])
        dst = np.float32([[kx * W, ky * H], [W - kx * W, -ky * H], [W + kx * W, H + ky * H], [-kx * W, H - ky * H]])
        dst = dst * 0.5 + src * 0.5  # half of the corner offsets: a mild keystone
        self.P = cv2.getPerspectiveTransform(src, dst).astype(np.float64)
        self.hand = make_hand(rng, rng.uniform(50, 80) * self.k)
        self.occlusions = []
        if rng.uniform() < 0.6:
            stt = int(rng.integers(10, max(11, n - 40)))
            self.occlusions.append((stt, int(rng.integers(15, 35)), rng.choice([-1, 1]), rng.uniform(-0.3, 0.3)))
        self.seed_noise = int(rng.integers(1 << 30))
        self.boxes = [self._box(t) for t in range(n)]

    def _world_to_frame(self, t):
        """3x3 world -> output frame map: keystone P after frame = z * (world - origin)."""
        z = float(self.zoom[t])
        sh, sw = self.sprite.shape[:2]
        px = self.plate_x0 + round(self.speed * t)
        cx_w, cy_w = px + sw / 2, self.plate_y + sh / 2
        ox = cx_w - self.u[t] / z + self.shake[t, 0]
        oy = cy_w - self.v[t] / z + self.shake[t, 1]
        A = np.array([[z, 0, -z * ox], [0, z, -z * oy], [0, 0, 1]], np.float64)
        return self.P @ A, px

    def _box(self, t):
        T, px = self._world_to_frame(t)
        bx0, by0, bx1, by1 = self.sprite_box
        py = round(self.plate_y)
        c = np.array([[px + bx0, py + by0, 1], [px + bx1, py + by0, 1], [px + bx1, py + by1, 1],
                      [px + bx0, py + by1, 1]], np.float64) @ T.T
        c = c[:, :2] / c[:, 2:]
        x0, y0 = c[:, 0].min(), c[:, 1].min()
        x1, y1 = c[:, 0].max(), c[:, 1].max()
        self._full_area = (x1 - x0) * (y1 - y0)
        cx0, cy0 = max(x0, 0.0), max(y0, 0.0)
        cx1, cy1 = min(x1, float(self.W)), min(y1, float(self.H))
        if cx1 - cx0 < 3 * self.W / 320 or cy1 - cy0 < 3 * self.H / 240:
            return None
        return (cx0, cy0, cx1 - cx0, cy1 - cy0)

    def visible_fraction(self, t):
        b = self.boxes[t]
        if b is None:
            return 0.0
        self._box(t)
        return b[2] * b[3] / max(self._full_area, 1e-6)

    def render(self, t, with_target=True, substitute=False, cover=False):
        """Frame t at the render size (rw, rh), RGB uint8. substitute: another plate where the
        target is; cover: an occluder hiding the whole target."""
        T, px = self._world_to_frame(t)
        S = np.diag([self.r, self.r, 1.0])
        T = S @ T
        # the world region the frame sees: the frame corners mapped back, plus a margin
        inv = np.linalg.inv(T)
        c = np.array([[0, 0, 1], [self.rw, 0, 1], [self.rw, self.rh, 1], [0, self.rh, 1]], np.float64) @ inv.T
        c = c[:, :2] / c[:, 2:]
        x0, y0 = int(math.floor(c[:, 0].min())) - 4, int(math.floor(c[:, 1].min())) - 4
        x1, y1 = int(math.ceil(c[:, 0].max())) + 4, int(math.ceil(c[:, 1].max())) + 4
        region = np.zeros((y1 - y0, x1 - x0, 3), np.float32)
        sx0, sy0 = max(x0, 0), max(y0, 0)
        sx1, sy1 = min(x1, self.world_w), min(y1, self.world_h)
        if sx1 > sx0 and sy1 > sy0:
            region[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0] = self.world[sy0:sy1, sx0:sx1]
        by0, by1 = max(self.belt_y, y0), min(self.belt_y + self.belt_h, y1)
        if by1 > by0:
            cols = (np.arange(x0, x1) - round(self.speed * t)) % self.belt.shape[1]
            a = self.style["belt_opacity"]
            band = region[by0 - y0:by1 - y0]
            region[by0 - y0:by1 - y0] = a * self.belt[by0 - self.belt_y:by1 - self.belt_y][:, cols] + (1 - a) * band
        py = int(round(self.plate_y))
        sdx, sdy = self.shadow_off
        for spr, shd, dx, dy in self.others:
            ox_i, oy_i = int(px + dx) - x0, int(py + dy) - y0
            paste(region, shd, ox_i + sdx, oy_i + sdy)
            paste(region, spr, ox_i, oy_i)
        if with_target or substitute:
            spr = self.sprite if not substitute else self.substitute
            paste(region, shadow_of(spr, self.style["shadow"][2], self.style["shadow"][3]) if substitute else self.shadow,
                  px - x0 + sdx, py - y0 + sdy)
            paste(region, spr, px - x0, py - y0)
        Tr = T @ np.array([[1, 0, x0], [0, 1, y0], [0, 0, 1]], np.float64)
        img = cv2.warpPerspective(region, Tr, (self.rw, self.rh), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        b = self.boxes[t]
        if b is not None:
            bx, by, bw, bh = [q * self.r for q in b]
            for st, ln, d, off in self.occlusions:
                if st <= t < st + ln:
                    f = (t - st) / ln
                    hx = bx + bw / 2 + d * (f - 0.5) * 2.2 * bw - self.hand.shape[1] * self.r / 2
                    hy = by + bh * (0.5 + off) - self.hand.shape[0] * self.r * 0.25
                    hand = cv2.resize(self.hand, None, fx=self.r, fy=self.r) if self.r < 1 else self.hand
                    paste(img, hand, hx, hy)
            if cover:
                # a box, cloth or arm over the whole plate: a flat patch with a soft edge
                m = 0.15
                occ = np.zeros((int(bh * (1 + 2 * m)) + 2, int(bw * (1 + 2 * m)) + 2, 4), np.uint8)
                occ[..., :3] = np.array(_jitter(np.random.default_rng(self.seed_noise + t), (150, 130, 120), 90))
                occ[..., 3] = 255
                paste(img, occ, bx - bw * m, by - bh * m)
        # camera motion blur along the motion, light, colour, noise
        speed, ang = 0.0, 0.0
        if t > 0:
            du, dv = self.u[t] - self.u[t - 1], self.v[t] - self.v[t - 1]
            speed, ang = math.hypot(du, dv) * self.r, math.degrees(math.atan2(dv, du))
        k = int(min(11, speed * 0.6 * self.style["blur"]))
        if k >= 2:
            ker = np.zeros((k, k), np.float32)
            ker[k // 2, :] = 1.0 / k
            R = cv2.getRotationMatrix2D(((k - 1) / 2, (k - 1) / 2), -ang, 1.0)
            ker = cv2.warpAffine(ker, R, (k, k))
            ker /= max(ker.sum(), 1e-6)
            img = cv2.filter2D(img, -1, ker)
        st = self.style
        yy = np.linspace(-1, 1, self.rh, dtype=np.float32)[:, None, None]
        xx = np.linspace(-1, 1, self.rw, dtype=np.float32)[None, :, None]
        light = float(self.gain[t]) * (1 - st["vignette"] * (yy * yy + xx * xx) / 2) * \
            (1 + st["light_grad"] * (math.cos(st["light_dir"]) * xx + math.sin(st["light_dir"]) * yy) / 2)
        img = img * light * st["tint"][None, None, :].astype(np.float32)
        grey = img.mean(2, keepdims=True)
        img = grey + (img - grey) * st["saturation"]
        rng = np.random.default_rng(self.seed_noise + t)
        img += rng.normal(0, st["noise"], ((self.rh + 1) // 2, (self.rw + 1) // 2, 1)).astype(np.float32) \
            .repeat(2, 0).repeat(2, 1)[:self.rh, :self.rw]
        return np.clip(img, 0, 255).astype(np.uint8)

    def frame(self, t, with_target=True):
        """Frame t at the frame size (W, H), RGB uint8."""
        im = self.render(t, with_target)
        if (self.rw, self.rh) != (self.W, self.H):
            im = cv2.resize(im, (self.W, self.H), interpolation=cv2.INTER_LINEAR)
        return im


def jpeg_roundtrip(im, quality):
    """The compression artefacts of a camera stream: RGB uint8 through JPEG at `quality`."""
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(im, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    return cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def write_sequence(seq, folder, quality=None):
    os.makedirs(os.path.join(folder, "img"), exist_ok=True)
    q = seq.style["jpeg"] if quality is None else quality
    with open(os.path.join(folder, "groundtruth_rect.txt"), "w") as gt:
        for t in range(seq.n):
            im = seq.frame(t)
            cv2.imwrite(os.path.join(folder, "img", "%06d.jpg" % (t + 1)), cv2.cvtColor(im, cv2.COLOR_RGB2BGR),
                        [cv2.IMWRITE_JPEG_QUALITY, int(q)])
            b = seq.boxes[t]
            gt.write("-1,-1,-1,-1\n" if b is None else "%.1f,%.1f,%.1f,%.1f\n" % b)
    with open(os.path.join(folder, "class.txt"), "w") as f:
        f.write(CLASSES[seq.cls] + "\n")


def main():
    ap = argparse.ArgumentParser(description="write generated belt sequences in the TREK-150 layout")
    ap.add_argument("--out", required=True)
    ap.add_argument("--count", type=int, default=3)
    ap.add_argument("--seed", type=int, default=9001)
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--split", choices=["train", "test", "unseen"], default="test")
    ap.add_argument("--sizes", default="", help="frame sizes WxH,WxH,... cycled over the sequences "
                    "(default: drawn per sequence)")
    a = ap.parse_args()
    sizes = [tuple(int(v) for v in s.split("x")) for s in a.sizes.split(",") if s]
    for i in range(a.count):
        # every held-out sequence has at least one exit, so the exit metrics have both classes
        seq = Sequence(a.seed + i, a.frames, a.split, exits=1 + i % 2, size=sizes[i % len(sizes)] if sizes else None)
        name = "belt-%02d-%s" % (i + 1, CLASSES[seq.cls])
        write_sequence(seq, os.path.join(a.out, name))
        absent = sum(b is None for b in seq.boxes)
        print("%s: %dx%d, %d frames, %d out of view" % (name, seq.W, seq.H, seq.n, absent))


if __name__ == "__main__":
    main()
