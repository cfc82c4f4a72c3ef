//! Linearly implicit Euler for the stiff forces (`solver.implicit`, session 12): the contact
//! pieces' reactions (eq. [6] with Hunt-Crossley damping), the contact core and the cohesion
//! springs are each a coupling along one normal `N` between a body primitive `i` and a weighted
//! group of primitives (the pressing members `j` with their shares `s_j`, which sum to 1; a
//! wall is no one). With `g = J^T N` (`J v = v_i - sum s_j v_j`), a coupling's force on every
//! body is `f g`, and the step solves one backward-Euler step of the linearised forces
//!
//! `(M + sum (h^2 kappa + h delta) g g^T) dv = h (F + M a_g) - h^2 sum kappa g (g . v)`,
//!
//! `kappa = -df/d(g . x)` and `delta = -df/d(g . v)` each coupling's stiffness and damping where
//! the substep starts (`F` the explicit forces there, `a_g` gravity), then `v += dv`. The matrix
//! is symmetric positive definite, so preconditioned conjugate gradients (block Jacobi) solve
//! it, and every coupling's terms on `i` and on its group sum to zero: momentum is kept to the
//! solve's residual. A stiff or strongly damped contact is then stable at any substep, and the
//! step needs only the substeps its CFL bound asks for. Each body's right-hand side and row
//! of `A` are summed over its places among the couplings' nodes in their order (the order one
//! pass over the couplings would add them in), and `A p` row by row, rows in tasks
//! (`ROWS_PER_TASK`); the iterations' dot products run in a fixed order on one thread: the same
//! bits for any thread count.

use glam::DVec2;
use rayon::prelude::*;

/// Relative residual `|r| / |b|` (preconditioned norm) at which the solve stops.
pub const SOLVE_TOLERANCE: f64 = 1e-6;
/// Most conjugate-gradient iterations of one solve.
pub const MAX_ITERATIONS: u32 = 200;

/// Bodies per task of the rows' assembly and of `A p` (the landing `rain-1000` assembles
/// 8,000 to 25,000 couplings a substep, 0.45 to 2.2 ms on one thread as one pass over the
/// couplings; its iterations take 13 to 22 microseconds each). A solve of one task's rows (a
/// funnel's) runs on the calling thread.
const ROWS_PER_TASK: usize = 128;

/// No place in the row at hand (`Couplings::slots`).
const NO_SLOT: u32 = u32::MAX;

/// A row of `A`'s off-diagonal blocks: `(column, block)`.
type Row = Vec<(u32, [f64; 3])>;

/// Couplings per task of their terms (`g . v`, the coefficients).
const COUPLINGS_PER_TASK: usize = 1024;

/// The stiff couplings of one substep, and the solver's scratch (buffers reused).
#[derive(Clone, Debug, Default)]
pub struct Couplings {
    body: Vec<u32>,
    normal: Vec<DVec2>,
    kappa: Vec<f64>,
    delta: Vec<f64>,
    /// Each coupling's range in `members`.
    range: Vec<(u32, u32)>,
    /// `(j, s_j)`, body indices.
    members: Vec<(u32, f64)>,
    coeff: Vec<f64>,
    /// Per coupling, `-h^2 kappa (g . v)`: its term of the right-hand side along `g`.
    load: Vec<f64>,
    /// Per body, its places among the couplings' nodes, `(coupling, node)` (node 0 the body,
    /// `k + 1` member `k`), in their order: `incident[start[a]..start[a + 1]]`; `next` is the
    /// fill's cursor.
    incident: Vec<(u32, u32)>,
    start: Vec<u32>,
    next: Vec<u32>,
    /// Per task of `ROWS_PER_TASK` rows, each body's place in the row at hand (`NO_SLOT` where
    /// it has none; every row puts back what it set).
    slots: Vec<Vec<u32>>,
    /// The 2x2 diagonal blocks of `A` (xx, xy, yy), also the block-Jacobi preconditioner.
    diagonal: Vec<[f64; 3]>,
    /// The off-diagonal blocks of `A`, row by row: `(column, block)` in the order the
    /// couplings first reach them (assembled once a solve, so that an iteration reads each
    /// block once instead of every coupling's members twice).
    rows: Vec<Row>,
    r: Vec<DVec2>,
    z: Vec<DVec2>,
    p: Vec<DVec2>,
    ap: Vec<DVec2>,
}

