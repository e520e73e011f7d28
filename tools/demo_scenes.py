#!/usr/bin/python3
"""Synthetic conveyor-belt sequences for the demo model (tools/train_demo.py) and its held-out
test set (data/demo/).

A hand camera looks down at a moving belt carrying plates and dishes of several classes
(`CLASSES`), with photographs around the belt. Over a sequence the camera follows the target
plate loosely, pans away so that it leaves the view, and comes back; the zoom drifts, the
light changes, the camera shakes and blurs, and a hand may pass over the plate. Every frame
is annotated with the TREK-150 convention: `x,y,w,h` of the visible part of the target in
pixels, `-1,-1,-1,-1` while it is out of view.

    /usr/bin/python3 tools/demo_scenes.py --out data/demo --count 3 --seed 9001 [--frames 150]

writes SEQ/img/000001.jpg ..., SEQ/groundtruth_rect.txt and SEQ/class.txt per sequence.
Photographs come from Debian packages (mate-backgrounds, python3-skimage's data); the same
script with a training seed draws the training sequences, from a disjoint set of photos.
"""
import argparse
import glob
import math
import os

import cv2
import numpy as np
from PIL import Image

FRAME_W, FRAME_H = 320, 240
CLASSES = ["white_salmon", "black_tuna", "green_maki", "red_tamago", "wood_board", "dotted_ebi", "yellow_bowl",
           "stone_onigiri"]

PHOTO_GLOBS = ["/usr/share/backgrounds/mate/nature/*.jpg", "/usr/share/backgrounds/mate/abstract/Elephants.jpg",
               "/usr/lib/python3/dist-packages/skimage/data/*.png", "/usr/lib/python3/dist-packages/skimage/data/*.jpg"]
# skimage images that are photographs of scenes or surfaces (the others are test patterns)
SKIMAGE_PHOTOS = {"astronaut", "coffee", "chelsea", "rocket", "hubble_deep_field", "motorcycle_left", "brick",
                  "grass", "gravel", "camera", "coins", "moon", "page", "text"}
TEST_PHOTOS = {"Garden", "coffee", "grass"}  # reserved for the held-out set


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
    """RGB photos, longest side 900 px; split 'train' or 'test' (disjoint)."""
    if split in _PHOTO_CACHE:
        return _PHOTO_CACHE[split]
    photos = []
    for p in photo_paths():
        stem = os.path.splitext(os.path.basename(p))[0]
        if (stem in TEST_PHOTOS) != (split == "test"):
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
# Belt and world.

def make_belt(rng, length, height):
    base = np.array(_jitter(rng, [(60, 62, 66), (40, 70, 60), (50, 60, 90), (90, 90, 85)][rng.integers(4)], 12),
                    np.float32)
    tex = base[None, None, :] + rng.normal(0, 7, (height, length, 1)).astype(np.float32)
    slat = int(rng.integers(30, 70))
    for x in range(0, length, slat):
        tex[:, x:x + 2] *= 0.6
    for _ in range(int(length / 80)):  # stains and crumbs move with the belt
        cx, cy = rng.integers(0, length), rng.integers(0, height)
        r = int(rng.integers(2, 9))
        cv2.circle(tex, (int(cx), int(cy)), r, tuple(float(v) for v in base * rng.uniform(0.6, 1.4)), -1)
    tex[:3] *= 0.5
    tex[-3:] *= 0.5
    return np.clip(tex, 0, 255).astype(np.uint8)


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
    x0, y0 = max(x, 0), max(y, 0)
    x1, y1 = min(x + w, dst.shape[1]), min(y + h, dst.shape[0])
    if x1 <= x0 or y1 <= y0:
        return
    s = sprite[y0 - y:y1 - y, x0 - x:x1 - x]
    a = s[..., 3:4].astype(np.float32) / 255.0
    dst[y0:y1, x0:x1] = dst[y0:y1, x0:x1] * (1 - a) + s[..., :3].astype(np.float32) * a


def shadow_of(sprite):
    a = cv2.GaussianBlur(sprite[..., 3], (9, 9), 4)
    sh = np.zeros_like(sprite)
    sh[..., 3] = (a.astype(np.float32) * 0.45).astype(np.uint8)
    return sh


