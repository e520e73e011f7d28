#!/usr/bin/python3
"""Check tools/exot_torch.py (the training model) against a fixture run of the upstream code.

    /usr/bin/python3 tools/check_torch_model.py --fixtures ../shared/fixtures --checkpoint seed1.pth.tar

Loads the seed-1 checkpoint (the fixtures' gen_weights.py --seed 1) into ExotST with the
EXOT-ST50 config, feeds the reference crops of frame 1, and compares encoder memory, decoder
output, boxes, confidence logit and the OOD head's f against reference/tensors.tsv. Exits 1
when a tensor differs by more than 1e-3 of max(its largest magnitude, 1).
"""
import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import exot_arch  # noqa: E402
import exot_torch  # noqa: E402


def load_ref(ref_dir):
    out = {}
    with open(os.path.join(ref_dir, "tensors.tsv")) as f:
        next(f)
        for line in f:
            name, shape, fname = line.rstrip("\n").split("\t")[:3]
            dims = [int(s) for s in shape.split(",")]
            out[name] = torch.from_numpy(np.fromfile(os.path.join(ref_dir, fname), dtype="<f4").reshape(dims))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fixtures", required=True)
    ap.add_argument("--checkpoint", required=True)
    a = ap.parse_args()
    torch.set_grad_enabled(False)
    ref = load_ref(os.path.join(a.fixtures, "clip_a", "reference"))
    model = exot_torch.ExotST(exot_arch.DEFAULT_CONFIG)
    sd = torch.load(a.checkpoint, map_location="cpu")["net"]
    missing, unexpected = model.load_state_dict(sd, strict=False)
    missing = [k for k in missing if not k.endswith("num_batches_tracked")]
    if missing or unexpected:
        raise SystemExit("check_torch_model: state_dict mismatch: missing %s unexpected %s" % (missing, unexpected))
    model.eval()
    z = model.features(ref["template_input"], ref["template_mask_input"].bool())
    zt = (z[1], z[2], z[3])
    out = model([zt, zt], ref["search_input"], ref["search_mask_input"].bool())
    pairs = [("search_feat", z and model.features(ref["search_input"], ref["search_mask_input"].bool())[1]),
             ("template_feat", z[1]), ("enc_memory", out["memory"]), ("dec_hs", out["hs"]),
             ("pred_boxes", out["boxes"]), ("cls_logit", out["cls_logit"]), ("odin_f", out["ood_f"]),
             ("odin_h", out["ood_h"]), ("odin_g", out["ood_g"]), ("search_pos", model.features(
                 ref["search_input"], ref["search_mask_input"].bool())[2])]
    worst = 0.0
    for name, t in pairs:
        r = ref[name]
        # relative to max(|ref|, 1): the confidence logit is tiny (0.04) on seeded weights
        err = (t.reshape(r.shape) - r).abs().max().item() / max(r.abs().max().item(), 1.0)
        worst = max(worst, err)
        print("%-14s max|torch-ref|/max(|ref|,1) = %.3g" % (name, err))
    if worst > 1e-3:
        print("check_torch_model: FAILED (worst %.3g > 1e-3)" % worst)
        return 1
    print("check_torch_model: ok (worst %.3g)" % worst)
    return 0


if __name__ == "__main__":
    sys.exit(main())
