#!/usr/bin/python3
"""tools/demo_scenes.py: the annotation matches what is drawn, for every split and frame size.

For sampled frames, the target is rendered with its shadow switched off and compared with the
same frame rendered without it (same noise, same light): the pixels that differ are the plate.
Their bounding box must lie inside the annotated box and fill most of it (scaled to the render size) where the plate is
in view and unoccluded, and nothing may differ where the annotation says it is out of view. The
photo splits must be disjoint.

    /usr/bin/python3 tests/tools/demo_scenes_check.py SOURCE_DIR
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(sys.argv[1], "tools"))
import demo_scenes  # noqa: E402


def iou(a, b):
    ax0, ay0, ax1, ay1 = a[0], a[1], a[0] + a[2], a[1] + a[3]
    bx0, by0, bx1, by1 = b[0], b[1], b[0] + b[2], b[1] + b[3]
    iw, ih = max(0.0, min(ax1, bx1) - max(ax0, bx0)), max(0.0, min(ay1, by1) - max(ay0, by0))
    return iw * ih / (a[2] * a[3] + b[2] * b[3] - iw * ih)


def main():
    failures = []
    checked = absent_checked = 0
    stems = [os.path.splitext(os.path.basename(p))[0] for p in demo_scenes.photo_paths()]
    splits = {s: {st for st in stems if demo_scenes._photo_split(st) == s} for s in ("train", "test", "unseen")}
    if splits["unseen"] & (splits["train"] | splits["test"]) or splits["test"] & splits["train"] or not splits["train"]:
        failures.append("photo splits overlap or training photos missing: %s" % splits)
    sizes = [(320, 240), (640, 360), (1280, 720), (800, 600)]
    for i, (split, size) in enumerate([(s, z) for s in ("train", "unseen", "test") for z in sizes]):
        seq = demo_scenes.Sequence(500 + i, 90, split, exits=2, size=size)
        seq.shadow[..., 3] = 0
        seq.occlusions = []
        for t in range(0, seq.n, 6):
            a = seq.render(t).astype(np.int16)
            b = seq.render(t, with_target=False).astype(np.int16)
            diff = np.abs(a - b).max(2) > 20
            box = seq.boxes[t]
            if box is None:
                absent_checked += 1
                if diff.sum() > 0.002 * diff.size:
                    failures.append("%s %s t=%d: annotated out of view, %d pixels of plate drawn" % (split, size, t, diff.sum()))
                continue
            if box[0] <= 1 or box[1] <= 1 or box[0] + box[2] >= seq.W - 1 or box[1] + box[3] >= seq.H - 1:
                continue  # cut by the border: the visible part's edge pixels blend with the border
            ys, xs = np.nonzero(diff)
            if len(xs) == 0:
                failures.append("%s %s t=%d: annotated in view, nothing drawn" % (split, size, t))
                continue
            drawn = (xs.min(), ys.min(), xs.max() + 1 - xs.min(), ys.max() + 1 - ys.min())
            want = tuple(v * seq.r for v in box)
            checked += 1
            # the drawn plate lies inside its box, and fills most of it (parts of a plate can
            # match the belt's colour, so the drawn box may be a little smaller)
            inside = drawn[0] >= want[0] - 3 and drawn[1] >= want[1] - 3 and \
                drawn[0] + drawn[2] <= want[0] + want[2] + 3 and drawn[1] + drawn[3] <= want[1] + want[3] + 3
            if not inside or iou(drawn, want) < 0.6:
                failures.append("%s %s t=%d: annotated %s, drawn %s (render scale %.3f)" %
                                (split, size, t, want, drawn, seq.r))
        if seq.frame(0).shape != (size[1], size[0], 3):
            failures.append("%s %s: frame shape %s" % (split, size, seq.frame(0).shape))
    print("demo_scenes: %d visible and %d out-of-view frames checked" % (checked, absent_checked))
    if checked < 50 or absent_checked < 5:
        failures.append("too few frames checked (%d visible, %d out of view)" % (checked, absent_checked))
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
