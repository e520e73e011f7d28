#!/usr/bin/python3
"""Converter and engine on the OOD-head variants: flags, the upstream experiment yaml, what the
tensors reveal, and the refusals (each with its reason).

    convert_variants.py SOURCE_DIR TESTDATA_DIR EXOT_BIN
"""
import os
import subprocess
import sys

src, testdata, exot_bin = sys.argv[1], sys.argv[2], sys.argv[3]
sys.path.insert(0, os.path.join(src, "tools"))
import exot_format  # noqa: E402

vdir = os.path.join(testdata, "variants")
seed1, hs_ori, hs_large = (os.path.join(testdata, "seed1.pth.tar"), os.path.join(vdir, "hs-ori.pth.tar"),
                           os.path.join(vdir, "hs-large.pth.tar"))
for p in (seed1, hs_ori, hs_large, os.path.join(testdata, "tiny-hs-ori.pth.tar")):
    if not os.path.exists(p):
        if os.environ.get("EXOT_REQUIRE_FIXTURES") == "1":
            print("FAIL: %s missing (make_variant_weights did not run)" % p)
            sys.exit(1)
        print("skipped: %s missing (shared fixtures not found)" % p)
        sys.exit(77)

failures = []
passed = 0


def check(cond, what):
    global passed
    if cond:
        passed += 1
    else:
        failures.append(what)
        print("FAIL: " + what)


conv = [sys.executable, os.path.join(src, "tools", "convert_weights.py")]
out = os.path.join(vdir, "convert_test.exot")
# The flag and yaml checks run on the tiny model's checkpoints (make_tiny_weights), the refusal
# of upstream's hs head and the hs detection on the full-size seed-1 ones.
tiny = os.path.join(testdata, "tiny.pth.tar")
tiny_hs, tiny_cls = os.path.join(testdata, "tiny-hs-ori.pth.tar"), os.path.join(testdata, "tiny-backbone-cls.pth.tar")


def convert(ckpt, *flags):
    if os.path.exists(out):
        os.remove(out)
    extra = ["--num-heads", "4"] if os.path.basename(ckpt).startswith("tiny") else []
    r = subprocess.run(conv + [ckpt, "-o", out, "--quiet"] + extra + list(flags), capture_output=True, text=True)
    return r.returncode, r.stderr


def variant_of(path):
    cfg = exot_format.read_exot(path)[0]
    return cfg.get("ood_head_input"), cfg.get("ood_head_type")


def yaml(name, head_abs, odin_type):
    path = os.path.join(vdir, name)
    with open(path, "w") as f:
        f.write("DATA:\n  MEAN:\n  - 0.485\nMODEL:\n  HEAD_TYPE: CORNER\n")
        if head_abs:
            f.write("  HEAD_ABS: %s   # what the head reads\n" % head_abs)
        f.write("  BACKBONE:\n    TYPE: resnet50\n    HEAD_ABS: not_this_one\n")
        if odin_type:
            f.write("  ODIN_TYPE: '%s'\n" % odin_type)
        f.write("TRAIN:\n  HEAD_ABS: nor_this\n")
    return path


# The default is backbone / ori; flags and the yaml choose the rest.
rc, err = convert(tiny)
check(rc == 0 and variant_of(out) == ("backbone", "ori"), "default variant: %d %s" % (rc, err))
rc, err = convert(tiny, "--head-abs", "sim_feat", "--odin-type", "euc")
check(rc == 0 and variant_of(out) == ("sim_feat", "euc"), "flags: %d %s" % (rc, err))
rc, err = convert(tiny, "--config", yaml("sim.yaml", "sim_feat", None))
check(rc == 0 and variant_of(out) == ("sim_feat", "ori"), "yaml HEAD_ABS only: %d %s" % (rc, err))
rc, err = convert(tiny, "--config", yaml("enc_cos.yaml", "enc_feat", "cos"))
check(rc == 0 and variant_of(out) == ("enc_feat", "cos"), "yaml both keys: %d %s" % (rc, err))
rc, err = convert(tiny, "--config", yaml("enc_cos.yaml", "enc_feat", "cos"), "--head-abs", "backbone")
check(rc != 0 and "contradicts" in err and not os.path.exists(out), "flag against yaml refused: %s" % err)
rc, err = convert(tiny, "--config", yaml("bad.yaml", "decoder", None))
check(rc != 0 and "MODEL.HEAD_ABS" in err, "unknown yaml value refused: %s" % err)
rc, err = convert(tiny, "--config", os.path.join(vdir, "no_such.yaml"))
check(rc != 0 and "no such file" in err, "missing yaml refused: %s" % err)

