//! Rigid obstacles: the box walls and line segments (the funnel). They are static colliders
//! that clamp seeds on their axes (a clamped seed is squashed, with `c = Iso - G(P) < 0`) and
//! that primitive centres can never cross.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// The paper's funnel in the top left of the box: two walls from the mouth down to a throat
/// narrower than a blob, which a blob must squeeze through.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Funnel {
    /// Height of the mouth (top of both walls).
    pub mouth_y: f64,
    /// x of the outer ends of the left and right walls at the mouth.
    pub mouth: (f64, f64),
    /// Height of the throat (bottom of both walls).
    pub throat_y: f64,
    /// x of the inner ends of the walls at the throat.
    pub throat: (f64, f64),
}

impl Default for Funnel {
    fn default() -> Self {
        Funnel { mouth_y: 480.0, mouth: (60.0, 280.0), throat_y: 360.0, throat: (132.0, 208.0) }
    }
}

/// An obstacle as a scene file lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ObstacleSpec {
    /// The four walls of the scene's box.
    Box,
    /// The funnel (its fields default to the paper's layout).
    Funnel(#[serde(default)] Funnel),
    /// A two-sided wall between two points.
    Segment((f64, f64), (f64, f64)),
}

/// A two-sided wall segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub a: DVec2,
    pub b: DVec2,
}

/// Where a ray from a primitive's centre meets an obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray.
    pub t: f64,
    /// Unit normal of the obstacle at the hit, facing the ray's origin.
    pub normal: DVec2,
}

/// A primitive's obstacle rays: along each seed axis from its centre, the first obstacle short
/// of its radius of influence (`Obstacles::ray`), with the segments within that reach
/// (`Obstacles::near`). They depend on the centre and the radius alone (the obstacles are the
/// world's, fixed), so they are kept while both are the bits they were cast from: the passes of
/// a bulge update, and the contact pieces after them, read them again instead of casting each
/// seed's ray in every pass (3% of `funnel-36-high`'s instructions).
#[derive(Clone, Debug)]
pub struct Rays {
    at: DVec2,
    reach: f64,
    /// Whether a box wall is within reach (`Obstacles::near`).
    walls: bool,
    /// The segments within reach.
    near: Vec<u16>,
    /// Each axis' first hit, where any obstacle is within reach (else empty).
    hits: Vec<Option<Hit>>,
}

impl Default for Rays {
    fn default() -> Self {
        Rays { at: DVec2::NAN, reach: f64::NAN, walls: false, near: Vec::new(), hits: Vec::new() }
    }
}

impl Rays {
    /// Casts the rays from `at` along `axes` over `reach`, unless they were cast from these very
    /// bits; returns whether any obstacle is within reach (then `hit` answers for every axis).
    pub fn cast(&mut self, obstacles: &Obstacles, at: DVec2, reach: f64, axes: &[DVec2]) -> bool {
        let same = at.x.to_bits() == self.at.x.to_bits() && at.y.to_bits() == self.at.y.to_bits() && reach.to_bits() == self.reach.to_bits();
        if !same {
            (self.at, self.reach) = (at, reach);
            self.walls = obstacles.near(at, reach, &mut self.near);
            self.hits.clear();
            if self.walls || !self.near.is_empty() {
                self.hits.extend(axes.iter().map(|&u| obstacles.ray(at, u, reach, self.walls, &self.near)));
            }
        }
        !self.hits.is_empty()
    }

    /// The first obstacle along axis `k` short of `t_max` (at most the reach the rays were cast
    /// over): `Obstacles::ray` over `t_max`, the same hit, as the nearest hit short of the reach
    /// is the nearest short of any shorter distance where it lies within that.
    pub fn hit(&self, k: usize, t_max: f64) -> Option<Hit> {
        self.hits[k].filter(|h| h.t < t_max)
    }
}

/// The resolved static colliders of a world.
#[derive(Clone, Debug, Default)]
pub struct Obstacles {
    /// Box walls `[0, w] x [0, h]`, when the scene has them.
    pub walls: Option<DVec2>,
    pub segments: Vec<Segment>,
}

