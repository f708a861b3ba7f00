//! Blocks for the `compact2` profile: connected, compact patches of
//! triangles grown breadth-first over edge adjacency.
//!
//! The traversal payload (format-spec §13) sends every vertex of a block
//! once, closes each boundary loop of the block with a dummy vertex and
//! starts every connected component with an absolute base triangle, so its
//! cost grows with the number of components and the length of the blocks'
//! borders (border vertices are sent by both blocks, border edges cost
//! virtual triangles). Breadth-first growth from one seed up to the block
//! size gives one component per block with a short, roughly circular
//! border; the next seed is a triangle beside the last block.

use std::collections::VecDeque;

use uts_mesh::{Edges, Mesh};

/// Breadth-first growth stops `1 / GROWTH_SLACK` short of the cap, so that
/// the pockets it leaves can be merged into full neighbours (bunny at
/// 16 384 triangles per block: 64 gave 9.62 bits per triangle, 32 9.63,
/// 16 9.67, 8 9.65, 4 9.73; docs/format.md).
const GROWTH_SLACK: usize = 64;

/// Partitions the triangles of `mesh` into blocks of at most
/// `block_triangles`: each grown breadth-first from one seed to 63/64 of
/// the cap, then blocks merged into an edge-adjacent block with room
/// (`merge_blocks`), so the pockets that breadth-first growth leaves
/// between blocks do not become blocks of their own, then the ears of the
/// borders moved across (`smooth_borders`). Returns the triangle indices
/// of every block, in order. Deterministic.
pub fn grow_blocks(mesh: &Mesh, edges: &Edges, block_triangles: usize) -> Vec<Vec<u32>> {
    let cap = block_triangles.max(1);
    let adj = Adjacency::new(mesh, edges);
    let blocks = grow_breadth_first(&adj, cap - cap / GROWTH_SLACK);
    let blocks = merge_blocks(&adj, blocks, cap);
    smooth_borders(&adj, blocks, cap)
}

/// The triangle across each side of each triangle (`u32::MAX`: none, or
/// not exactly one), in one flat table: the three passes below read it
/// millions of times.
struct Adjacency(Vec<[u32; 3]>);

impl Adjacency {
    fn new(mesh: &Mesh, edges: &Edges) -> Adjacency {
        Adjacency(
            (0..mesh.triangles.len())
                .map(|t| [0, 1, 2].map(|k| edges.neighbour(t, k).unwrap_or(u32::MAX)))
                .collect(),
        )
    }

    #[inline]
    fn get(&self, t: usize, k: usize) -> Option<u32> {
        let x = self.0[t][k];
        (x != u32::MAX).then_some(x)
    }
}

