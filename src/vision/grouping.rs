//! Merging overlapping detections: OpenCV's `HOGDescriptor::groupRectangles` and a greedy NMS.

use serde::{Deserialize, Serialize};

use crate::geometry::PixelRect;

/// A window the detector fired on, in full-image pixels, with its SVM score (w.x + bias).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    pub rect: PixelRect,
    pub score: f32,
}

/// How raw window hits become detections.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Grouping {
    /// Every window above the threshold.
    None,
    /// OpenCV's clustering (`groupRectangles(rects, weights, min_neighbors, eps)`): clusters of
    /// similar rectangles with more than `min_neighbors` members become their average, scored by
    /// the best member; clusters inside a bigger, stronger one are dropped.
    OpenCv { min_neighbors: usize, eps: f64 },
    /// Greedy non-maximum suppression: keep the best window, drop those overlapping it by more
    /// than `iou`, repeat.
    Nms { iou: f64 },
}

impl Grouping {
    /// What `detectMultiScale` does by default: `groupRectangles(2, 0.2)`.
    pub const OPENCV_DEFAULT: Grouping = Grouping::OpenCv {
        min_neighbors: 2,
        eps: 0.2,
    };

    pub fn apply(&self, hits: &[Detection]) -> Vec<Detection> {
        match *self {
            Grouping::None => hits.to_vec(),
            Grouping::OpenCv { min_neighbors, eps } => group_rectangles(hits, min_neighbors, eps),
            Grouping::Nms { iou } => non_max_suppression(hits, iou),
        }
    }
}

impl Default for Grouping {
    fn default() -> Self {
        Grouping::OPENCV_DEFAULT
    }
}

/// OpenCV's `SimilarRects`: every edge within eps * (mean of the smaller sides).
fn similar(a: &PixelRect, b: &PixelRect, eps: f64) -> bool {
    let delta = eps * f64::from(a.w.min(b.w) + a.h.min(b.h)) * 0.5;
    let close = |p: i32, q: i32| f64::from((p - q).abs()) <= delta;
    close(a.x, b.x)
        && close(a.y, b.y)
        && close(a.right(), b.right())
        && close(a.bottom(), b.bottom())
}

/// Equivalence classes of the "similar" relation (its transitive closure), numbered in the
/// order of their first member, as OpenCV's `partition` numbers them.
fn partition(rects: &[PixelRect], eps: f64) -> (Vec<usize>, usize) {
    let n = rects.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    // The partition does not depend on the order pairs are visited in. Visiting by left edge,
    // a rectangle similar to `a` lies within eps * (a.w + a.h) / 2 of it in x and in y (the
    // similarity radius uses the smaller sides), so each scan can stop early and most
    // rectangles in it fail a cheap integer test on the top edge. The rectangles are copied
    // in scan order so that the scan reads them in sequence.
    let mut by_x: Vec<(i32, usize)> = rects.iter().map(|r| r.x).zip(0..n).collect();
    by_x.sort_unstable();
    let sorted: Vec<PixelRect> = by_x.iter().map(|&(_, i)| rects[i]).collect();
    for (k, a) in sorted.iter().enumerate() {
        // Whole pixels within the radius (edges are whole numbers).
        let reach = (eps * f64::from(a.w + a.h) * 0.5).floor() as i32;
        for (b, &(_, j)) in sorted[k + 1..].iter().zip(&by_x[k + 1..]) {
            if b.x - a.x > reach {
                break;
            }
            if (b.y - a.y).abs() <= reach && similar(a, b, eps) {
                let (ri, rj) = (root(&mut parent, by_x[k].1), root(&mut parent, j));
                if ri != rj {
                    parent[ri.max(rj)] = ri.min(rj);
                }
            }
        }
    }
    let mut class_of_root = vec![usize::MAX; n];
    let mut labels = Vec::with_capacity(n);
    let mut classes = 0;
    for i in 0..n {
        let r = root(&mut parent, i);
        if class_of_root[r] == usize::MAX {
            class_of_root[r] = classes;
            classes += 1;
        }
        labels.push(class_of_root[r]);
    }
    (labels, classes)
}

fn cv_round_i32(value: f64) -> i32 {
    value.round_ties_even() as i32
}

/// OpenCV 4.14's `HOGDescriptor::groupRectangles`, including its rounding (averages in double,
/// then `cvRound`) and its output order (clusters in order of their first member).
pub fn group_rectangles(hits: &[Detection], min_neighbors: usize, eps: f64) -> Vec<Detection> {
    if min_neighbors == 0 || hits.is_empty() {
        return hits.to_vec();
    }
    let rects: Vec<PixelRect> = hits.iter().map(|h| h.rect).collect();
    let (labels, classes) = partition(&rects, eps);
    let mut sums = vec![[0.0f64; 4]; classes];
    let mut counts = vec![0usize; classes];
    let mut best = vec![f32::NEG_INFINITY; classes];
    for (hit, &class) in hits.iter().zip(&labels) {
        let r = hit.rect;
        for (s, v) in sums[class].iter_mut().zip([r.x, r.y, r.w, r.h]) {
            *s += f64::from(v);
        }
        counts[class] += 1;
        best[class] = best[class].max(hit.score);
    }
    let averages: Vec<PixelRect> = sums
        .iter()
        .zip(&counts)
        .map(|(s, &n)| {
            let k = 1.0 / n as f64;
            PixelRect::new(
                cv_round_i32(s[0] * k),
                cv_round_i32(s[1] * k),
                cv_round_i32(s[2] * k),
                cv_round_i32(s[3] * k),
            )
        })
        .collect();
    let mut out = Vec::new();
    for i in 0..classes {
        let (r1, n1) = (averages[i], counts[i]);
        if n1 <= min_neighbors {
            continue;
        }
        let inside_stronger = (0..classes).any(|j| {
            let (r2, n2) = (averages[j], counts[j]);
            if j == i || n2 <= min_neighbors {
                return false;
            }
            let dx = cv_round_i32(f64::from(r2.w) * eps);
            let dy = cv_round_i32(f64::from(r2.h) * eps);
            r1.x >= r2.x - dx
                && r1.y >= r2.y - dy
                && r1.right() <= r2.right() + dx
                && r1.bottom() <= r2.bottom() + dy
                && (n2 > n1.max(3) || n1 < 3)
        });
        if !inside_stronger {
            out.push(Detection {
                rect: r1,
                score: best[i],
            });
        }
    }
    out
}

