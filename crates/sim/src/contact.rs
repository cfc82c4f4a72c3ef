//! Contact pieces: the reactions of squashed seeds (eq. [6]) and what they need to be evaluated
//! again between surface updates.
//!
//! A squashed seed of primitive `i` pressed by object `B` (or clamped by an obstacle) pushes
//! with `R = k_c (-c) (1 - lambda v_n) N w` (eq. [6] with Hunt-Crossley damping), `-c` its
//! compression, `N` the contact normal, `w` the seed's arc and `v_n` the approach speed. The
//! migration records one piece per such contact; the reaction is evaluated from the piece in
//! every substep, with the velocities of that substep. In a substep where the seeds were not
//! migrated again (only with the experimental `solver.reuse_surface`, see
//! `World::surface_moving`), the compression is carried to where the primitives are by its
//! first-order change:
//!
//! `-c = -c_0 - s (d . N)`, `d = (x_i - x_i0) - (x_B - x_B0)`,
//!
//! with `x_B` the field-weighted centre of `B`'s members at the seed and `s` the rate at which the
//! compression grows as the two surfaces approach: half the slope `|grad F_B|` for another
//! object (the contact line `F_A = F_B` moves half as far as the primitive between two surfaces
//! of about equal slope) and for an obstacle the own field's slope along the seed's axis over the
//! cosine between the axis and the wall's normal (a wall does not give way, and the point where
//! the axis meets it comes closer by the approach over that cosine). Right after a migration `d`
//! is exactly zero and the reaction has the very bits of eq. [6] at the seed.

use glam::DVec2;

use crate::state::Primitives;

/// What a contact piece touches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Touching {
    Object(u32),
    Obstacle,
}

/// One squashed seed's contact, as its migration found it.
#[derive(Clone, Copy, Debug)]
pub struct ContactPiece {
    pub with: Touching,
    /// `N`: the direction the reaction pushes the seed's primitive.
    pub normal: DVec2,
    /// The seed's arc `w`.
    pub arc: f64,
    /// `-c` at the migration.
    pub compression: f64,
    /// `s`: growth of `-c` per unit of approach along `-N`.
    pub slope: f64,
    /// The pressing object's members in the primitive's `shares`: `(j, F_j)` over its bodies
    /// whose disc, or one of whose bulges', holds the seed.
    pub shares: (u32, u32),
    /// `F_B` at the seed (the sum of the shares' fields).
    pub field: f64,
    /// `x_B0`, the members' field-weighted centre at the migration, where the pieces are carried
    /// (`Pieces::carry`; zero elsewhere, where no evaluation reads it).
    pub centre: DVec2,
    /// The reaction on the seed's primitive, as last evaluated.
    pub force: DVec2,
    /// `-d|R|/d(approach)` and `-d|R|/d(approach speed)` where it was last evaluated: the
    /// piece's stiffness `k_c w s (1 - lambda v_n)` and damping `k_c w (-c) lambda` (zero where
    /// it does not push), for the implicit solve (see `implicit`).
    pub kappa: f64,
    pub delta: f64,
}

impl ContactPiece {
    /// A piece against an obstacle.
    pub fn obstacle(normal: DVec2, arc: f64, compression: f64, slope: f64) -> ContactPiece {
        ContactPiece { with: Touching::Obstacle, normal, arc, compression, slope, shares: (0, 0), field: 0.0, centre: DVec2::ZERO, force: DVec2::ZERO, kappa: 0.0, delta: 0.0 }
    }
}

/// A primitive's contact pieces and the state they were recorded in (buffers reused).
#[derive(Clone, Debug, Default)]
pub struct Pieces {
    pub pieces: Vec<ContactPiece>,
    /// `(j, F_j(seed))` of every piece's pressing bodies (`F_j` their fields and their bulges'
    /// summed, see `push_object`), piece after piece.
    pub shares: Vec<(u32, f64)>,
    /// The primitive's centre at the migration, `x_i0`.
    pub at: DVec2,
    /// Whether no primitive has moved since the pieces were recorded (from `clear` to the first
    /// `evaluate`): every pressing centre is then where it was recorded, and `evaluate` skips it.
    fresh: bool,
    /// Whether the pieces may be evaluated again after the primitives move, before the next
    /// migration records new ones (the experimental `solver.reuse_surface`): only then does each
    /// piece keep its pressing centre (`ContactPiece::centre`), which every evaluation but the
    /// first reads. Otherwise every evaluation is a first one.
    carry: bool,
}

impl Pieces {
    /// Forgets the pieces before a migration records new ones at centre `at`, to be evaluated
    /// again after the primitives move only if `carry` (see `Pieces::carry`).
    pub fn clear(&mut self, at: DVec2, carry: bool) {
        self.pieces.clear();
        self.shares.clear();
        self.at = at;
        self.fresh = true;
        self.carry = carry;
    }