/// Moves every triangle with two or three edges on the border to one
/// other block (an ear of its block) into that block while it has room,
/// until none is left: each move shortens the blocks' borders by one or
/// three edges, and the border vertices (which the traversal predicts
/// from their border neighbours) turn less. Removing an ear keeps its
/// block connected (it hangs on by one edge at most).
fn smooth_borders(adj: &Adjacency, blocks: Vec<Vec<u32>>, cap: usize) -> Vec<Vec<u32>> {
    let n = adj.0.len();
    let mut owner = vec![0u32; n];
    let mut size: Vec<usize> = blocks.iter().map(Vec::len).collect();
    for (b, tris) in blocks.iter().enumerate() {
        for &t in tris {
            owner[t as usize] = b as u32;
        }
    }
    let mut moved_in: Vec<Vec<u32>> = vec![Vec::new(); blocks.len()];
    // The block a triangle would move to, if it is an ear.
    let ear = |owner: &[u32], size: &[usize], t: usize| -> Option<u32> {
        let own = owner[t];
        if size[own as usize] <= 1 {
            return None;
        }
        let (mut dst, mut out, mut inside) = (u32::MAX, 0, 0);
        for k in 0..3 {
            let Some(x) = adj.get(t, k) else {
                continue;
            };
            let o = owner[x as usize];
            if o == own {
                inside += 1;
            } else if dst == u32::MAX || dst == o {
                dst = o;
                out += 1;
            } else {
                return None;
            }
        }
        (out >= 2 && inside <= 1 && size[dst as usize] < cap).then_some(dst)
    };
    // A worklist: every triangle, then the neighbours of each moved one;
    // again from the start while a round moved any (a move out of a full
    // block makes room for ears elsewhere). Every move shortens the
    // border by at least one edge: this ends.
    let mut queue: VecDeque<u32> = VecDeque::new();
    let mut queued = vec![false; n];
    loop {
        let mut moved = false;
        queue.extend(0..n as u32);
        queued.fill(true);
        while let Some(t) = queue.pop_front() {
            let t = t as usize;
            queued[t] = false;
            let Some(dst) = ear(&owner, &size, t) else {
                continue;
            };
            let own = owner[t];
            owner[t] = dst;
            size[own as usize] -= 1;
            size[dst as usize] += 1;
            moved_in[dst as usize].push(t as u32);
            moved = true;
            for k in 0..3 {
                if let Some(x) = adj.get(t, k) {
                    if !queued[x as usize] {
                        queued[x as usize] = true;
                        queue.push_back(x);
                    }
                }
            }
        }
        if !moved {
            break;
        }
    }
    // Each triangle once, in its final block: the block's own triangles
    // in their order, then those moved in (a triangle may have moved more
    // than once).
    let mut placed = vec![false; n];
    let mut out = Vec::with_capacity(blocks.len());
    for (b, tris) in blocks.into_iter().enumerate() {
        let mut v = Vec::with_capacity(size[b]);
        for t in tris.into_iter().chain(moved_in[b].iter().copied()) {
            if owner[t as usize] == b as u32 && !placed[t as usize] {
                placed[t as usize] = true;
                v.push(t);
            }
        }
        if !v.is_empty() {
            out.push(v);
        }
    }
    out
}

/// Breadth-first growth alone: blocks of at most `block_triangles`, each
/// one connected patch, the next seed beside the last block.
fn grow_breadth_first(adj: &Adjacency, block_triangles: usize) -> Vec<Vec<u32>> {
    let n = adj.0.len();
    let cap = block_triangles.max(1);
    let mut taken = vec![false; n];
    let mut blocks = Vec::new();
    let mut scan = 0usize;
    let mut next_seed: Option<u32> = None;
    let mut queue: VecDeque<u32> = VecDeque::new();
    loop {
        let seed = match next_seed.take().filter(|&t| !taken[t as usize]) {
            Some(t) => t as usize,
            None => {
                while scan < n && taken[scan] {
                    scan += 1;
                }
                if scan == n {
                    break;
                }
                scan
            }
        };
        let mut block = Vec::with_capacity(cap);
        queue.clear();
        queue.push_back(seed as u32);
        taken[seed] = true;
        while let Some(t) = queue.pop_front() {
            block.push(t);
            for k in 0..3 {
                if let Some(nb) = adj.get(t as usize, k) {
                    if !taken[nb as usize] && block.len() + queue.len() < cap {
                        taken[nb as usize] = true;
                        queue.push_back(nb);
                    }
                }
            }
        }
        // Seed the next block beside this one.
        for &t in block.iter().rev() {
            for k in 0..3 {
                if let Some(nb) = adj.get(t as usize, k) {
                    if !taken[nb as usize] {
                        next_seed = Some(nb);
                        break;
                    }
                }
            }
            if next_seed.is_some() {
                break;
            }
        }
        blocks.push(block);
    }
    blocks
}