impl Couplings {
    pub fn clear(&mut self) {
        self.body.clear();
        self.normal.clear();
        self.kappa.clear();
        self.delta.clear();
        self.range.clear();
        self.members.clear();
    }

    /// The number of couplings.
    fn len(&self) -> usize {
        self.body.len()
    }

    /// Adds a coupling of body `i` along `normal` (the direction its force pushes `i`) with
    /// stiffness `kappa` and damping `delta` (each at least 0), against the group `members`
    /// (`(j, s_j)`, empty for a wall). Nothing is added where both are zero. A member that comes
    /// more than once counts with the sum of its shares (`g` is linear in them); the contact
    /// pieces give each pressing body once, with its bulges' fields in its share
    /// (`Pieces::push_object`), and the core and cohesion give one member.
    pub fn push(&mut self, i: usize, normal: DVec2, kappa: f64, delta: f64, members: impl Iterator<Item = (u32, f64)>) {
        if kappa <= 0.0 && delta <= 0.0 {
            return;
        }
        let start = self.members.len() as u32;
        self.members.extend(members);
        self.body.push(i as u32);
        self.normal.push(normal);
        self.kappa.push(kappa.max(0.0));
        self.delta.push(delta.max(0.0));
        self.range.push((start, self.members.len() as u32));
    }

    /// Appends `other`'s couplings, in their order (as if each had been pushed here).
    pub fn append(&mut self, other: &Couplings) {
        let offset = self.members.len() as u32;
        self.body.extend_from_slice(&other.body);
        self.normal.extend_from_slice(&other.normal);
        self.kappa.extend_from_slice(&other.kappa);
        self.delta.extend_from_slice(&other.delta);
        self.range.extend(other.range.iter().map(|&(a, b)| (a + offset, b + offset)));
        self.members.extend_from_slice(&other.members);
    }

    /// `g . x` of coupling `l`.
    fn project(&self, l: usize, x: &[DVec2]) -> f64 {
        let (a, b) = self.range[l];
        let mut rel = x[self.body[l] as usize];
        for &(j, s) in &self.members[a as usize..b as usize] {
            rel -= x[j as usize] * s;
        }
        rel.dot(self.normal[l])
    }

    /// `y += c g` for coupling `l`.
    #[cfg(test)]
    fn spread(&self, l: usize, c: f64, y: &mut [DVec2]) {
        let f = self.normal[l] * c;
        y[self.body[l] as usize] += f;
        let (a, b) = self.range[l];
        for &(j, s) in &self.members[a as usize..b as usize] {
            y[j as usize] -= f * s;
        }
    }

    /// `y = A x`, from the assembled blocks (rows in parallel).
    fn apply(&self, x: &[DVec2], y: &mut [DVec2]) {
        let row = |(a, y): (usize, &mut DVec2)| {
            let mut sum = times(&self.diagonal[a], x[a]);
            for (b, block) in &self.rows[a] {
                sum += times(block, x[*b as usize]);
            }
            *y = sum;
        };
        // one task's rows on this thread: a pool's hand-off costs more than a funnel's rows
        if y.len() <= ROWS_PER_TASK {
            y.iter_mut().enumerate().for_each(row);
        } else {
            y.par_iter_mut().enumerate().with_min_len(ROWS_PER_TASK).for_each(row);
        }
    }

    /// Lists each body's places among the couplings' nodes in their order (`incident`).
    fn index_incidence(&mut self, n: usize) {
        self.start.clear();
        self.start.resize(n + 1, 0);
        for l in 0..self.len() {
            self.start[self.body[l] as usize + 1] += 1;
        }
        for &(j, _) in &self.members {
            self.start[j as usize + 1] += 1;
        }
        for a in 0..n {
            self.start[a + 1] += self.start[a];
        }
        self.next.clear();
        self.next.extend_from_slice(&self.start[..n]);
        self.incident.clear();
        self.incident.resize(self.start[n] as usize, (0, 0));
        for l in 0..self.len() {
            let (lo, hi) = (self.range[l].0 as usize, self.range[l].1 as usize);
            let body = self.body[l];
            for (node, a) in std::iter::once(body).chain(self.members[lo..hi].iter().map(|&(j, _)| j)).enumerate() {
                let at = &mut self.next[a as usize];
                self.incident[*at as usize] = (l as u32, node as u32);
                *at += 1;
            }
        }
    }