    /// The members of a piece, `(j, F_j)`.
    pub fn members(&self, p: &ContactPiece) -> &[(u32, f64)] {
        &self.shares[p.shares.0 as usize..p.shares.1 as usize]
    }

    /// The field-weighted centre of the members of a piece, `sum F_j x_j / F_B`, where the
    /// primitives are now.
    fn pressing_centre(&self, prims: &Primitives, p: &ContactPiece) -> DVec2 {
        let mut pos = DVec2::ZERO;
        for &(j, fj) in self.members(p) {
            pos += prims.pos[j as usize] * fj;
        }
        pos / p.field
    }

    /// The field-weighted velocity of the members of a piece, `sum F_j v_j / F_B`.
    fn pressing_velocity(&self, prims: &Primitives, p: &ContactPiece) -> DVec2 {
        let mut vel = DVec2::ZERO;
        for &(j, fj) in self.members(p) {
            vel += prims.vel[j as usize] * fj;
        }
        vel / p.field
    }

    /// Records a piece against object `object` whose members in reach of the seed are `members`
    /// (`(j, F_j)`, `F_j > 0` or not), with `F_B = field`. A bulge's field is its parent's share:
    /// it moves with its parent at its parent's velocity and its reaction acts on its parent, so
    /// the piece keeps one share per body, `(body, sum of F_j over it and its bulges)`, which
    /// the forces, the pressing centre and velocity and the implicit solve read as they would
    /// the terms apart. (Until session 32 each bulge was a share of its own: in a resting
    /// `funnel-36-high`, where each blob carries about five bulges, a piece held about twice
    /// as many.)
    #[allow(clippy::too_many_arguments)]
    pub fn push_object(&mut self, prims: &Primitives, object: u32, normal: DVec2, arc: f64, compression: f64, slope: f64, field: f64, members: impl Iterator<Item = (u32, f64)>) {
        let start = self.shares.len() as u32;
        for (j, fj) in members {
            let body = prims.body_of(j as usize) as u32;
            match self.shares[start as usize..].iter_mut().find(|(k, _)| *k == body) {
                Some(share) => share.1 += fj,
                None => self.shares.push((body, fj)),
            }
        }
        let mut p = ContactPiece { with: Touching::Object(object), normal, arc, compression, slope, shares: (start, self.shares.len() as u32), field, centre: DVec2::ZERO, force: DVec2::ZERO, kappa: 0.0, delta: 0.0 };
        if self.carry {
            p.centre = self.pressing_centre(prims, &p);
        }
        self.pieces.push(p);
    }