class Sequence:
    """One generated sequence; frame(t) renders frame t, boxes[t] is its annotation."""

    def __init__(self, seed, n_frames=150, split="train", exits=None):
        rng = np.random.default_rng(seed)
        self.rng_seed = seed
        self.n = n_frames
        photos = load_photos(split)
        self.world_h = 520
        self.world_w = 2600
        photo = photos[rng.integers(len(photos))]
        scale = max(self.world_h / photo.shape[0], 1.0) * rng.uniform(1.0, 1.6)
        ph = cv2.resize(photo, (int(photo.shape[1] * scale) + 1, int(photo.shape[0] * scale) + 1))
        reps = int(math.ceil(self.world_w / ph.shape[1])) + 1
        tiled = np.concatenate([ph if k % 2 == 0 else ph[:, ::-1] for k in range(reps)], axis=1)
        oy = rng.integers(0, tiled.shape[0] - self.world_h + 1)
        self.world = tiled[oy:oy + self.world_h, :self.world_w].astype(np.float32)
        self.belt_h = int(rng.integers(230, 300))
        self.belt_y = (self.world_h - self.belt_h) // 2 + int(rng.integers(-20, 21))
        self.belt = make_belt(rng, 1200, self.belt_h)
        self.speed = rng.uniform(0.6, 2.5) * rng.choice([-1, 1])  # belt px per frame

        self.cls = int(rng.integers(len(CLASSES)))
        diam = rng.uniform(70, 110)
        self.sprite, self.sprite_box = make_plate(rng, self.cls, diam)
        self.shadow = shadow_of(self.sprite)
        sh, sw = self.sprite.shape[:2]
        self.plate_y = self.belt_y + self.belt_h / 2 - sh / 2 + rng.uniform(-0.2, 0.2) * (self.belt_h - sh)
        # the target starts near the world's middle and is carried by the belt
        self.plate_x0 = int(self.world_w // 2 - sw // 2)
        # other plates on the belt, at least 1.6 plate widths away, of other classes
        self.others = []
        for side in (-1, 1):
            if rng.uniform() < 0.6:
                c = int((self.cls + rng.integers(1, len(CLASSES))) % len(CLASSES))
                spr, _ = make_plate(rng, c, rng.uniform(70, 110))
                dx = side * rng.uniform(1.6, 2.6) * diam
                dy = rng.uniform(-0.25, 0.25) * self.belt_h
                self.others.append((spr, shadow_of(spr), dx, dy))

        # Where the target is in the frame over time: wandering near the middle, with exits.
        n = n_frames
        u = FRAME_W / 2 + smooth_noise(rng, n, 25, FRAME_W * 0.15)
        v = FRAME_H / 2 + smooth_noise(rng, n, 30, FRAME_H * 0.12)
        self.zoom = np.clip(1.0 + smooth_noise(rng, n, 40, 0.12), 0.75, 1.35)
        n_exits = exits if exits is not None else int(rng.choice([0, 1, 1, 2]))
        self.exit_spans = []
        for k in range(n_exits):
            start = int(n * (0.2 + 0.5 * k / max(n_exits, 1)) + rng.integers(0, n // 8))
            out_len = int(rng.integers(12, 35))
            ramp = int(rng.integers(6, 14))
            if start + 2 * ramp + out_len >= n - 5:
                continue
            horizontal = rng.uniform() < 0.7
            side = rng.choice([-1, 1])
            far = (FRAME_W if horizontal else FRAME_H) / 2 + diam * 1.4
            delta = np.zeros(n)
            t = np.arange(n)
            up = np.clip((t - start) / ramp, 0, 1)
            down = np.clip((t - (start + ramp + out_len)) / ramp, 0, 1)
            prof = up * up * (3 - 2 * up) - down * down * (3 - 2 * down)
            delta += prof * far * side
            if horizontal:
                u = u + delta
            else:
                v = v + delta
            self.exit_spans.append((start, start + 2 * ramp + out_len))
        self.u, self.v = u, v
        self.shake = np.stack([smooth_noise(rng, n, 2, 1.5), smooth_noise(rng, n, 2, 1.5)], 1)
        self.gain = np.clip(1.0 + smooth_noise(rng, n, 35, 0.18), 0.55, 1.45)
        self.tint = rng.uniform(0.9, 1.1, 3)
        self.noise_sigma = rng.uniform(1.5, 5.0)
        # occlusions by a hand: (start, length, direction)
        self.hand = make_hand(rng, rng.uniform(50, 80))
        self.occlusions = []
        if rng.uniform() < 0.6:
            st = int(rng.integers(10, max(11, n - 40)))
            self.occlusions.append((st, int(rng.integers(15, 35)), rng.choice([-1, 1]), rng.uniform(-0.3, 0.3)))
        self.seed_noise = int(rng.integers(1 << 30))
        self.boxes = [self._box(t) for t in range(n)]

    def _camera(self, t):
        """world -> frame affine: frame = z * (world - origin)."""
        z = float(self.zoom[t])
        sh, sw = self.sprite.shape[:2]
        px = self.plate_x0 + round(self.speed * t)
        cx_w, cy_w = px + sw / 2, self.plate_y + sh / 2
        ox = cx_w - self.u[t] / z + self.shake[t, 0]
        oy = cy_w - self.v[t] / z + self.shake[t, 1]
        return z, ox, oy, px

    def _box(self, t):
        z, ox, oy, px = self._camera(t)
        bx0, by0, bx1, by1 = self.sprite_box
        x0 = z * (px + bx0 - ox)
        y0 = z * (round(self.plate_y) + by0 - oy)
        x1 = z * (px + bx1 - ox)
        y1 = z * (round(self.plate_y) + by1 - oy)
        cx0, cy0 = max(x0, 0.0), max(y0, 0.0)
        cx1, cy1 = min(x1, float(FRAME_W)), min(y1, float(FRAME_H))
        if cx1 - cx0 < 3 or cy1 - cy0 < 3:
            return None
        return (cx0, cy0, cx1 - cx0, cy1 - cy0)

    def visible_fraction(self, t):
        b = self.boxes[t]
        if b is None:
            return 0.0
        z = float(self.zoom[t])
        bx0, by0, bx1, by1 = self.sprite_box
        return b[2] * b[3] / (z * z * (bx1 - bx0) * (by1 - by0))

    def frame(self, t, with_target=True):
        z, ox, oy, px = self._camera(t)
        # the world region the frame sees, plus a margin for the warp
        vw, vh = FRAME_W / z + 4, FRAME_H / z + 4
        x0, y0 = int(math.floor(ox)) - 2, int(math.floor(oy)) - 2
        x1, y1 = int(math.ceil(ox + vw)) + 2, int(math.ceil(oy + vh)) + 2
        region = np.zeros((y1 - y0, x1 - x0, 3), np.float32)
        # photo
        sx0, sy0 = max(x0, 0), max(y0, 0)
        sx1, sy1 = min(x1, self.world_w), min(y1, self.world_h)
        if sx1 > sx0 and sy1 > sy0:
            region[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0] = self.world[sy0:sy1, sx0:sx1]
        # belt band: texture columns shifted with the belt
        by0, by1 = max(self.belt_y, y0), min(self.belt_y + self.belt_h, y1)
        if by1 > by0:
            cols = (np.arange(x0, x1) - round(self.speed * t)) % self.belt.shape[1]
            region[by0 - y0:by1 - y0] = self.belt[by0 - self.belt_y:by1 - self.belt_y][:, cols]
        py = int(round(self.plate_y))
        for spr, shd, dx, dy in self.others:
            ox_i, oy_i = int(px + dx) - x0, int(py + dy) - y0
            paste(region, shd, ox_i + 4, oy_i + 5)
            paste(region, spr, ox_i, oy_i)
        if with_target:
            paste(region, self.shadow, px - x0 + 4, py - y0 + 5)
            paste(region, self.sprite, px - x0, py - y0)
        M = np.array([[z, 0, -z * (ox - x0)], [0, z, -z * (oy - y0)]], np.float32)
        img = cv2.warpAffine(region, M, (FRAME_W, FRAME_H), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        # a hand passing over the plate
        for st, ln, d, off in self.occlusions:
            if st <= t < st + ln and self.boxes[t] is not None:
                b = self.boxes[t]
                f = (t - st) / ln
                hx = b[0] + b[2] / 2 + d * (f - 0.5) * 2.2 * b[2] - self.hand.shape[1] / 2
                hy = b[1] + b[3] * (0.5 + off) - self.hand.shape[0] * 0.25
                paste(img, self.hand, int(hx), int(hy))
        # camera motion blur, light, noise
        speed = 0.0
        if t > 0:
            speed = math.hypot(self.u[t] - self.u[t - 1], self.v[t] - self.v[t - 1])
        k = int(min(9, speed * 0.6))
        if k >= 2:
            ker = np.zeros((k, k), np.float32)
            ker[k // 2, :] = 1.0 / k
            img = cv2.filter2D(img, -1, ker)
        yy = np.linspace(-1, 1, FRAME_H, dtype=np.float32)[:, None, None]
        img = img * (float(self.gain[t]) * (1 - 0.12 * yy * yy)) * self.tint[None, None, :].astype(np.float32)
        rng = np.random.default_rng(self.seed_noise + t)
        img += rng.normal(0, self.noise_sigma, (FRAME_H // 2, FRAME_W // 2, 1)).astype(np.float32).repeat(2, 0).repeat(2, 1)
        return np.clip(img, 0, 255).astype(np.uint8)


def write_sequence(seq, folder, quality=85):
    os.makedirs(os.path.join(folder, "img"), exist_ok=True)
    with open(os.path.join(folder, "groundtruth_rect.txt"), "w") as gt:
        for t in range(seq.n):
            im = seq.frame(t)
            cv2.imwrite(os.path.join(folder, "img", "%06d.jpg" % (t + 1)), cv2.cvtColor(im, cv2.COLOR_RGB2BGR),
                        [cv2.IMWRITE_JPEG_QUALITY, quality])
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
    ap.add_argument("--split", choices=["train", "test"], default="test")
    a = ap.parse_args()
    for i in range(a.count):
        # every held-out sequence has at least one exit, so the exit metrics have both classes
        seq = Sequence(a.seed + i, a.frames, a.split, exits=1 + i % 2)
        name = "belt-%02d-%s" % (i + 1, CLASSES[seq.cls])
        write_sequence(seq, os.path.join(a.out, name))
        absent = sum(b is None for b in seq.boxes)
        print("%s: %d frames, %d out of view" % (name, seq.n, absent))


if __name__ == "__main__":
    main()
