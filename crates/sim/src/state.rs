//! The simulation state, laid out as structures of arrays (one array per quantity).

use glam::DVec2;

/// Marker for "no primitive" in `u32` index fields.
pub const NONE: u32 = u32::MAX;

/// All primitives: body primitives first (they carry seeds), bulges after them.
#[derive(Debug, Default)]
pub struct Primitives {
    /// Stable identity, kept across removals and saves.
    pub id: Vec<u32>,
    pub pos: Vec<DVec2>,
    pub vel: Vec<DVec2>,
    pub mass: Vec<f64>,
    /// Radius of influence `R` (the field reaches zero there).
    pub radius: Vec<f64>,
    /// Strength `s`: `F_i(P) = s f(|P - x_i|^2 / R^2)`.
    pub strength: Vec<f64>,
    /// Material index.
    pub material: Vec<u16>,
    /// Object (influence-graph component) id.
    pub object: Vec<u32>,
    /// For a bulge, the index of its parent body primitive; `NONE` for body primitives.
    pub bulge_of: Vec<u32>,
}

/// By hand so that `clone_from` (the step guard's snapshot, every step) reuses each array's
/// memory; the derived one allocates them all anew.
impl Clone for Primitives {
    fn clone(&self) -> Self {
        let mut p = Primitives::default();
        p.clone_from(self);
        p
    }

    fn clone_from(&mut self, s: &Self) {
        self.id.clone_from(&s.id);
        self.pos.clone_from(&s.pos);
        self.vel.clone_from(&s.vel);
        self.mass.clone_from(&s.mass);
        self.radius.clone_from(&s.radius);
        self.strength.clone_from(&s.strength);
        self.material.clone_from(&s.material);
        self.object.clone_from(&s.object);
        self.bulge_of.clone_from(&s.bulge_of);
    }
}

impl Primitives {
    /// The body primitive that carries primitive `j`: `j` itself, or a bulge's parent (a bulge
    /// moves with it and passes its reactions on to it).
    pub fn body_of(&self, j: usize) -> usize {
        match self.bulge_of[j] {
            NONE => j,
            parent => parent as usize,
        }
    }

    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    pub fn push(&mut self, p: Primitive) {
        self.id.push(p.id);
        self.pos.push(p.pos);
        self.vel.push(p.vel);
        self.mass.push(p.mass);
        self.radius.push(p.radius);
        self.strength.push(p.strength);
        self.material.push(p.material);
        self.object.push(p.object);
        self.bulge_of.push(p.bulge_of);
    }

    /// Drops every primitive from index `n` on (the bulges, when `n` is the body count).
    pub fn truncate(&mut self, n: usize) {
        self.id.truncate(n);
        self.pos.truncate(n);
        self.vel.truncate(n);
        self.mass.truncate(n);
        self.radius.truncate(n);
        self.strength.truncate(n);
        self.material.truncate(n);
        self.object.truncate(n);
        self.bulge_of.truncate(n);
    }

    /// Keeps the primitives that `map` numbers (drops those it sends to `NONE`), each at index
    /// `map[j]`: an order-keeping renumbering, as `Neighbours::retain` takes it.
    pub fn retain(&mut self, map: &[u32]) {
        let mut kept = 0;
        for (j, &to) in map.iter().enumerate() {
            if to != NONE {
                if to as usize != j {
                    self.put(to as usize, self.get(j));
                }
                kept += 1;
            }
        }
        self.truncate(kept);
    }

    fn put(&mut self, i: usize, p: Primitive) {
        self.id[i] = p.id;
        self.pos[i] = p.pos;
        self.vel[i] = p.vel;
        self.mass[i] = p.mass;
        self.radius[i] = p.radius;
        self.strength[i] = p.strength;
        self.material[i] = p.material;
        self.object[i] = p.object;
        self.bulge_of[i] = p.bulge_of;
    }