    /// Evaluates every piece of primitive `i` where the primitives are now: returns the sum of
    /// the reactions on `i` and pushes the equal and opposite ones, shared among each pressing
    /// object's bodies in proportion to their field at the seed (with their bulges'), onto
    /// `reactions`. Right after the pieces were recorded the pressing centres are where they were
    /// (`fresh`), and only the members' velocities are summed.
    pub fn evaluate(&mut self, prims: &Primitives, i: usize, stiffness: f64, damping: f64, reactions: &mut Vec<(u32, DVec2)>) -> DVec2 {
        let (x, v) = (prims.pos[i], prims.vel[i]);
        let moved = x - self.at;
        // without `carry` the pieces are evaluated once between migrations: as just recorded
        let fresh = std::mem::replace(&mut self.fresh, false) || !self.carry;
        let mut total = DVec2::ZERO;
        for k in 0..self.pieces.len() {
            let p = self.pieces[k];
            let (d, v_b) = match p.with {
                Touching::Obstacle => (moved, DVec2::ZERO),
                // the centre has not moved: `centre - p.centre` would be exactly zero
                Touching::Object(_) if fresh => (moved, self.pressing_velocity(prims, &p)),
                Touching::Object(_) => (moved - (self.pressing_centre(prims, &p) - p.centre), self.pressing_velocity(prims, &p)),
            };
            let compression = (p.compression - p.slope * d.dot(p.normal)).max(0.0);
            let hc = (1.0 - damping * (v - v_b).dot(p.normal)).max(0.0);
            let mag = p.arc * compression * stiffness * hc;
            let force = p.normal * mag;
            let piece = &mut self.pieces[k];
            piece.force = force;
            (piece.kappa, piece.delta) = if mag > 0.0 { (p.arc * stiffness * p.slope * hc, p.arc * stiffness * compression * damping) } else { (0.0, 0.0) };
            total += force;
            if let Touching::Object(_) = p.with {
                for &(j, fj) in self.members(&p) {
                    if fj > 0.0 {
                        reactions.push((j, -force * (fj / p.field)));
                    }
                }
            }
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{Primitive, NONE};

    fn two() -> Primitives {
        let mut p = Primitives::default();
        let a = Primitive { id: 0, pos: DVec2::ZERO, vel: DVec2::ZERO, mass: 1.0, radius: 80.0, strength: 1.0, material: 0, object: 0, bulge_of: NONE };
        p.push(a);
        p.push(Primitive { id: 1, pos: DVec2::new(70.0, 0.0), object: 1, ..a });
        p
    }

    #[test]
    fn a_piece_grows_as_the_surfaces_approach_and_lets_go_when_they_part() {
        let mut prims = two();
        let mut pieces = Pieces::default();
        pieces.clear(prims.pos[0], true);
        // primitive 1 presses 0 from +x: the reaction pushes 0 toward -x
        pieces.push_object(&prims, 1, -DVec2::X, 2.0, 0.1, 0.5 * 0.02, 0.6, [(1u32, 0.6)].into_iter());
        let mut reactions = Vec::new();
        let f0 = pieces.evaluate(&prims, 0, 2000.0, 0.0, &mut reactions);
        assert_eq!(f0, DVec2::new(-2.0 * 0.1 * 2000.0, 0.0), "right after the migration: eq. [6] itself");
        assert_eq!(reactions, vec![(1, -f0)]);
        // evaluated again where nothing moved, by the full path (the first skipped the pressing
        // centre): the very bits
        reactions.clear();
        assert_eq!(pieces.evaluate(&prims, 0, 2000.0, 0.0, &mut reactions).to_array().map(f64::to_bits), f0.to_array().map(f64::to_bits));
        // 1 comes 3 units closer: -c grows by s * 3
        prims.pos[1].x -= 3.0;
        reactions.clear();
        let f1 = pieces.evaluate(&prims, 0, 2000.0, 0.0, &mut reactions);
        assert!((f1.x - -2.0 * (0.1 + 0.01 * 3.0) * 2000.0).abs() < 1e-9, "{f1}");
        // a common move changes nothing
        prims.pos[0].y += 5.0;
        prims.pos[1].y += 5.0;
        reactions.clear();
        assert!((pieces.evaluate(&prims, 0, 2000.0, 0.0, &mut reactions) - f1).length() < 1e-9);
        // they part by 20: the compression would be negative, and the piece pushes no more
        prims.pos[1].x += 23.0;
        reactions.clear();
        assert_eq!(pieces.evaluate(&prims, 0, 2000.0, 0.0, &mut reactions), DVec2::ZERO);
        // approaching at 100 units/s with damping 0.004: the Hunt-Crossley factor 1.4
        prims.pos[1].x -= 20.0;
        prims.vel[1].x = -100.0;
        reactions.clear();
        let f = pieces.evaluate(&prims, 0, 2000.0, 0.004, &mut reactions);
        assert!((f.x - f0.x * 1.4).abs() < 1e-9, "{f} against {}", f0 * 1.4);
    }

    #[test]
    fn pieces_not_carried_keep_no_pressing_centre() {
        let prims = two();
        let mut pieces = Pieces::default();
        let push = |pieces: &mut Pieces| pieces.push_object(&prims, 1, -DVec2::X, 2.0, 0.1, 0.5 * 0.02, 0.6, [(1u32, 0.6)].into_iter());
        pieces.clear(prims.pos[0], true);
        push(&mut pieces);
        assert_eq!(pieces.pieces[0].centre, prims.pos[1], "carried: the pressing body's centre");
        pieces.clear(prims.pos[0], false);
        push(&mut pieces);
        assert_eq!(pieces.pieces[0].centre, DVec2::ZERO, "not carried: none kept");
        // evaluated twice between migrations (which a world that does not carry them never
        // does), both read the pieces as just recorded: eq. [6] itself
        let mut reactions = Vec::new();
        let f0 = pieces.evaluate(&prims, 0, 2000.0, 0.0, &mut reactions);
        assert_eq!(f0, DVec2::new(-2.0 * 0.1 * 2000.0, 0.0));
        assert_eq!(pieces.evaluate(&prims, 0, 2000.0, 0.0, &mut reactions), f0);
    }

    #[test]
    fn an_obstacle_piece_follows_the_primitive_alone() {
        let mut prims = two();
        let mut pieces = Pieces::default();
        pieces.clear(prims.pos[0], true);
        pieces.pieces.push(ContactPiece::obstacle(DVec2::Y, 1.0, 0.05, 0.02));
        let mut reactions = Vec::new();
        prims.pos[0].y -= 1.0; // one unit further into the wall below
        prims.pos[1].y += 9.0; // the other primitive does not matter
        let f = pieces.evaluate(&prims, 0, 1000.0, 0.0, &mut reactions);
        assert!((f.y - (0.05 + 0.02) * 1000.0).abs() < 1e-9, "{f}");
        assert!(reactions.is_empty());
    }
}