# What the tensors reveal: hs without reduceNet, obj_cls.* = cls.
rc, err = convert(hs_large)
check(rc == 0 and variant_of(out) == ("hs", "ori"), "hs head detected from the state_dict: %d %s" % (rc, err))
rc, err = convert(tiny_hs, "--head-abs", "backbone")
check(rc != 0 and "no reduceNet" in err and "hs head" in err, "hs head as backbone refused: %s" % err)
rc, err = convert(tiny_cls)
check(rc == 0 and variant_of(out) == ("backbone", "cls"), "cls head detected: %d %s" % (rc, err))
rc, err = convert(tiny_cls, "--odin-type", "cos")
check(rc != 0 and "CLS_MLP" in err, "cls checkpoint as cos refused: %s" % err)
rc, err = convert(tiny, "--odin-type", "cls")
check(rc != 0 and "obj_cls" in err, "cls without obj_cls refused: %s" % err)
rc, err = convert(tiny_cls, "--odin-version", "g")
check(rc != 0 and "no" in err and "g" in err, "cls with odin version g refused: %s" % err)

# Combinations upstream cannot build, each with its reason; nothing is written.
rc, err = convert(hs_ori, "--head-abs", "hs")
check(rc != 0 and "reduceNet" in err and "cannot run" in err and not os.path.exists(out),
      "hs checkpoint with the unusable reduceNet refused: %s" % err)
for t in ("cos", "euc"):
    rc, err = convert(tiny_hs, "--odin-type", t)
    check(rc != 0 and "reduce convolutions" in err, "hs with %s refused: %s" % (t, err))

# The engine refuses an hs config over a file that carries reduceNet (written without the converter).
cfg, tensors = exot_format.read_exot(os.path.join(vdir, "enc_feat-ori.exot"))
cfg = dict(cfg)
cfg["ood_head_input"] = "hs"
forged = os.path.join(vdir, "hs_with_reduce.exot")
exot_format.write_exot(forged, list(cfg.items()), tensors)
r = subprocess.run([exot_bin, "info", forged], capture_output=True, text=True)
check(r.returncode != 0 and "reduceNet" in r.stderr and "cannot run on hs" in r.stderr,
      "exot info refuses hs with reduceNet: %d %s" % (r.returncode, r.stderr))
cfg["ood_head_input"] = "backbone"
cfg["ood_head_type"] = "sphere"
exot_format.write_exot(forged, list(cfg.items()), tensors)
r = subprocess.run([exot_bin, "info", forged], capture_output=True, text=True)
check(r.returncode != 0 and "ood_head_type" in r.stderr, "unknown head type refused: %s" % r.stderr)
os.remove(forged)

# exot info names the variant.
for name, want in (("sim_feat-ori", "head input sim_feat, head ori (paper: EXOT-s)"),
                   ("hs-large", "head input hs, head ori (paper: EXOT-tq)"),
                   ("backbone-cls-guarded", "head input backbone, head cls")):
    r = subprocess.run([exot_bin, "info", os.path.join(vdir, name + ".exot")], capture_output=True, text=True)
    check(r.returncode == 0 and want in r.stdout, "exot info of %s: %s" % (name, r.stdout + r.stderr))

if os.path.exists(out):
    os.remove(out)
print("%d checks passed, %d failed" % (passed, len(failures)))
sys.exit(1 if failures else 0)
