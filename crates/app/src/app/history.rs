//! Each object's area fraction (area / rest area) over the last seconds, for the live plot.

use std::collections::{BTreeMap, VecDeque};

use isoblob_sim::ObjectInfo;

/// Seconds of simulated time the plot shows.
pub const SPAN_S: f64 = 10.0;

/// `(time, area / rest area)` samples per object id, the last [`SPAN_S`] seconds of each.
#[derive(Clone, Debug, Default)]
pub struct AreaHistory {
    series: BTreeMap<u32, (u16, VecDeque<[f64; 2]>)>,
}

impl AreaHistory {
    /// Adds one sample per object at simulated time `t` and drops what is older than the span
    /// (an object that fused away or split off loses its line once its last sample is old).
    pub fn push(&mut self, t: f64, objects: &[ObjectInfo]) {
        for o in objects.iter().filter(|o| o.rest_area > 0.0) {
            let (material, s) = self.series.entry(o.id).or_default();
            *material = o.material;
            s.push_back([t, o.area / o.rest_area]);
        }
        self.series.retain(|_, (_, s)| {
            while s.front().is_some_and(|p| p[0] < t - SPAN_S) {
                s.pop_front();
            }
            !s.is_empty()
        });
    }

    /// `(object id, material index, samples oldest first)`, by id.
    pub fn series(&self) -> impl Iterator<Item = (u32, u16, &VecDeque<[f64; 2]>)> {
        self.series.iter().map(|(id, (m, s))| (*id, *m, s))
    }

    /// As [`AreaHistory::series`], thinned for drawing (every point costs triangles, and a
    /// software rasteriser pays for each): all series together keep about `budget` points,
    /// each run of `k` samples becoming the one farthest from 1 so that a brief dip still
    /// shows, and then points within `tolerance` of the line through their neighbours go.
    pub fn thinned(&self, budget: usize, tolerance: f64) -> impl Iterator<Item = (u32, u16, Vec<[f64; 2]>)> + '_ {
        let total: usize = self.series.values().map(|(_, s)| s.len()).sum();
        let k = total.div_ceil(budget.max(1)).max(1);
        self.series().map(move |(id, m, s)| {
            let points = s
                .iter()
                .copied()
                .collect::<Vec<_>>()
                .chunks(k)
                .map(|run| run.iter().copied().fold(run[0], |a, b| if (b[1] - 1.0).abs() > (a[1] - 1.0).abs() { b } else { a }))
                .collect();
            (id, m, simplify(points, tolerance))
        })
    }

    pub fn clear(&mut self) {
        self.series.clear();
    }
}

/// Ramer-Douglas-Peucker on a time series: keeps the ends and every point whose value is more
/// than `tolerance` from the chord between the points kept on either side.
fn simplify(points: Vec<[f64; 2]>, tolerance: f64) -> Vec<[f64; 2]> {
    if points.len() < 3 {
        return points;
    }
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    let mut spans = vec![(0, points.len() - 1)];
    while let Some((a, b)) = spans.pop() {
        let ([ta, va], [tb, vb]) = (points[a], points[b]);
        let off = |p: [f64; 2]| {
            let chord = if tb > ta { va + (vb - va) * (p[0] - ta) / (tb - ta) } else { va };
            (p[1] - chord).abs()
        };
        let far = (a + 1..b).map(|i| (i, off(points[i]))).max_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((i, _)) = far.filter(|(_, d)| *d > tolerance) {
            keep[i] = true;
            spans.push((a, i));
            spans.push((i, b));
        }
    }
    points.into_iter().zip(keep).filter_map(|(p, k)| k.then_some(p)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    fn object(id: u32, area: f64) -> ObjectInfo {
        ObjectInfo { id, material: 0, bodies: vec![], bulges: 0, area, rest_area: 100.0, mass: 1.0, centre: DVec2::ZERO, velocity: DVec2::ZERO }
    }

    #[test]
    fn samples_older_than_the_span_go() {
        let mut h = AreaHistory::default();
        h.push(0.0, &[object(1, 100.0), object(2, 50.0)]);
        h.push(SPAN_S + 1.0, &[object(1, 90.0)]);
        let s: Vec<_> = h.series().map(|(id, _, s)| (id, s.iter().copied().collect::<Vec<_>>())).collect();
        assert_eq!(s, vec![(1, vec![[SPAN_S + 1.0, 0.9]])]);
    }

    #[test]
    fn thinning_keeps_the_budget_and_the_dips() {
        let mut h = AreaHistory::default();
        for k in 0..600 {
            let dip = if k == 301 { 60.0 } else { 100.0 };
            h.push(k as f64 / 60.0, &[object(1, dip), object(2, 100.0)]);
        }
        // A negative tolerance keeps every thinned point.
        let s: Vec<_> = h.thinned(120, -1.0).collect();
        assert_eq!(s.len(), 2);
        assert!(s.iter().all(|(_, _, p)| p.len() == 60), "{:?}", s.iter().map(|x| x.2.len()).collect::<Vec<_>>());
        assert!(s[0].2.iter().any(|p| p[1] == 0.6), "the dip survives");
        assert_eq!(h.thinned(10_000, -1.0).map(|(_, _, p)| p.len()).sum::<usize>(), 1200);
        // A flat line is its two ends; the dip keeps its three points.
        let s: Vec<_> = h.thinned(10_000, 0.001).map(|(_, _, p)| p.len()).collect();
        assert_eq!(s, [5, 2]);
    }
}