/// Merges blocks into edge-adjacent blocks while the union stays within
/// `cap` triangles: smallest block first, into the neighbour it shares the
/// most edges with (ties: the smaller neighbour, then the earlier one).
/// Every merge removes the shared edges from the blocks' borders, so the
/// total border only shrinks. Block order: by first triangle's old block.
fn merge_blocks(adj: &Adjacency, blocks: Vec<Vec<u32>>, cap: usize) -> Vec<Vec<u32>> {
    let n = adj.0.len();
    let mut owner = vec![0u32; n];
    for (b, tris) in blocks.iter().enumerate() {
        for &t in tris {
            owner[t as usize] = b as u32;
        }
    }
    let mut blocks: Vec<Option<Vec<u32>>> = blocks.into_iter().map(Some).collect();
    let mut order: Vec<u32> = (0..blocks.len() as u32).collect();
    let size =
        |blocks: &[Option<Vec<u32>>], b: u32| blocks[b as usize].as_ref().map_or(0, Vec::len);
    order.sort_by_key(|&b| (size(&blocks, b), b));
    // Edges shared with each neighbouring block, and which blocks those are.
    let mut shared = vec![0usize; blocks.len()];
    let mut touched: Vec<u32> = Vec::new();
    for &b in &order {
        let Some(tris) = blocks[b as usize].as_ref() else {
            continue;
        };
        let own = tris.len();
        for &o in &touched {
            shared[o as usize] = 0;
        }
        touched.clear();
        for &t in tris {
            for k in 0..3 {
                if let Some(nb) = adj.get(t as usize, k) {
                    let o = owner[nb as usize];
                    if o != b {
                        if shared[o as usize] == 0 {
                            touched.push(o);
                        }
                        shared[o as usize] += 1;
                    }
                }
            }
        }
        let best = touched
            .iter()
            .copied()
            .filter(|&o| size(&blocks, o) + own <= cap)
            .max_by_key(|&o| {
                (
                    shared[o as usize],
                    std::cmp::Reverse(size(&blocks, o)),
                    std::cmp::Reverse(o),
                )
            });
        if let Some(o) = best {
            let moved = blocks[b as usize].take().unwrap_or_default();
            for &t in &moved {
                owner[t as usize] = o;
            }
            if let Some(dst) = blocks[o as usize].as_mut() {
                dst.extend(moved);
            }
        }
    }
    blocks.into_iter().flatten().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use uts_mesh::procedural;

    #[test]
    fn blocks_cover_every_triangle_once_within_the_cap() {
        let m = procedural::icosphere(4);
        let e = Edges::build(&m);
        let blocks = grow_blocks(&m, &e, 300);
        let mut seen = vec![0u32; m.triangles.len()];
        for b in &blocks {
            assert!(!b.is_empty() && b.len() <= 300);
            for &t in b {
                seen[t as usize] += 1;
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
        // No two edge-adjacent blocks would fit in one.
        let mut owner = vec![0usize; m.triangles.len()];
        for (i, b) in blocks.iter().enumerate() {
            for &t in b {
                owner[t as usize] = i;
            }
        }
        for t in 0..m.triangles.len() {
            for k in 0..3 {
                if let Some(nb) = e.neighbour(t, k) {
                    let (a, b) = (owner[t], owner[nb as usize]);
                    assert!(
                        a == b || blocks[a].len() + blocks[b].len() > 300,
                        "adjacent blocks of {} and {} triangles",
                        blocks[a].len(),
                        blocks[b].len()
                    );
                }
            }
        }
        // No ear left: a triangle with two or three edges on the border
        // to one block with room, hanging on its own block by one edge at
        // most.
        for t in 0..m.triangles.len() {
            let nbs: Vec<usize> = (0..3)
                .filter_map(|k| e.neighbour(t, k))
                .map(|x| owner[x as usize])
                .collect();
            let out: Vec<usize> = nbs.iter().copied().filter(|&o| o != owner[t]).collect();
            if out.len() >= 2 && out.iter().all(|&o| o == out[0]) && nbs.len() - out.len() <= 1 {
                assert!(blocks[out[0]].len() >= 300 || blocks[owner[t]].len() == 1);
            }
        }
        // Compact: within 3x the fewest possible blocks.
        let fewest = m.triangles.len().div_ceil(300);
        assert!(
            blocks.len() <= 3 * fewest,
            "{} blocks, {fewest} at best",
            blocks.len()
        );
    }
}