    /// Assembles each body's right-hand side `h (F + M a_g)` plus its share of every coupling's
    /// `load g`, and `A`'s row of blocks: the masses, and each coupling's `c g g^T` over the pairs
    /// of its nodes (`i` with weight 1, its members with `-s_j`). Row by row in parallel: a row's
    /// sums take its couplings in their order, as one pass over the couplings would.
    fn assemble(&mut self, mass: &[f64], base: impl Fn(usize) -> DVec2 + Sync, r: &mut Vec<DVec2>) {
        let n = mass.len();
        self.index_incidence(n);
        self.diagonal.clear();
        self.diagonal.extend(mass.iter().map(|&m| [m, 0.0, m]));
        if self.rows.len() < n {
            self.rows.resize_with(n, Vec::new);
        }
        r.clear();
        r.resize(n, DVec2::ZERO);
        let tasks = n.div_ceil(ROWS_PER_TASK);
        if self.slots.len() < tasks {
            self.slots.resize_with(tasks, Vec::new);
        }
        for slot in &mut self.slots[..tasks] {
            if slot.len() != n {
                slot.clear();
                slot.resize(n, NO_SLOT);
            }
        }
        let (mut diagonal, mut rows, mut slots) = (std::mem::take(&mut self.diagonal), std::mem::take(&mut self.rows), std::mem::take(&mut self.slots));
        let this = &*self;
        let row_of = |a: usize, diagonal: &mut [f64; 3], row: &mut Row, r: &mut DVec2, slot: &mut [u32]| {
            *r = base(a);
            row.clear();
            for &(l, node) in &this.incident[this.start[a] as usize..this.start[a + 1] as usize] {
                let l = l as usize;
                let (nrm, c) = (this.normal[l], this.coeff[l]);
                let f = nrm * this.load[l];
                let (body, members) = (this.body[l], &this.members[this.range[l].0 as usize..this.range[l].1 as usize]);
                // node a's (weight `wa`) pairs with each node b of the coupling (weight `wb`: 1
                // for the body, `-s_j` for a member), `wa wb c` each (`wa c` the body's: the
                // product with 1 is exact)
                let mut add = |b: u32, w: f64| {
                    let block = [w * nrm.x * nrm.x, w * nrm.x * nrm.y, w * nrm.y * nrm.y];
                    let target = if b as usize == a {
                        &mut *diagonal
                    } else {
                        let at = &mut slot[b as usize];
                        if *at == NO_SLOT {
                            *at = row.len() as u32;
                            row.push((b, [0.0; 3]));
                        }
                        &mut row[*at as usize].1
                    };
                    for (t, v) in target.iter_mut().zip(block) {
                        *t += v;
                    }
                };
                let mut pairs = |wa: f64| {
                    add(body, wa * c);
                    for &(j, s) in members {
                        add(j, wa * -s * c);
                    }
                };
                // as one pass would: `y[i] += f` for the body, `y[j] -= f s_j` for a member
                if node == 0 {
                    *r += f;
                    pairs(1.0);
                } else {
                    let s = members[node as usize - 1].1;
                    *r -= f * s;
                    pairs(-s);
                }
            }
            for &(b, _) in row.iter() {
                slot[b as usize] = NO_SLOT;
            }
        };
        // the rows `first..` of one task
        let task = |first: usize, d: &mut [[f64; 3]], rw: &mut [Row], r: &mut [DVec2], slot: &mut [u32]| {
            for (k, ((d, row), r)) in d.iter_mut().zip(rw.iter_mut()).zip(r.iter_mut()).enumerate() {
                row_of(first + k, d, row, r, slot);
            }
        };
        if tasks == 1 {
            task(0, &mut diagonal, &mut rows[..n], r, &mut slots[0]);
        } else {
            let chunks = diagonal.par_chunks_mut(ROWS_PER_TASK).zip(rows[..n].par_chunks_mut(ROWS_PER_TASK)).zip(r.par_chunks_mut(ROWS_PER_TASK));
            chunks.zip(slots[..tasks].par_iter_mut()).enumerate().for_each(|(t, (((d, rw), r), slot))| task(t * ROWS_PER_TASK, d, rw, r, slot));
        }
        (self.diagonal, self.rows, self.slots) = (diagonal, rows, slots);
    }