    pub fn get(&self, i: usize) -> Primitive {
        Primitive {
            id: self.id[i],
            pos: self.pos[i],
            vel: self.vel[i],
            mass: self.mass[i],
            radius: self.radius[i],
            strength: self.strength[i],
            material: self.material[i],
            object: self.object[i],
            bulge_of: self.bulge_of[i],
        }
    }
}

/// One primitive, by value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primitive {
    pub id: u32,
    pub pos: DVec2,
    pub vel: DVec2,
    pub mass: f64,
    pub radius: f64,
    pub strength: f64,
    pub material: u16,
    pub object: u32,
    pub bulge_of: u32,
}

/// Seed flags.
pub mod flags {
    /// Drawn: no other primitive of the same object dominates the field here (eq. [3]).
    pub const VALID: u8 = 1;
    /// Under a contraction field or clamped by an obstacle (`c < 0`).
    pub const SQUASHED: u8 = 2;
    /// Stopped by an obstacle on its axis.
    pub const CLAMPED: u8 = 4;
    /// Squeezed onto its primitive's centre (`t = 0`).
    pub const COLLAPSED: u8 = 8;
    /// Still inside at the radius of influence (inside a blended object).
    pub const AT_MAX: u8 = 16;
    /// Its last migration found a root of its own primitive's field and bulges alone (no other
    /// primitive reached it, no obstacle stopped it), which ride rigidly with the primitive:
    /// until a bulge update the root stays where it is, and a substep may keep it while no
    /// obstacle comes within it (see `migrate`).
    pub const RIGID: u8 = 32;
    /// The same for its last bulge-free pass (`t0`: a root of its own primitive's field alone).
    pub const RIGID0: u8 = 64;
    /// Both (a moved primitive's seeds clear them: its bulges stay behind).
    pub const KEPT_ROOTS: u8 = RIGID | RIGID0;
}

/// One seed: the distance `t` from its primitive's centre along its fixed axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Seed {
    /// Distance along the axis after the last pass (what is drawn).
    pub t: f64,
    /// Distance found by the first pass of the last bulge update, without bulges.
    pub t0: f64,
    /// Equilibrium distance: `t0` of the last first pass in which the seed was not squashed
    /// (paper, section 3.1).
    pub t_eq: f64,
    /// Contraction value `c <= 0` at the seed: the sum over contracting objects of
    /// `Iso - F_B(P)` (eq. [4]) plus, where an obstacle clamps it, `Iso - G(P)`.
    pub c: f64,
    pub flags: u8,
    /// Field evaluations the last migration used.
    pub evals: u8,
    /// For an invalid seed, the primitive that dominates it (an influence-graph edge).
    pub dominated_by: u32,
    /// The obstacle's part of `c` (`Iso - G(P)` where an obstacle clamps the seed, else 0), and
    /// whether another object contracts it (the rest of `c`): what the contact pieces are made
    /// from when a pass leaves them for later (`migrate::contact_output`).
    pub c_obstacle: f64,
    pub contracted: bool,
}

impl Seed {
    pub fn valid(&self) -> bool {
        self.flags & flags::VALID != 0
    }
    pub fn squashed(&self) -> bool {
        self.flags & flags::SQUASHED != 0
    }
}

/// The fixed seed axes `u_k = (cos 2 pi k / N, sin 2 pi k / N)` (paper, section 2.2).
pub fn axes(n: usize) -> Vec<DVec2> {
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            DVec2::new(a.cos(), a.sin())
        })
        .collect()
}

/// Seed index `k % n` for `k < 2 n` (at most one lap past the last seed), by one comparison
/// instead of a division: the loops over a primitive's seeds that wrap from the last to the
/// first (an object's area from its runs took about 500 divisions).
#[inline]
pub fn wrap(k: usize, n: usize) -> usize {
    debug_assert!(k < 2 * n);
    if k >= n {
        k - n
    } else {
        k
    }
}
