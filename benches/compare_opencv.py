#!/usr/bin/env python3
"""Times OpenCV 4.14's HOG detector and tagsight's on the same image and parameters, in one run,
and prints the ratios against the targets of docs/ARCHITECTURE.md.

    pip install opencv-python-headless==4.14.0.94 numpy
    python3 benches/compare_opencv.py            # runs `cargo bench --bench vision` too
    python3 benches/compare_opencv.py --no-cargo # only reads the last criterion results

Both sides run on one thread (cv2.setNumThreads(1); tagsight's detector is single-threaded)
and both are timed by that thread's CPU clock (time.thread_time here, CLOCK_THREAD_CPUTIME_ID
in benches/vision.rs), so other processes on a shared machine do not inflate either side;
on tests/fixtures/hog/motorcycle_640x480_{gray,rgb}.png, with the paper's 32x80 layout, the
fixture's pseudo-random detector and the same weights reversed as the second detector, at the
fixture's hit threshold, winStride 8, scale 1.05, groupThreshold 2. OpenCV computes the whole
pyramid once per detector; tagsight computes it once for both.

OpenCV is timed before and after the Rust benchmarks, and the median of all its runs is used,
so that a change in machine load during the run affects both sides alike.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXTURES = os.path.join(ROOT, "tests", "fixtures", "hog")
ROS = (300, 150, 120, 240)  # x, y, w, h; the same region as benches/vision.rs
TARGET_RATIO = 0.15  # whole frame, exact pyramid: at most 0.15 of OpenCV's time
TARGET_RATIO_FAST = 0.07  # whole frame, fast pyramid (rows ending in _fast)
TARGET_ROS_MS = 1.5  # RoS, 2 detectors, RGB


def detectors():
    with open(os.path.join(FIXTURES, "detect_cases.json")) as f:
        fixture = json.load(f)
    weights = np.asarray(fixture["detectors"]["paper_random"]["weights"], dtype=np.float32)
    threshold = next(c for c in fixture["cases"] if c["name"] == "paper_random_gray")["hit_threshold"]
    hogs = []
    for w in (weights, weights[::-1].copy()):
        hog = cv2.HOGDescriptor((32, 80), (16, 16), (8, 8), (8, 8), 9)
        hog.setSVMDetector(np.append(w, np.float32(0.0)))
        hogs.append(hog)
    return hogs, threshold


def opencv_cases():
    hogs, thr = detectors()
    cases = {}
    for mode in ("gray", "rgb"):
        flag = cv2.IMREAD_GRAYSCALE if mode == "gray" else cv2.IMREAD_COLOR
        img = cv2.imread(os.path.join(FIXTURES, f"motorcycle_640x480_{mode}.png"), flag)
        x, y, w, h = ROS
        ros = img[y : y + h, x : x + w]

        def multiscale(image, detectors):
            return lambda: [
                d.detectMultiScale(image, hitThreshold=thr, winStride=(8, 8), padding=(0, 0), scale=1.05,
                                   groupThreshold=2)
                for d in detectors
            ]

        cases[f"multiscale_640x480_two_detectors_{mode}"] = multiscale(img, hogs)
        cases[f"multiscale_640x480_one_detector_{mode}"] = multiscale(img, hogs[:1])
        cases[f"single_scale_640x480_one_detector_{mode}"] = lambda img=img: hogs[0].detect(
            img, hitThreshold=thr, winStride=(8, 8), padding=(0, 0))
        cases[f"ros_120x240_two_detectors_{mode}"] = multiscale(ros, hogs)
    return cases


# tagsight's fast-pyramid rows, each against the OpenCV case of the same name without `_fast`
# (OpenCV has no approximate pyramid).
FAST_ROWS = [f"{case}_two_detectors_{mode}_fast" for case in ("multiscale_640x480", "ros_120x240")
             for mode in ("gray", "rgb")]


def time_ms(fn, budget_s=3.0, min_runs=7):
    fn()  # warm-up
    runs = []
    start = time.perf_counter()
    while len(runs) < min_runs or time.perf_counter() - start < budget_s:
        t0 = time.thread_time()
        fn()
        runs.append((time.thread_time() - t0) * 1e3)
    return runs


def criterion_median_ms(target_dir, bench_id):
    path = os.path.join(target_dir, "criterion", bench_id, "new", "estimates.json")
    with open(path) as f:
        return json.load(f)["median"]["point_estimate"] / 1e6


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--no-cargo", action="store_true", help="do not run cargo bench")
    args = parser.parse_args()
    if not cv2.__version__.startswith("4.14."):
        sys.exit(f"need opencv-python-headless==4.14.0.94, found {cv2.__version__}")
    cv2.setNumThreads(1)
    target_dir = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))

    cases = opencv_cases()
    opencv_runs = {name: time_ms(fn) for name, fn in cases.items()}
    if not args.no_cargo:
        subprocess.run(["cargo", "bench", "--bench", "vision", "--", "--noplot"], cwd=ROOT, check=True)
    for name, fn in cases.items():
        opencv_runs[name] += time_ms(fn)

    print(f"\nOpenCV {cv2.__version__}, one thread; tagsight criterion medians ({target_dir})")
    print(f"{'benchmark':44} {'tagsight ms':>12} {'OpenCV ms':>10} {'ratio':>7}  target")
    ok = True
    rows = [(name, name) for name in opencv_runs] + [(name, name[: -len("_fast")]) for name in FAST_ROWS]
    for name, opencv_name in rows:
        runs = opencv_runs[opencv_name]
        ours = criterion_median_ms(target_dir, name)
        theirs = statistics.median(runs)
        ratio = ours / theirs
        fast = name.endswith("_fast")
        if name.startswith("multiscale_640x480_two"):
            limit = TARGET_RATIO_FAST if fast else TARGET_RATIO
            met = ratio <= limit
            target = f"ratio <= {limit}: {'met' if met else 'MISSED'}"
        elif name.startswith("ros_") and name.endswith("_rgb"):
            met = ours <= TARGET_ROS_MS
            target = f"<= {TARGET_ROS_MS} ms: {'met' if met else 'MISSED'}"
        else:
            met, target = True, ""
        ok &= met
        print(f"{name:44} {ours:12.3f} {theirs:10.3f} {ratio:7.3f}  {target}")
    for mode in ("gray", "rgb"):
        name = f"block_grid_640x480_{mode}"
        print(f"{name:44} {criterion_median_ms(target_dir, name):12.3f} {'':>10} {'':>7}  (HOG only)")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