    /// Solves the step's system for the velocity change `dv` of bodies of mass `mass` and
    /// velocity `vel` under explicit forces `force` plus gravity `gravity`, substep `h`; `dv`
    /// ends with the new velocities' change. Returns the iterations taken.
    pub fn solve(&mut self, mass: &[f64], vel: &[DVec2], force: &[DVec2], gravity: DVec2, h: f64, dv: &mut Vec<DVec2>) -> u32 {
        let n = mass.len();
        let mut r = std::mem::take(&mut self.r);
        let (mut coeff, mut load) = (std::mem::take(&mut self.coeff), std::mem::take(&mut self.load));
        let this = &*self;
        let term = |l: usize| (h * h * this.kappa[l] + h * this.delta[l], -h * h * this.kappa[l] * this.project(l, vel));
        if this.len() <= COUPLINGS_PER_TASK {
            coeff.clear();
            load.clear();
            for (a, b) in (0..this.len()).map(term) {
                coeff.push(a);
                load.push(b);
            }
        } else {
            (0..this.len()).into_par_iter().with_min_len(COUPLINGS_PER_TASK).map(term).unzip_into_vecs(&mut coeff, &mut load);
        }
        (self.coeff, self.load) = (coeff, load);
        self.assemble(mass, |a| (force[a] + gravity * mass[a]) * h, &mut r);
        // block-Jacobi preconditioner: the inverse of A's 2x2 diagonal blocks
        let precondition = |b: &[f64; 3], v: DVec2| {
            let det = b[0] * b[2] - b[1] * b[1];
            DVec2::new(b[2] * v.x - b[1] * v.y, b[0] * v.y - b[1] * v.x) / det
        };
        dv.clear();
        dv.resize(n, DVec2::ZERO);
        let (mut z, mut p, mut ap) = (std::mem::take(&mut self.z), std::mem::take(&mut self.p), std::mem::take(&mut self.ap));
        z.clear();
        z.extend(self.diagonal.iter().zip(&r).map(|(b, &v)| precondition(b, v)));
        p.clear();
        p.extend_from_slice(&z);
        ap.clear();
        ap.resize(n, DVec2::ZERO);
        let dot = |a: &[DVec2], b: &[DVec2]| a.iter().zip(b).map(|(x, y)| x.dot(*y)).sum::<f64>();
        let mut rz = dot(&r, &z);
        let goal = rz * SOLVE_TOLERANCE * SOLVE_TOLERANCE;
        let mut iterations = 0;
        while rz > goal && rz > 0.0 && iterations < MAX_ITERATIONS {
            self.apply(&p, &mut ap);
            let alpha = rz / dot(&p, &ap);
            for k in 0..n {
                dv[k] += p[k] * alpha;
                r[k] -= ap[k] * alpha;
                z[k] = precondition(&self.diagonal[k], r[k]);
            }
            let rz_next = dot(&r, &z);
            let beta = rz_next / rz;
            rz = rz_next;
            for k in 0..n {
                p[k] = z[k] + p[k] * beta;
            }
            iterations += 1;
        }
        (self.r, self.z, self.p, self.ap) = (r, z, p, ap);
        iterations
    }
}