impl Obstacles {
    pub fn from_specs(specs: &[ObstacleSpec], size: DVec2) -> Obstacles {
        let mut o = Obstacles::default();
        for s in specs {
            match *s {
                ObstacleSpec::Box => o.walls = Some(size),
                ObstacleSpec::Funnel(f) => {
                    o.segments.push(Segment {
                        a: DVec2::new(f.mouth.0, f.mouth_y),
                        b: DVec2::new(f.throat.0, f.throat_y),
                    });
                    o.segments.push(Segment {
                        a: DVec2::new(f.mouth.1, f.mouth_y),
                        b: DVec2::new(f.throat.1, f.throat_y),
                    });
                }
                ObstacleSpec::Segment(a, b) => {
                    o.segments.push(Segment { a: DVec2::new(a.0, a.1), b: DVec2::new(b.0, b.1) })
                }
            }
        }
        o
    }

    pub fn is_empty(&self) -> bool {
        self.walls.is_none() && self.segments.is_empty()
    }

    /// The fastest a centre at `p` moving at `v` approaches, along a contact normal, an obstacle
    /// within `reach`: a seed clamped by a wall or segment pushes along that obstacle's normal
    /// (`Hit::normal`), so the approach is `v` toward the wall (a box wall) or across the
    /// segment (either side). 0 with none in reach.
    pub fn approach_speed(&self, p: DVec2, v: DVec2, reach: f64) -> f64 {
        let mut fastest: f64 = 0.0;
        if let Some(w) = self.walls {
            for (gap, speed) in [(p.x, -v.x), (p.y, -v.y), (w.x - p.x, v.x), (w.y - p.y, v.y)] {
                if gap < reach {
                    fastest = fastest.max(speed);
                }
            }
        }
        for s in &self.segments {
            let e = s.b - s.a;
            if point_segment_distance(p, s.a, s.b) < reach && e.length_squared() > 0.0 {
                fastest = fastest.max(v.perp_dot(e).abs() / e.length());
            }
        }
        fastest
    }

    /// Indices of the segments within `reach` of `p` (the ones a primitive's seeds can meet),
    /// and whether any box wall is that close; written into `out`.
    pub fn near(&self, p: DVec2, reach: f64, out: &mut Vec<u16>) -> bool {
        out.clear();
        for (k, s) in self.segments.iter().enumerate() {
            if point_segment_distance(p, s.a, s.b) < reach {
                out.push(k as u16);
            }
        }
        match self.walls {
            Some(w) => p.x < reach || p.y < reach || w.x - p.x < reach || w.y - p.y < reach,
            None => false,
        }
    }

