//! The influence graph (paper, section 3.5): primitive `A` and `B` belong to one object when a
//! seed of one is invalidated by the other (or they fuse on contact, or one is a bulge of the
//! other). Objects are its connected components, found by union-find every substep: splits and
//! fusions fall out of it. Object ids stay stable: each new component takes the old id that
//! most of its primitives carried.

use std::collections::BTreeMap;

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

/// Gives each component an object id: a component keeps the old id most of its members had
/// (ties to the smaller id; larger components choose first), other components get fresh ids
/// from `next_id`. Writes the ids into `object` and returns how many components there are.
pub fn assign_object_ids(uf: &mut UnionFind, object: &mut [u32], next_id: &mut u32) -> usize {
    let n = object.len();
    // component root -> (members, votes for old ids)
    let mut comps: BTreeMap<u32, (u32, BTreeMap<u32, u32>)> = BTreeMap::new();
    for i in 0..n {
        let root = uf.find(i as u32);
        let e = comps.entry(root).or_default();
        e.0 += 1;
        *e.1.entry(object[i]).or_default() += 1;
    }
    // order: larger first, then by root (the smallest member index is not needed: roots are deterministic)
    let mut order: Vec<(u32, u32)> = comps.iter().map(|(&root, c)| (root, c.0)).collect();
    order.sort_by_key(|&(root, size)| (std::cmp::Reverse(size), root));
    let mut taken = std::collections::BTreeSet::new();
    let mut id_of: BTreeMap<u32, u32> = BTreeMap::new();
    for &(root, _) in &order {
        let votes = &comps[&root].1;
        let mut best: Option<(u32, u32)> = None;
        for (&id, &count) in votes {
            if !taken.contains(&id) && best.is_none_or(|(_, c)| count > c) {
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
        taken.insert(id);
        id_of.insert(root, id);
    }
    for i in 0..n {
        object[i] = id_of[&uf.find(i as u32)];
    }
    comps.len()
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
        assert_eq!(assign_object_ids(&mut uf, &mut obj, &mut next), 2);
        assert_eq!(obj[0], obj[1]);
        assert_eq!(obj[1], obj[2]);
        assert_ne!(obj[3], obj[0]);
        // {0,1,2} had votes 7,7,9 -> keeps 7; {3,4} had 9,9 -> keeps 9
        assert_eq!((obj[0], obj[3]), (7, 9));
        // a split: 0-1 stay, 2 alone gets a fresh id
        uf.reset(5);
        uf.union(0, 1);
        uf.union(3, 4);
        assert_eq!(assign_object_ids(&mut uf, &mut obj, &mut next), 3);
        assert_eq!((obj[0], obj[1], obj[2], obj[3]), (7, 7, 10, 9));
    }
}
