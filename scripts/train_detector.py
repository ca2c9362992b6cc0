#!/usr/bin/env python3
"""Train traytwin's learned part detector on a COCO export and write it as ONNX.

    traytwin dataset --scene scenes/default.yaml --images 240 --augment 1 --out out/datasets/train
    python3 scripts/train_detector.py --data out/datasets/train --out assets/models/part_ssd.onnx

The network (PartSSD) is a small single-class SSD-style detector: one shot, anchor boxes on a
grid, SSD's box encoding, decoded by traytwin's `onnx` detector (perception/onnx_detector.h).
A 1 cm part 1 m from a D415 is about 10 x 15 pixels, so the network looks at the frame at full
resolution and predicts on a 4-pixel grid:

    input   1 x 3 x 720 x 1280, RGB, (pixel - 127.5) / 127.5
    stem    conv 4x4 stride 4, 3 -> 16, batch norm, ReLU               (180 x 320)
    block   depthwise 3x3 + pointwise 1x1, 16 -> 32, BN, ReLU
    block   depthwise 3x3 + pointwise 1x1, 32 -> 32, BN, ReLU            (three of these)
    heads   1x1 conv -> `scores` A (sigmoid), 1x1 conv -> `boxes` 4A    (A anchors per cell)

The receptive field is 36 pixels, a part with its hole's rim around it. (Dilated depthwise
convolutions would see farther for the same work, but OpenCV 4.6's DNN module runs them on
its generic path, 50 times slower than undilated 3x3 ones: 19 ms a layer at 1280x720.) Anchor
sizes are k-means clusters of the training boxes. Anchors match true boxes as SSD matches
them (IoU >= 0.5, and each true box its best anchor); the score loss is the focal loss over
every anchor, the box loss smooth L1 on the positives. Training runs on crops at the frame's
own scale (the network is fully convolutional), so one pass is cheap on a CPU.

Needs Debian's python3-torch and python3-pil (`scripts/setup.sh --training` installs them).
Writes MODEL.onnx and MODEL.json (decoding parameters, the exact command, data seeds and the
validation figures) beside it.
"""

import argparse
import json
import math
import os
import random
import sys
import time

import numpy as np

try:
    import torch
    import torch.nn as nn
    import torch.nn.functional as F
    from PIL import Image
except ImportError as e:  # pragma: no cover - a message for the user
    sys.exit(f"train_detector: {e}; install Debian's python3-torch and python3-pil "
             "(scripts/setup.sh --training)")

STRIDE = 4
VARIANCES = (0.1, 0.2)
INPUT_MEAN = 127.5
INPUT_SCALE = 1.0 / 127.5