    /// First obstacle hit by the ray `origin + t u`, `0 <= t < t_max`, among the box walls (when
    /// `walls`) and the listed segments.
    pub fn ray(&self, origin: DVec2, u: DVec2, t_max: f64, walls: bool, segs: &[u16]) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut consider = |t: f64, normal: DVec2| {
            if t < t_max && best.is_none_or(|b| t < b.t) {
                best = Some(Hit { t: t.max(0.0), normal });
            }
        };
        if walls {
            if let Some(w) = self.walls {
                if u.x > 0.0 {
                    consider((w.x - origin.x) / u.x, DVec2::NEG_X);
                } else if u.x < 0.0 {
                    consider(-origin.x / u.x, DVec2::X);
                }
                if u.y > 0.0 {
                    consider((w.y - origin.y) / u.y, DVec2::NEG_Y);
                } else if u.y < 0.0 {
                    consider(-origin.y / u.y, DVec2::Y);
                }
            }
        }
        for &k in segs {
            let s = self.segments[k as usize];
            if let Some((t, n)) = ray_segment(origin, u, s.a, s.b) {
                consider(t, n);
            }
        }
        best
    }

    /// Moves a centre travelling from `from` to `to` so that it crosses no obstacle and keeps at
    /// least `clearance` from every segment (a centre on a thin wall would see it on both sides):
    /// returns the allowed end point, and removes from `vel` its component into every obstacle
    /// that stopped it (so a pinned centre does not gather speed).
    pub fn sweep(&self, from: DVec2, to: DVec2, clearance: f64, vel: &mut DVec2) -> DVec2 {
        let mut end = to;
        let d = to - from;
        let len = d.length();
        let stop_into = |n: DVec2, vel: &mut DVec2| *vel -= n * vel.dot(n).min(0.0);
        if len > 0.0 {
            let u = d / len;
            let mut hit: Option<(f64, DVec2)> = None;
            for s in &self.segments {
                if let Some((t, n)) = ray_segment(from, u, s.a, s.b) {
                    if t < len + clearance && hit.is_none_or(|h| t < h.0) {
                        hit = Some((t, n));
                    }
                }
            }
            if let Some((t, n)) = hit {
                end = from + u * (t - clearance).max(0.0);
                stop_into(n, vel);
                // whatever of the motion went into the wall is gone too
                *vel -= u * vel.dot(u).max(0.0) * (1.0 - (t - clearance).max(0.0) / len);
            }
        }
        for s in &self.segments {
            let e = s.b - s.a;
            let k = ((end - s.a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
            let closest = s.a + e * k;
            let off = end - closest;
            let dist = off.length();
            if dist < clearance {
                let n = if dist > 1e-12 {
                    off / dist
                } else {
                    let side = e.perp().normalize();
                    if side.dot(from - s.a) >= 0.0 { side } else { -side }
                };
                end = closest + n * clearance;
                stop_into(n, vel);
            }
        }
        if let Some(w) = self.walls {
            let m = DVec2::splat(clearance.min(0.5 * w.min_element()));
            let c = end.clamp(m, w - m);
            if c.x != end.x {
                stop_into(if end.x < m.x { DVec2::X } else { DVec2::NEG_X }, vel);
            }
            if c.y != end.y {
                stop_into(if end.y < m.y { DVec2::Y } else { DVec2::NEG_Y }, vel);
            }
            end = c;
        }
        end
    }
}

/// Intersection of the ray `o + t u` (t >= 0) with the segment `a-b`: `(t, normal facing o)`.
fn ray_segment(o: DVec2, u: DVec2, a: DVec2, b: DVec2) -> Option<(f64, DVec2)> {
    let e = b - a;
    let denom = u.perp_dot(e);
    if denom.abs() < 1e-15 {
        return None;
    }
    let ao = a - o;
    let t = ao.perp_dot(e) / denom;
    let s = ao.perp_dot(u) / denom;
    if t < 0.0 || !(0.0..=1.0).contains(&s) {
        return None;
    }
    let mut n = e.perp().normalize();
    if n.dot(o - a) < 0.0 {
        n = -n;
    }
    Some((t, n))
}

/// Euclidean distance from `p` to the segment `a-b`.
pub fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let e = b - a;
    let l2 = e.length_squared();
    let s = if l2 > 0.0 { ((p - a).dot(e) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + e * s)).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn approach_speed_is_the_normal_speed_toward_obstacles_in_reach() {
        let o = Obstacles::from_specs(&[ObstacleSpec::Box, ObstacleSpec::Segment((300.0, 300.0), (400.0, 400.0))], DVec2::splat(700.0));
        // falling beside the left wall: only moving toward it counts
        assert_eq!(o.approach_speed(DVec2::new(45.0, 500.0), DVec2::new(30.0, -1500.0), 80.0), 0.0);
        assert_eq!(o.approach_speed(DVec2::new(45.0, 500.0), DVec2::new(-30.0, -1500.0), 80.0), 30.0);
        // above the floor: all of the fall
        assert_eq!(o.approach_speed(DVec2::new(200.0, 60.0), DVec2::new(-30.0, -1500.0), 80.0), 1500.0);
        // near the diagonal segment: the speed across it, from either side
        let across = o.approach_speed(DVec2::new(350.0, 360.0), DVec2::new(0.0, -100.0), 80.0);
        assert!((across - 100.0 / 2f64.sqrt()).abs() < 1e-9, "{across}");
        // nothing in reach
        assert_eq!(o.approach_speed(DVec2::new(200.0, 600.0), DVec2::new(0.0, -100.0), 20.0), 0.0);
    }

    #[test]
    fn ray_meets_floor_and_segment() {
        let o = Obstacles::from_specs(&[ObstacleSpec::Box, ObstacleSpec::Segment((0.0, 100.0), (200.0, 100.0))], DVec2::splat(700.0));
        let h = o.ray(DVec2::new(100.0, 30.0), DVec2::NEG_Y, 80.0, true, &[]).unwrap();
        assert!((h.t - 30.0).abs() < 1e-12 && h.normal == DVec2::Y);
        let h = o.ray(DVec2::new(100.0, 30.0), DVec2::Y, 80.0, false, &[0]).unwrap();
        assert!((h.t - 70.0).abs() < 1e-12 && (h.normal - DVec2::NEG_Y).length() < 1e-12);
        assert!(o.ray(DVec2::new(300.0, 30.0), DVec2::Y, 80.0, false, &[0]).is_none());
    }

    #[test]
    fn kept_rays_are_the_rays_cast_from_where_the_centre_is() {
        let specs = [ObstacleSpec::Box, ObstacleSpec::Segment((0.0, 100.0), (200.0, 100.0)), ObstacleSpec::Segment((150.0, 0.0), (250.0, 90.0))];
        let o = Obstacles::from_specs(&specs, DVec2::splat(700.0));
        let axes: Vec<DVec2> = (0..60).map(|k| DVec2::from_angle(k as f64 * std::f64::consts::TAU / 60.0)).collect();
        let mut rays = Rays::default();
        let reach = 80.0;
        let mut near = Vec::new();
        // near the floor, under a segment and beside another; then in the open; then back
        for p in [DVec2::new(160.0, 40.0), DVec2::new(160.0, 40.0), DVec2::new(400.0, 400.0), DVec2::new(10.0, 60.0), DVec2::new(160.0, 40.0)] {
            let walls = o.near(p, reach, &mut near);
            let any = rays.cast(&o, p, reach, &axes);
            assert_eq!(any, walls || !near.is_empty(), "{p}");
            assert_eq!((rays.walls, &rays.near), (walls, &near));
            if !any {
                continue;
            }
            let mut hits = 0;
            for (k, &u) in axes.iter().enumerate() {
                // over the reach and over half of it (a lone primitive's seeds), hit for hit
                for t_max in [reach, 0.5 * reach, 0.31 * reach] {
                    assert_eq!(rays.hit(k, t_max), o.ray(p, u, t_max, walls, &near), "{p} axis {k} over {t_max}");
                }
                hits += rays.hit(k, reach).is_some() as usize;
            }
            assert!(hits > 0, "{p}");
        }
        // nothing to hit in a world without obstacles
        let none = Obstacles::from_specs(&[], DVec2::splat(700.0));
        assert!(!rays.cast(&none, DVec2::new(10.0, 10.0), reach, &axes));
        assert!(rays.near.is_empty() && !rays.walls);
    }

    #[test]
    fn sweep_stops_a_centre_at_a_wall() {
        let o = Obstacles::from_specs(&[ObstacleSpec::Segment((0.0, 100.0), (200.0, 100.0))], DVec2::splat(700.0));
        let mut v = DVec2::new(10.0, -650.0);
        let end = o.sweep(DVec2::new(50.0, 150.0), DVec2::new(50.0, -500.0), 0.5, &mut v);
        assert!((end.y - 100.5).abs() < 1e-9, "{end}");
        assert_eq!(v, DVec2::new(10.0, 0.0));
        // a centre sliding onto a wall's end is pushed clear of it, and stops gathering speed
        let mut v = DVec2::new(-100.0, 0.0);
        let end = o.sweep(DVec2::new(210.0, 100.0), DVec2::new(203.0, 100.0), 4.0, &mut v);
        assert!((end - DVec2::new(204.0, 100.0)).length() < 1e-9, "{end}");
        assert_eq!(v, DVec2::ZERO);
        // pinned in a corner of the box: both components into the walls go
        let o = Obstacles::from_specs(&[ObstacleSpec::Box], DVec2::splat(700.0));
        let mut v = DVec2::new(-5.0, -7.0);
        let end = o.sweep(DVec2::new(0.5, 0.5), DVec2::new(-1.0, -1.0), 0.5, &mut v);
        assert_eq!((end, v), (DVec2::splat(0.5), DVec2::ZERO));
    }
}
