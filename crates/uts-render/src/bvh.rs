//! A bounding volume hierarchy over triangles for the reference ray caster:
//! binned surface-area heuristic (Wald 2007, "On fast construction of
//! SAH-based bounding volume hierarchies"), 16 bins, leaves of at most 4
//! triangles, `f32` boxes padded by a relative `1e-6`; nodes in depth-first order, the left child right
//! after its parent.

/// A BVH node: a box and either two children or a run of triangles.
#[derive(Clone, Copy, Debug)]
pub struct Node {
    /// Smallest corner.
    pub min: [f32; 3],
    /// Largest corner.
    pub max: [f32; 3],
    /// For an inner node, the index of the right child (the left one is the
    /// next node); for a leaf, the first entry of [`Bvh::order`].
    pub index: u32,
    /// Triangles in the leaf; 0 for an inner node.
    pub count: u32,
}

/// The hierarchy: nodes plus the triangle order its leaves index.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    /// Nodes, root first.
    pub nodes: Vec<Node>,
    /// Triangle indices in leaf order.
    pub order: Vec<u32>,
}

const BINS: usize = 16;
const LEAF: usize = 4;

#[derive(Clone, Copy)]
struct Bounds {
    min: [f32; 3],
    max: [f32; 3],
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        min: [f32::INFINITY; 3],
        max: [f32::NEG_INFINITY; 3],
    };
    fn grow(&mut self, o: &Bounds) {
        for a in 0..3 {
            self.min[a] = self.min[a].min(o.min[a]);
            self.max[a] = self.max[a].max(o.max[a]);
        }
    }
    fn grow_point(&mut self, p: [f32; 3]) {
        for a in 0..3 {
            self.min[a] = self.min[a].min(p[a]);
            self.max[a] = self.max[a].max(p[a]);
        }
    }
    fn area(&self) -> f32 {
        let d = [0, 1, 2].map(|a| (self.max[a] - self.min[a]).max(0.0));
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }
}

impl Bvh {
    /// Builds the hierarchy over triangles given as three corners each.
    pub fn build(tris: &[[[f32; 3]; 3]]) -> Bvh {
        let n = tris.len();
        let mut boxes = Vec::with_capacity(n);
        let mut centres = Vec::with_capacity(n);
        for t in tris {
            let mut b = Bounds::EMPTY;
            for p in t {
                b.grow_point(*p);
            }
            centres.push([0, 1, 2].map(|a| 0.5 * (b.min[a] + b.max[a])));
            boxes.push(b);
        }
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * n / LEAF + 1),
            order: (0..n as u32).collect(),
        };
        if n == 0 {
            return bvh;
        }
        bvh.split(&boxes, &centres, 0, n);
        bvh
    }

    fn split(&mut self, boxes: &[Bounds], centres: &[[f32; 3]], start: usize, end: usize) -> usize {
        let me = self.nodes.len();
        let mut b = Bounds::EMPTY;
        let mut cb = Bounds::EMPTY;
        for &t in &self.order[start..end] {
            b.grow(&boxes[t as usize]);
            cb.grow_point(centres[t as usize]);
        }
        // Pad by a few ulps so a ray running exactly along a face (possible on
        // integer lattice data) still enters the box.
        let pad = |x: f32| x.abs() * 1e-6 + 1e-6;
        self.nodes.push(Node {
            min: b.min.map(|x| x - pad(x)),
            max: b.max.map(|x| x + pad(x)),
            index: start as u32,
            count: (end - start) as u32,
        });
        let count = end - start;
        if count <= LEAF {
            return me;
        }
        // Best binned SAH split over the three axes.
        let mut best: Option<(f32, usize, usize)> = None; // cost, axis, bin
        for axis in 0..3 {
            let lo = cb.min[axis];
            let ext = cb.max[axis] - lo;
            if ext.is_nan() || ext <= 0.0 {
                continue;
            }
            let scale = BINS as f32 / ext;
            let mut bin_b = [Bounds::EMPTY; BINS];
            let mut bin_n = [0usize; BINS];
            for &t in &self.order[start..end] {
                let k = (((centres[t as usize][axis] - lo) * scale) as usize).min(BINS - 1);
                bin_n[k] += 1;
                bin_b[k].grow(&boxes[t as usize]);
            }
            let mut right_area = [0f32; BINS];
            let mut acc = Bounds::EMPTY;
            let mut right_n = [0usize; BINS];
            let mut cnt = 0;
            for k in (1..BINS).rev() {
                acc.grow(&bin_b[k]);
                cnt += bin_n[k];
                right_area[k] = acc.area();
                right_n[k] = cnt;
            }
            let mut left = Bounds::EMPTY;
            let mut ln = 0;
            for k in 1..BINS {
                left.grow(&bin_b[k - 1]);
                ln += bin_n[k - 1];
                if ln == 0 || right_n[k] == 0 {
                    continue;
                }
                let cost = left.area() * ln as f32 + right_area[k] * right_n[k] as f32;
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, k));
                }
            }
        }
        let mid = match best {
            Some((_, axis, k)) => {
                let lo = cb.min[axis];
                let scale = BINS as f32 / (cb.max[axis] - lo);
                let slice = &mut self.order[start..end];
                let mut i = 0;
                let mut j = slice.len();
                while i < j {
                    let c = centres[slice[i] as usize][axis];
                    if ((((c - lo) * scale) as usize).min(BINS - 1)) < k {
                        i += 1;
                    } else {
                        j -= 1;
                        slice.swap(i, j);
                    }
                }
                start + i
            }
            None => start + count / 2, // all centres coincide: split the run in half
        };
        let mid = if mid == start || mid == end {
            start + count / 2
        } else {
            mid
        };
        self.nodes[me].count = 0;
        self.split(boxes, centres, start, mid);
        let right = self.split(boxes, centres, mid, end);
        self.nodes[me].index = right as u32;
        me
    }
}
