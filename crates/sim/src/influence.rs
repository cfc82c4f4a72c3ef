//! The influence graph (paper, section 3.5): primitive `A` and `B` belong to one object when a
//! seed of one is invalidated by the other (or they fuse on contact, or one is a bulge of the
//! other). Objects are its connected components, found by union-find every substep: splits and
//! fusions fall out of it. Object ids stay stable: each new component takes the old id that
//! most of its primitives carried.

/// Union-find with path halving and union by size.
#[derive(Clone, Debug, Default)]
pub struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    pub fn reset(&mut self, n: usize) {
        self.parent.clear();
        self.parent.extend(0..n as u32);
        self.size.clear();
        self.size.resize(n, 1);
    }

    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = self.parent[x as usize];
        }
        x
    }

    pub fn union(&mut self, a: u32, b: u32) {
        let (mut ra, mut rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        // Deterministic: larger tree wins, ties to the smaller root index.
        if self.size[ra as usize] < self.size[rb as usize] || (self.size[ra as usize] == self.size[rb as usize] && rb < ra) {
            std::mem::swap(&mut ra, &mut rb);
        }
        self.parent[rb as usize] = ra;
        self.size[ra as usize] += self.size[rb as usize];
    }
}

/// Reused buffers of [`assign_object_ids`] (the step allocates nothing once they have grown).
#[derive(Clone, Debug, Default)]
pub struct IdScratch {
    /// Each primitive's component root.
    root: Vec<u32>,
    /// `(root, old id)` of every element, packed as `root << 32 | old id`, with its count of
    /// members, sorted by key: the votes.
    votes: Vec<(u64, u32)>,
    /// Per component: `(root, size, first vote, end of votes)`, by ascending root.
    comps: Vec<(u32, u32, u32, u32)>,
    /// Each vote run as `(old id, count)`, grouped by component.
    runs: Vec<(u32, u32)>,
    /// `taken[id] == stamp`: id already given this time.
    taken: Vec<u32>,
    stamp: u32,
    /// New id by component root.
    id_of: Vec<u32>,
}

/// Gives each component an object id: a component keeps the old id most of its members had
/// (ties to the smaller id; larger components choose first), other components get fresh ids
/// from `next_id`. Element `i` counts as `1 + extra[i]` members with its old id `object[i]` (a
/// body primitive and its bulges, which are of its object and join its component alone: the
/// ids are those of a union-find over them all, whose roots are always bodies). Writes the ids
/// into `object` and returns how many components there are.
pub fn assign_object_ids(uf: &mut UnionFind, object: &mut [u32], extra: &[u32], next_id: &mut u32, x: &mut IdScratch) -> usize {
    let n = object.len();
    x.root.clear();
    x.votes.clear();
    for (i, &old) in object.iter().enumerate() {
        let root = uf.find(i as u32);
        x.root.push(root);
        x.votes.push(((root as u64) << 32 | old as u64, 1 + extra[i]));
    }
    // sorted by key alone: equal keys are interchangeable in the runs' sums
    x.votes.sort_unstable_by_key(|&(key, _)| key);
    // components by ascending root, each with its votes by ascending old id
    x.comps.clear();
    x.runs.clear();
    let mut k = 0;
    while k < x.votes.len() {
        let root = (x.votes[k].0 >> 32) as u32;
        let first = x.runs.len() as u32;
        let mut size = 0;
        while k < x.votes.len() && (x.votes[k].0 >> 32) as u32 == root {
            let vote = x.votes[k].0;
            let id = vote as u32;
            let mut count = 0;
            while k < x.votes.len() && x.votes[k].0 == vote {
                count += x.votes[k].1;
                k += 1;
            }
            x.runs.push((id, count));
            size += count;
        }
        x.comps.push((root, size, first, x.runs.len() as u32));
    }
    // larger first, then by root (roots are deterministic)
    x.comps.sort_unstable_by_key(|&(root, size, _, _)| (std::cmp::Reverse(size), root));
    x.stamp = x.stamp.wrapping_add(1);
    if x.stamp == 0 {
        x.taken.iter_mut().for_each(|t| *t = 0);
        x.stamp = 1;
    }
    x.id_of.resize(n, 0);
    for c in 0..x.comps.len() {
        let (root, _, first, end) = x.comps[c];
        let mut best: Option<(u32, u32)> = None;
        for &(id, count) in &x.runs[first as usize..end as usize] {
            let taken = x.taken.get(id as usize).is_some_and(|&t| t == x.stamp);
            if !taken && best.is_none_or(|(_, c)| count > c) {
                best = Some((id, count));
            }
        }
        let id = match best {
            Some((id, _)) => id,
            None => {
                let id = *next_id;
                *next_id += 1;
                id
            }
        };
        if x.taken.len() <= id as usize {
            // grows only when a new id is first given out
            x.taken.resize(id as usize + 1, 0);
        }
        x.taken[id as usize] = x.stamp;
        x.id_of[root as usize] = id;
    }
    for (o, &root) in object.iter_mut().zip(&x.root) {
        *o = x.id_of[root as usize];
    }
    x.comps.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transitive_closure_and_stable_ids() {
        let mut uf = UnionFind::default();
        uf.reset(5);
        uf.union(0, 1);
        uf.union(1, 2); // A-B, B-C: one object
        uf.union(3, 4);
        let mut obj = vec![7, 7, 9, 9, 9];
        let mut next = 10;
        let mut x = IdScratch::default();
        assert_eq!(assign_object_ids(&mut uf, &mut obj, &[0; 5], &mut next, &mut x), 2);
        assert_eq!(obj[0], obj[1]);
        assert_eq!(obj[1], obj[2]);
        assert_ne!(obj[3], obj[0]);
        // {0,1,2} had votes 7,7,9 -> keeps 7; {3,4} had 9,9 -> keeps 9
        assert_eq!((obj[0], obj[3]), (7, 9));
        // a split: 0-1 stay, 2 alone gets a fresh id
        uf.reset(5);
        uf.union(0, 1);
        uf.union(3, 4);
        assert_eq!(assign_object_ids(&mut uf, &mut obj, &[0; 5], &mut next, &mut x), 3);
        assert_eq!((obj[0], obj[1], obj[2], obj[3]), (7, 7, 10, 9));
    }

    #[test]
    fn extra_members_vote_and_size_as_bulges_would() {
        let mut x = IdScratch::default();
        let mut uf = UnionFind::default();
        // {0, 1} with old ids 9 and 7: a tie goes to the smaller id, two bulges on 0 make it 9
        for (extra, kept) in [([0, 0], 7), ([2, 0], 9)] {
            uf.reset(2);
            uf.union(0, 1);
            let (mut obj, mut next) = (vec![9, 7], 10);
            assert_eq!(assign_object_ids(&mut uf, &mut obj, &extra, &mut next, &mut x), 1);
            assert_eq!(obj, [kept, kept]);
        }
        // {0} and {1, 2} all of old id 5: the larger component keeps it, and three bulges on 0
        // make {0} the larger
        for (extra, ids) in [([0, 0, 0], [6, 5, 5]), ([3, 0, 0], [5, 6, 6])] {
            uf.reset(3);
            uf.union(1, 2);
            let (mut obj, mut next) = (vec![5, 5, 5], 6);
            assert_eq!(assign_object_ids(&mut uf, &mut obj, &extra, &mut next, &mut x), 2);
            assert_eq!(obj, ids);
        }
    }
}
