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
/// `block_triangles`, each grown breadth-first from one seed; returns the
/// triangle indices of every block, in order. Deterministic.
pub fn grow_blocks(mesh: &Mesh, edges: &Edges, block_triangles: usize) -> Vec<Vec<u32>> {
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
        // Compact: within 3x the fewest possible blocks.
        let fewest = m.triangles.len().div_ceil(300);
        assert!(
            blocks.len() <= 3 * fewest,
            "{} blocks, {fewest} at best",
            blocks.len()
        );
    }
}