def dw_block(cin, cout, dilation):
    return nn.Sequential(
        nn.Conv2d(cin, cin, 3, padding=dilation, dilation=dilation, groups=cin, bias=False),
        nn.BatchNorm2d(cin), nn.ReLU(inplace=True),
        nn.Conv2d(cin, cout, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class PartSSD(nn.Module):
    def __init__(self, anchors):
        super().__init__()
        self.anchors = anchors
        self.stem = nn.Sequential(nn.Conv2d(3, 16, STRIDE, STRIDE, bias=False), nn.BatchNorm2d(16),
                                  nn.ReLU(inplace=True))
        self.body = nn.Sequential(dw_block(16, 32, 1), dw_block(32, 32, 1), dw_block(32, 32, 1), dw_block(32, 32, 1))
        self.score = nn.Conv2d(32, anchors, 1)
        self.box = nn.Conv2d(32, 4 * anchors, 1)
        # start from a low part probability everywhere (focal loss's prior)
        nn.init.constant_(self.score.bias, -math.log((1 - 0.01) / 0.01))
        self.export = False

    def forward(self, x):
        f = self.body(self.stem(x))
        s = self.score(f)
        return (torch.sigmoid(s) if self.export else s), self.box(f)


def fused(model):
    """The model with every batch norm folded into the convolution before it."""
    from torch.nn.utils.fusion import fuse_conv_bn_eval

    def fold(seq):
        layers, i = [], 0
        mods = list(seq)
        while i < len(mods):
            if isinstance(mods[i], nn.Conv2d) and i + 1 < len(mods) and isinstance(mods[i + 1], nn.BatchNorm2d):
                layers.append(fuse_conv_bn_eval(mods[i], mods[i + 1]))
                i += 2
            else:
                layers.append(mods[i])
                i += 1
        return nn.Sequential(*layers)

    model = model.eval()
    model.stem = fold(model.stem)
    model.body = nn.Sequential(*[fold(b) for b in model.body])
    return model


# ----------------------------------------------------------------------------- data

def load_coco(root):
    with open(os.path.join(root, "annotations.json")) as f:
        coco = json.load(f)
    boxes = {im["id"]: [] for im in coco["images"]}
    for a in coco["annotations"]:
        x, y, w, h = a["bbox"]
        boxes[a["image_id"]].append((x, y, x + w, y + h))  # pixel k spans [k, k + 1)
    images = []
    for im in coco["images"]:
        rgb = np.asarray(Image.open(os.path.join(root, im["file_name"])).convert("RGB"))
        images.append((im["id"], rgb, np.array(boxes[im["id"]], dtype=np.float32).reshape(-1, 4)))
    return images


def kmeans_anchors(boxes, k, rng):
    """k (width, height) clusters of the boxes by 1 - IoU, as YOLOv2 chose its anchors."""
    wh = boxes[:, 2:4] - boxes[:, 0:2]
    centres = wh[rng.choice(len(wh), k, replace=False)]
    for _ in range(50):
        inter = np.minimum(wh[:, None, 0], centres[None, :, 0]) * np.minimum(wh[:, None, 1], centres[None, :, 1])
        iou = inter / (wh[:, None, 0] * wh[:, None, 1] + centres[None, :, 0] * centres[None, :, 1] - inter)
        nearest = iou.argmax(1)
        centres = np.array([wh[nearest == j].mean(0) if (nearest == j).any() else centres[j] for j in range(k)])
    return centres[np.argsort(centres[:, 0] * centres[:, 1])]


def anchor_grid(height, width, anchors):
    """Anchors (x0, y0, x1, y1) in the order of the network's outputs: anchor, row, column."""
    ys, xs = np.meshgrid((np.arange(height // STRIDE) + 0.5) * STRIDE, (np.arange(width // STRIDE) + 0.5) * STRIDE,
                         indexing="ij")
    out = []
    for w, h in anchors:
        out.append(np.stack([xs - w / 2, ys - h / 2, xs + w / 2, ys + h / 2], -1).reshape(-1, 4))
    return np.concatenate(out).astype(np.float32)


def iou_matrix(a, b):
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.clip(rb - lt, 0, None).prod(-1)
    area_a = (a[:, 2:] - a[:, :2]).prod(-1)
    area_b = (b[:, 2:] - b[:, :2]).prod(-1)
    return inter / (area_a[:, None] + area_b[None, :] - inter + 1e-9)


def encode(anchors, boxes):
    aw, ah = anchors[:, 2] - anchors[:, 0], anchors[:, 3] - anchors[:, 1]
    acx, acy = anchors[:, 0] + aw / 2, anchors[:, 1] + ah / 2
    bw, bh = boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1]
    bcx, bcy = boxes[:, 0] + bw / 2, boxes[:, 1] + bh / 2
    return np.stack([(bcx - acx) / aw / VARIANCES[0], (bcy - acy) / ah / VARIANCES[0],
                     np.log(bw / aw) / VARIANCES[1], np.log(bh / ah) / VARIANCES[1]], -1)


def decode(anchors, deltas):
    aw, ah = anchors[:, 2] - anchors[:, 0], anchors[:, 3] - anchors[:, 1]
    cx = anchors[:, 0] + aw / 2 + deltas[:, 0] * VARIANCES[0] * aw
    cy = anchors[:, 1] + ah / 2 + deltas[:, 1] * VARIANCES[0] * ah
    w = aw * np.exp(np.minimum(deltas[:, 2] * VARIANCES[1], 4))
    h = ah * np.exp(np.minimum(deltas[:, 3] * VARIANCES[1], 4))
    return np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], -1)


def targets(anchors, boxes, ignore):
    """Per anchor: label (1 part, 0 background, -1 ignored) and encoded box."""
    labels = np.zeros(len(anchors), np.float32)
    deltas = np.zeros((len(anchors), 4), np.float32)
    if len(ignore):
        labels[iou_matrix(anchors, ignore).max(1) > 0.3] = -1
    if len(boxes):
        iou = iou_matrix(anchors, boxes)
        best_box = iou.argmax(1)
        best_iou = iou.max(1)
        labels[(best_iou >= 0.4) & (best_iou < 0.5)] = -1
        positive = best_iou >= 0.5
        positive[iou.argmax(0)] = True  # every true box gets its best anchor
        best_box[iou.argmax(0)] = np.arange(len(boxes))
        labels[positive] = 1
        deltas[positive] = encode(anchors[positive], boxes[best_box[positive]])
    return labels, deltas


def sample_crop(image, boxes, crop_w, crop_h, rng):
    """A training crop: mostly over the tray (where the parts are), sometimes anywhere."""
    h, w = image.shape[:2]
    if len(boxes) and rng.random() < 0.8:
        lo, hi = boxes[:, :2].min(0), boxes[:, 2:].max(0)
        cx = rng.uniform(lo[0], hi[0])
        cy = rng.uniform(lo[1], hi[1])
        x0, y0 = int(cx - crop_w / 2), int(cy - crop_h / 2)
    else:
        x0, y0 = rng.integers(0, w - crop_w + 1), rng.integers(0, h - crop_h + 1)
    x0 = int(np.clip(x0 // STRIDE * STRIDE, 0, w - crop_w))
    y0 = int(np.clip(y0 // STRIDE * STRIDE, 0, h - crop_h))
    crop = image[y0:y0 + crop_h, x0:x0 + crop_w]
    b = boxes - np.array([x0, y0, x0, y0], np.float32)
    clipped = np.stack([np.clip(b[:, 0], 0, crop_w), np.clip(b[:, 1], 0, crop_h),
                        np.clip(b[:, 2], 0, crop_w), np.clip(b[:, 3], 0, crop_h)], -1)
    area = (b[:, 2:] - b[:, :2]).prod(-1)
    kept = (clipped[:, 2:] - clipped[:, :2]).clip(0).prod(-1)
    whole = kept >= 0.999 * area
    partly = (kept > 0) & ~whole
    if rng.random() < 0.5:  # mirror
        crop = crop[:, ::-1]
        clipped = np.stack([crop_w - clipped[:, 2], clipped[:, 1], crop_w - clipped[:, 0], clipped[:, 3]], -1)
    return np.ascontiguousarray(crop), clipped[whole], clipped[partly]


def to_tensor(images):
    x = torch.from_numpy(np.stack(images)).permute(0, 3, 1, 2).float()
    return (x - INPUT_MEAN) * INPUT_SCALE


# ----------------------------------------------------------------------- evaluation

def nms(boxes, scores, threshold):
    order = np.argsort(-scores)
    keep = []
    while len(order):
        i = order[0]
        keep.append(i)
        if len(order) == 1:
            break
        iou = iou_matrix(boxes[i:i + 1], boxes[order[1:]])[0]
        order = order[1:][iou <= threshold]
    return np.array(keep, dtype=int)


def detect(model, image, anchors, score_threshold=0.05, nms_threshold=0.3):
    with torch.no_grad():
        logits, deltas = model(to_tensor([image]))
    a = model.anchors
    s = torch.sigmoid(logits)[0].reshape(a, -1).reshape(-1).numpy()
    d = deltas[0].reshape(a, 4, -1).permute(0, 2, 1).reshape(-1, 4).numpy()
    keep = s >= score_threshold
    boxes = np.round(decode(anchors[keep], d[keep]))
    scores = s[keep]
    k = nms(boxes, scores, nms_threshold) if len(scores) else np.array([], int)
    return boxes[k], scores[k]


def average_precision(results, operating_threshold):
    """VOC all-point AP at IoU 0.5 and recall/precision at the operating threshold."""
    ranked, truths = [], 0
    for boxes, scores, truth in results:
        truths += len(truth)
        taken = np.zeros(len(truth), bool)
        for i in np.argsort(-scores):
            hit = False
            if len(truth):
                iou = iou_matrix(boxes[i:i + 1], truth)[0]
                iou[taken] = 0
                j = iou.argmax()
                if iou[j] >= 0.5:
                    taken[j] = hit = True
            ranked.append((scores[i], hit))
    ranked.sort(key=lambda r: -r[0])
    tp = np.cumsum([r[1] for r in ranked])
    precision = tp / np.arange(1, len(ranked) + 1)
    recall = tp / max(truths, 1)
    for i in range(len(precision) - 2, -1, -1):
        precision[i] = max(precision[i], precision[i + 1])
    ap = float(np.sum(np.diff(np.concatenate([[0], recall])) * precision)) if len(ranked) else 0.0
    at = [i for i, r in enumerate(ranked) if r[0] >= operating_threshold]
    n = at[-1] + 1 if at else 0
    return ap, (float(tp[n - 1]) / truths if n else 0.0), (float(tp[n - 1]) / n if n else 0.0)


# --------------------------------------------------------------------------- main

def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", required=True, help="COCO export of `traytwin dataset`")
    p.add_argument("--out", default="assets/models/part_ssd.onnx", help="ONNX file to write (and .json beside it)")
    p.add_argument("--iterations", type=int, default=3000)
    p.add_argument("--batch", type=int, default=8)
    p.add_argument("--crop", type=int, nargs=2, default=[320, 256], metavar=("W", "H"))
    p.add_argument("--lr", type=float, default=3e-3)
    p.add_argument("--anchors", type=int, default=3)
    p.add_argument("--val-fraction", type=float, default=0.1, help="rendered frames held out for validation")
    p.add_argument("--seed", type=int, default=0, help="seeds the crops, the initial weights and the order")
    p.add_argument("--threads", type=int, default=os.cpu_count())
    p.add_argument("--score-threshold", type=float, default=0.5, help="operating threshold for the figures")
    args = p.parse_args()
    if args.crop[0] % STRIDE or args.crop[1] % STRIDE:
        sys.exit(f"train_detector: --crop must be multiples of {STRIDE}")

    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    random.seed(args.seed)
    t_start = time.time()

    manifest_path = os.path.join(args.data, "dataset.json")
    manifest = json.load(open(manifest_path)) if os.path.exists(manifest_path) else {}
    images = load_coco(args.data)
    # hold out whole rendered frames (with their augmented copies) by position
    copies = 1 + int(manifest.get("augmented_copies_per_frame", 0))
    frames = len(images) // copies
    n_val = max(1, int(round(frames * args.val_fraction)))
    train = images[:(frames - n_val) * copies]
    val = [images[i * copies] for i in range(frames - n_val, frames)]  # the rendered, not the augmented
    print(f"train_detector: {len(train)} training images, {len(val)} validation frames, "
          f"{sum(len(b) for _, _, b in train)} training boxes")

    all_boxes = np.concatenate([b for _, _, b in train if len(b)])
    anchors_wh = kmeans_anchors(all_boxes, args.anchors, rng)
    print("  anchors (px):", ", ".join(f"{w:.1f}x{h:.1f}" for w, h in anchors_wh))
    model = PartSSD(args.anchors)
    crop_w, crop_h = args.crop
    grid = anchor_grid(crop_h, crop_w, anchors_wh)
    optimiser = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    warmup = max(1, args.iterations // 20)
    schedule = torch.optim.lr_scheduler.LambdaLR(  # linear warm-up, then cosine decay
        optimiser, lambda i: min(1.0, (i + 1) / warmup) * 0.5 * (1 + math.cos(math.pi * min(i, args.iterations) / args.iterations)))

    model.train()
    running = None
    for it in range(args.iterations):
        crops, labels, deltas = [], [], []
        for _ in range(args.batch):
            _, image, boxes = train[rng.integers(len(train))]
            crop, whole, partly = sample_crop(image, boxes, crop_w, crop_h, rng)
            lab, dl = targets(grid, whole, partly)
            crops.append(crop)
            labels.append(lab)
            deltas.append(dl)
        x = to_tensor(crops)
        lab = torch.from_numpy(np.stack(labels))
        dl = torch.from_numpy(np.stack(deltas))
        logits, pred = model(x)
        a = args.anchors
        logits = logits.reshape(len(crops), -1)
        pred = pred.reshape(len(crops), a, 4, -1).permute(0, 1, 3, 2).reshape(len(crops), -1, 4)
        valid = lab >= 0
        positive = lab > 0
        n_pos = max(1.0, float(positive.sum()))
        prob = torch.sigmoid(logits)
        ce = F.binary_cross_entropy_with_logits(logits, lab.clamp(min=0), reduction="none")
        p_t = torch.where(positive, prob, 1 - prob)
        alpha = torch.where(positive, torch.tensor(0.25), torch.tensor(0.75))
        score_loss = (alpha * (1 - p_t) ** 2 * ce)[valid].sum() / n_pos
        box_loss = F.smooth_l1_loss(pred[positive], dl[positive], reduction="sum", beta=1.0 / 9) / n_pos
        loss = score_loss + box_loss
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        schedule.step()
        running = loss.item() if running is None else 0.98 * running + 0.02 * loss.item()
        if (it + 1) % 100 == 0 or it == 0:
            print(f"  iteration {it + 1}/{args.iterations}: loss {running:.4f} "
                  f"(score {score_loss.item():.4f}, box {box_loss.item():.4f}), {time.time() - t_start:.0f} s",
                  flush=True)

    model.eval()
    h, w = val[0][1].shape[:2]
    full_grid = anchor_grid(h, w, anchors_wh)
    results = []
    for _, image, truth in val:
        boxes, scores = detect(model, image, full_grid)
        results.append((boxes, scores, truth))
    ap, recall, precision = average_precision(results, args.score_threshold)
    print(f"  validation ({len(val)} frames): map50 {ap:.4f}, recall {recall:.4f}, precision {precision:.4f} "
          f"at score {args.score_threshold}")

    export = fused(model)
    export.export = True
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    torch.onnx.export(export, torch.zeros(1, 3, h, w), args.out, input_names=["image"],
                      output_names=["scores", "boxes"], opset_version=11)
    info = {
        "format": "traytwin PartSSD 1",
        "architecture": "stem conv4x4/4 3-16; depthwise-separable 3x3 blocks 16-32, 32-32, 32-32, 32-32; "
                        "1x1 heads: scores (sigmoid) and SSD box offsets",
        "input": {"width": w, "height": h, "channels": "RGB"},
        "decoding": {"input_scale": INPUT_SCALE, "input_mean": INPUT_MEAN, "stride": STRIDE,
                     "anchors_px": [[round(float(a), 3), round(float(b), 3)] for a, b in anchors_wh],
                     "variances": list(VARIANCES)},
        "training": {
            "command": "python3 " + " ".join([sys.argv[0]] + sys.argv[1:]),
            "data": manifest,
            "seeds": [manifest.get("first_seed"), manifest.get("last_seed")],
            "validation_seeds": [manifest.get("last_seed", 0) - n_val + 1, manifest.get("last_seed")]
            if manifest else None,
            "seed": args.seed, "iterations": args.iterations, "batch": args.batch, "crop": args.crop,
            "lr": args.lr, "final_loss": running, "wall_s": round(time.time() - t_start, 1),
            "torch": torch.__version__,
            "validation": {"frames": len(val), "map50": ap, "recall": recall, "precision": precision,
                           "score_threshold": args.score_threshold},
        },
        "parameters": int(sum(p.numel() for p in export.parameters())),
    }
    with open(os.path.splitext(args.out)[0] + ".json", "w") as f:
        json.dump(info, f, indent=2)
        f.write("\n")
    print(f"  wrote {args.out} ({os.path.getsize(args.out) / 1024:.0f} KiB) and its .json "
          f"in {time.time() - t_start:.0f} s")


if __name__ == "__main__":
    main()