/// `B v` for a symmetric 2x2 block `B` = (xx, xy, yy).
fn times(b: &[f64; 3], v: DVec2) -> DVec2 {
    DVec2::new(b[0] * v.x + b[1] * v.y, b[1] * v.x + b[2] * v.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stiff_wall_spring_is_stable_and_matches_backward_euler() {
        // one body on a wall spring of k/m = 1e8 (h omega = 167 at h = 1/60), no gravity:
        // backward Euler gives v1 = (v0 - h k/m x0) / (1 + h^2 k/m) exactly
        let (m, k, h) = (1.0, 1e8, 1.0 / 60.0);
        let (x0, v0) = (-0.01, 3.0);
        let mut c = Couplings::default();
        c.push(0, DVec2::Y, k, 0.0, std::iter::empty());
        let force = [DVec2::Y * (-k * x0)];
        let mut dv = Vec::new();
        c.solve(&[m], &[DVec2::Y * v0], &force, DVec2::ZERO, h, &mut dv);
        let v1 = v0 + dv[0].y;
        let expect = (v0 - h * k / m * x0) / (1.0 + h * h * k / m);
        assert!((v1 - expect).abs() < 1e-9 * expect.abs(), "{v1} against {expect}");
        assert!(dv[0].x.abs() < 1e-12);
    }

    #[test]
    fn appended_buffers_solve_to_the_bits_of_one() {
        // the couplings of two tasks, appended, against the same couplings pushed in one buffer
        let mass = [2.0, 1.0, 3.0];
        let vel = [DVec2::new(0.5, -1.0), DVec2::new(1.0, 0.2), DVec2::new(-0.3, 2.0)];
        let force = [DVec2::new(3.0, 1.0), DVec2::new(-2.0, 4.0), DVec2::new(-1.0, -5.0)];
        let couplings = [
            (0, DVec2::Y, 4e5, 20.0, vec![(1u32, 0.6), (2, 0.4)]),
            (1, DVec2::new(0.6, 0.8), 3e5, 0.0, vec![(0, 1.0)]),
            (1, DVec2::X, 0.0, 15.0, vec![]),
            (2, -DVec2::Y, 2e5, 5.0, vec![(1, 0.3), (0, 0.7)]),
        ];
        let mut one = Couplings::default();
        let (mut first, mut second) = (Couplings::default(), Couplings::default());
        for (k, (i, n, kappa, delta, members)) in couplings.iter().enumerate() {
            one.push(*i, *n, *kappa, *delta, members.iter().copied());
            let task = if k < 2 { &mut first } else { &mut second };
            task.push(*i, *n, *kappa, *delta, members.iter().copied());
        }
        let mut joined = Couplings::default();
        joined.append(&first);
        joined.append(&second);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let its = one.solve(&mass, &vel, &force, DVec2::new(0.0, -9.8), 1.0 / 60.0, &mut a);
        assert_eq!(joined.solve(&mass, &vel, &force, DVec2::new(0.0, -9.8), 1.0 / 60.0, &mut b), its);
        let bits = |v: &[DVec2]| v.iter().flat_map(|d| [d.x.to_bits(), d.y.to_bits()]).collect::<Vec<_>>();
        assert!(its > 0);
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(joined.range, one.range);
    }

    #[test]
    fn no_bodies_solve_to_nothing() {
        // every blob removed (the app's right-click): no rows, no task
        let mut dv = vec![DVec2::ONE];
        assert_eq!(Couplings::default().solve(&[], &[], &[], DVec2::new(0.0, -9.8), 1.0 / 60.0, &mut dv), 0);
        assert!(dv.is_empty());
    }

    #[test]
    fn rows_in_tasks_solve_to_the_same_bits_and_the_couplings_system() {
        // 700 bodies (six tasks of rows), 3,000 couplings of 0 to 3 members, some repeated
        let n = 700;
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mass: Vec<f64> = (0..n).map(|_| 0.5 + 2.0 * next()).collect();
        let vel: Vec<DVec2> = (0..n).map(|_| DVec2::new(next() - 0.5, next() - 0.5) * 4.0).collect();
        let force: Vec<DVec2> = (0..n).map(|_| DVec2::new(next() - 0.5, next() - 0.5) * 100.0).collect();
        let mut c = Couplings::default();
        for _ in 0..3000 {
            let i = (next() * n as f64) as usize;
            let angle = next() * std::f64::consts::TAU;
            let members: Vec<(u32, f64)> = (0..(next() * 4.0) as usize).map(|_| (((i + 1 + (next() * 20.0) as usize) % n) as u32, 0.2 + next())).collect();
            c.push(i, DVec2::from_angle(angle), 1e4 * next(), 10.0 * next(), members.into_iter());
        }
        let h = 1.0 / 120.0;
        let solve = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
            let mut c = c.clone();
            let mut dv = Vec::new();
            let its = pool.install(|| c.solve(&mass, &vel, &force, DVec2::new(0.0, -9.8), h, &mut dv));
            (its, dv)
        };
        let (its, dv) = solve(1);
        let bits = |v: &[DVec2]| v.iter().flat_map(|d| [d.x.to_bits(), d.y.to_bits()]).collect::<Vec<_>>();
        for threads in [2, 3] {
            let (its_t, dv_t) = solve(threads);
            assert_eq!(its_t, its);
            assert_eq!(bits(&dv_t), bits(&dv), "{threads} threads");
        }
        assert!(its > 1 && its < MAX_ITERATIONS, "{its}");
        // dv solves the system as written with the couplings themselves: M dv + sum c g (g . dv)
        // against h (F + M a_g) - h^2 sum kappa g (g . v)
        let mut lhs: Vec<DVec2> = dv.iter().zip(&mass).map(|(&d, &m)| d * m).collect();
        let mut rhs: Vec<DVec2> = force.iter().zip(&mass).map(|(&f, &m)| (f + DVec2::new(0.0, -9.8) * m) * h).collect();
        for l in 0..c.len() {
            c.spread(l, (h * h * c.kappa[l] + h * c.delta[l]) * c.project(l, &dv), &mut lhs);
            c.spread(l, -h * h * c.kappa[l] * c.project(l, &vel), &mut rhs);
        }
        let scale = rhs.iter().map(|v| v.length()).fold(0.0, f64::max);
        let worst = lhs.iter().zip(&rhs).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(worst < 1e-4 * scale, "residual {worst} of {scale}");
    }

    #[test]
    fn couplings_keep_momentum_and_converge() {
        // a light body pressed between two heavy ones and a wall: 1000:1 masses
        let mass = [1000.0, 1.0, 1000.0];
        let vel = [DVec2::new(0.0, -5.0), DVec2::new(1.0, 0.0), DVec2::new(0.0, 2.0)];
        let mut c = Couplings::default();
        c.push(1, DVec2::Y, 5e5, 30.0, [(0u32, 1.0)].into_iter());
        c.push(1, -DVec2::Y, 5e5, 30.0, [(2u32, 0.7), (0u32, 0.3)].into_iter());
        c.push(0, DVec2::new(0.6, 0.8), 2e6, 0.0, std::iter::empty());
        // no wall in the momentum check: a copy without it
        let mut free = c.clone();
        free.clear();
        free.push(1, DVec2::Y, 5e5, 30.0, [(0u32, 1.0)].into_iter());
        free.push(1, -DVec2::Y, 5e5, 30.0, [(2u32, 0.7), (0u32, 0.3)].into_iter());
        let force = [DVec2::new(3.0, 1.0), DVec2::new(-2.0, 4.0), DVec2::new(-1.0, -5.0)];
        let h = 1.0 / 60.0;
        let mut dv = Vec::new();
        let its = free.solve(&mass, &vel, &force, DVec2::ZERO, h, &mut dv);
        assert!(its > 0 && its < MAX_ITERATIONS, "{its}");
        let p: DVec2 = dv.iter().zip(&mass).map(|(d, &m)| *d * m).sum();
        let expect: DVec2 = force.iter().map(|&f| f * h).sum();
        assert!((p - expect).length() < 1e-9, "{p} against {expect}");
        // with the wall: the residual of A dv = b is small
        let its = c.solve(&mass, &vel, &force, DVec2::new(0.0, -9.8), h, &mut dv);
        assert!(its < MAX_ITERATIONS);
        let mut a_dv = vec![DVec2::ZERO; 3];
        c.apply(&dv, &mut a_dv);
        let mut b: Vec<DVec2> = force.iter().zip(&mass).map(|(&f, &m)| (f + DVec2::new(0.0, -9.8) * m) * h).collect();
        for l in 0..c.len() {
            let s = -h * h * c.kappa[l] * c.project(l, &vel);
            c.spread(l, s, &mut b);
        }
        for k in 0..3 {
            assert!((a_dv[k] - b[k]).length() < 1e-6 * b[k].length().max(1.0), "{k}: {} against {}", a_dv[k], b[k]);
        }
    }
}
