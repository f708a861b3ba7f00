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

/// Partitions the triangles of `mesh` into blocks of at most
/// `block_triangles`: each grown breadth-first from one seed, then blocks
/// merged into an edge-adjacent block with room ([`merge_blocks`]), so the
/// pockets that breadth-first growth leaves between blocks do not become
/// blocks of their own. Returns the triangle indices of every block, in
/// order. Deterministic.
pub fn grow_blocks(mesh: &Mesh, edges: &Edges, block_triangles: usize) -> Vec<Vec<u32>> {
    let cap = block_triangles.max(1);
    let slack: usize = 64;
    let blocks = grow_breadth_first(mesh, edges, cap - cap / slack);
    merge_blocks(mesh, edges, blocks, cap)
}

/// Breadth-first growth alone: blocks of at most `block_triangles`, each
/// one connected patch, the next seed beside the last block.
fn grow_breadth_first(mesh: &Mesh, edges: &Edges, block_triangles: usize) -> Vec<Vec<u32>> {
    let n = mesh.triangles.len();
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
                if let Some(nb) = edges.neighbour(t as usize, k) {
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
                if let Some(nb) = edges.neighbour(t as usize, k) {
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
fn merge_blocks(mesh: &Mesh, edges: &Edges, blocks: Vec<Vec<u32>>, cap: usize) -> Vec<Vec<u32>> {
    let n = mesh.triangles.len();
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
    let mut shared: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
    for &b in &order {
        let Some(tris) = blocks[b as usize].as_ref() else {
            continue;
        };
        let own = tris.len();
        shared.clear();
        for &t in tris {
            for k in 0..3 {
                if let Some(nb) = edges.neighbour(t as usize, k) {
                    let o = owner[nb as usize];
                    if o != b {
                        *shared.entry(o).or_insert(0) += 1;
                    }
                }
            }
        }
        let best = shared
            .iter()
            .filter(|&(&o, _)| size(&blocks, o) + own <= cap)
            .max_by_key(|&(&o, &c)| (c, std::cmp::Reverse(size(&blocks, o)), std::cmp::Reverse(o)))
            .map(|(&o, _)| o);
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
        // Compact: within 3x the fewest possible blocks.
        let fewest = m.triangles.len().div_ceil(300);
        assert!(
            blocks.len() <= 3 * fewest,
            "{} blocks, {fewest} at best",
            blocks.len()
        );
    }
}