/// Greedy NMS by score (ties keep the earlier hit); the result is sorted by decreasing score.
pub fn non_max_suppression(hits: &[Detection], iou: f64) -> Vec<Detection> {
    let mut order: Vec<usize> = (0..hits.len()).collect();
    order.sort_by(|&a, &b| hits[b].score.total_cmp(&hits[a].score).then(a.cmp(&b)));
    let mut kept: Vec<Detection> = Vec::new();
    for i in order {
        if kept.iter().all(|k| k.rect.iou(&hits[i].rect) <= iou) {
            kept.push(hits[i]);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det(x: i32, y: i32, w: i32, h: i32, score: f32) -> Detection {
        Detection {
            rect: PixelRect::new(x, y, w, h),
            score,
        }
    }

    #[test]
    fn similarity_threshold_by_hand() {
        // delta = 0.2 * (32 + 80) / 2 = 11.2: a shift of 11 is similar, 12 is not.
        let a = PixelRect::new(0, 0, 32, 80);
        assert!(similar(&a, &PixelRect::new(11, 0, 32, 80), 0.2));
        assert!(!similar(&a, &PixelRect::new(12, 0, 32, 80), 0.2));
    }

    #[test]
    fn clusters_need_more_than_min_neighbors_members() {
        // Three near-identical windows form a cluster (3 > 2); a pair elsewhere does not.
        let hits = [
            det(10, 10, 32, 80, 1.0),
            det(200, 0, 32, 80, 5.0),
            det(14, 10, 32, 80, 2.0),
            det(12, 13, 34, 84, 0.5),
            det(204, 0, 32, 80, 4.0),
        ];
        let grouped = group_rectangles(&hits, 2, 0.2);
        // Average of x = (10 + 14 + 12) / 3 = 12, y = 11, w = 32.67 -> 33, h = 81.33 -> 81.
        assert_eq!(grouped, vec![det(12, 11, 33, 81, 2.0)]);
        // With min_neighbors 1 the pair survives too, in order of first member.
        let grouped = group_rectangles(&hits, 1, 0.2);
        assert_eq!(grouped.len(), 2);
        assert_eq!(grouped[1], det(202, 0, 32, 80, 5.0));
    }

    #[test]
    fn average_rounds_half_to_even() {
        // Two members at x = 10 and 11 average to 10.5, which cvRound takes to 10.
        let hits = [
            det(10, 0, 32, 80, 1.0),
            det(11, 0, 32, 80, 1.0),
            det(10, 0, 32, 80, 1.0),
        ];
        assert_eq!(group_rectangles(&hits[..2], 1, 0.2)[0].rect.x, 10);
        // Three members: 31 / 3 = 10.33 -> 10.
        assert_eq!(group_rectangles(&hits, 2, 0.2)[0].rect.x, 10);
    }

    #[test]
    fn small_cluster_inside_a_larger_stronger_one_is_dropped() {
        let mut hits = Vec::new();
        // 6 big windows around (0, 0, 100, 200), 3 small ones inside them.
        for k in 0..6 {
            hits.push(det(k, 0, 100, 200, 1.0));
        }
        for k in 0..3 {
            hits.push(det(30 + k, 50, 32, 80, 3.0));
        }
        let grouped = group_rectangles(&hits, 2, 0.2);
        assert_eq!(grouped.len(), 1);
        assert_eq!(grouped[0].rect.w, 100);
    }

    #[test]
    fn pruned_partition_equals_all_pairs() {
        // Pseudo-random windows of a few sizes: the x-sorted, early-stopping scan must find the
        // same classes as comparing every pair.
        let mut state = 12345u64;
        let mut next = |m: u64| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) % m) as i32
        };
        let rects: Vec<PixelRect> = (0..300)
            .map(|_| {
                let s = 1 + next(4);
                PixelRect::new(next(200), next(200), 32 * s, 80 * s)
            })
            .collect();
        let (labels, classes) = partition(&rects, 0.2);
        let mut reference: Vec<usize> = (0..rects.len()).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                i = p[i];
            }
            i
        }
        for i in 0..rects.len() {
            for j in i + 1..rects.len() {
                if similar(&rects[i], &rects[j], 0.2) {
                    let (a, b) = (find(&mut reference, i), find(&mut reference, j));
                    reference[a.max(b)] = a.min(b);
                }
            }
        }
        for i in 0..rects.len() {
            for j in 0..rects.len() {
                let same = find(&mut reference, i) == find(&mut reference, j);
                assert_eq!(labels[i] == labels[j], same, "{i} {j}");
            }
        }
        assert!(classes > 10 && classes < 290, "{classes}");
    }

    #[test]
    fn nms_keeps_the_best_of_overlapping_windows() {
        let hits = [
            det(0, 0, 10, 10, 1.0),
            det(1, 0, 10, 10, 3.0),
            det(50, 50, 10, 10, 2.0),
        ];
        let kept = non_max_suppression(&hits, 0.5);
        assert_eq!(kept, vec![hits[1], hits[2]]);
    }
}
